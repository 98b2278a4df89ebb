//! The paper's headline findings as tests on one run's affordance table,
//! and how many of R runs (`learn --repeat R`) each holds in: a finding is
//! reported over seeds, never from one run.

use affordance_world::{Behavior, BehaviorKind, parse_sequence};
use serde::{Deserialize, Serialize};

use crate::results::{EntryJson, TableJson};

/// The paper's nine printed rows (its dumbbell, π-frame and beam tables),
/// as object and sequence, in the paper's order.
pub const PAPER_ROWS: [(&str, &str); 9] = [
    ("dumbbell", "touch-object(0) close-gripper rotate-arm(+20)"),
    (
        "dumbbell",
        "touch-object(0) open-gripper close-gripper lift-arm(+20)",
    ),
    (
        "dumbbell",
        "touch-object(0) pitch-wrist(-20) close-gripper rotate-arm(+20)",
    ),
    (
        "dumbbell",
        "pitch-wrist(-20) touch-object(0) lower-arm(0) rotate-arm(-20)",
    ),
    ("pi-frame", "touch-object(-10) open-gripper rotate-arm(-20)"),
    (
        "pi-frame",
        "touch-object(-10) pitch-wrist(+20) open-gripper rotate-arm(+20)",
    ),
    (
        "pi-frame",
        "touch-object(-10) rotate-wrist(-20) open-gripper rotate-arm(-20)",
    ),
    ("beam", "open-gripper touch-object(0) rotate-arm(-20)"),
    ("beam", "close-gripper touch-object(0) rotate-arm(+20)"),
];

/// The thresholds of the runs a findings table counts (from their provenance).
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Thresholds {
    /// binding-affordances version.
    pub version: String,
    /// The seed the runs derive from.
    pub base_seed: u64,
    /// Budget per run (simulated s).
    pub budget_sim_seconds: f64,
    /// Longest excursion from h0.
    pub excursion: usize,
    /// ε (cm).
    pub epsilon_cm: f64,
    /// The moved threshold (cm).
    pub moved_threshold_cm: f64,
    /// Γ2 = 1 when I2 is below this.
    pub i2_threshold: f64,
    /// An entry's re-tests bind at least this often.
    pub min_reproduction: f64,
    /// Re-tests per candidate.
    pub retests: u32,
    /// Physics steps between samples.
    pub sample_every: u32,
}

/// One finding and the runs it holds in.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct FindingCount {
    /// The object it is about.
    pub object: String,
    /// What it says, in words.
    pub finding: String,
    /// The runs whose table it holds for.
    pub runs_holding: usize,
    /// The runs of that object.
    pub runs: usize,
    /// The Wilson score 95 % interval of `runs_holding / runs` ([0, 1] when
    /// there are no runs).
    pub interval: [f64; 2],
}

/// The two-sided 95 % normal quantile.
const Z95: f64 = 1.959_963_984_540_054;

/// The Wilson score 95 % interval of the proportion `k / n` (E. B. Wilson,
/// "Probable inference, the law of succession, and statistical inference",
/// JASA 22 (1927) 209–212): unlike the normal approximation it stays within
/// [0, 1] and is not empty at k = 0 or k = n. With no trials, [0, 1].
pub fn wilson_interval(k: usize, n: usize) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    let (k, n) = (k.min(n) as f64, n as f64);
    let p = k / n;
    let z2 = Z95 * Z95;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = Z95 * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt() / (1.0 + z2 / n);
    // At k = 0 (k = n) the bound is 0 (1) exactly; rounding would leave it
    // a hair inside.
    let lo = if k == 0.0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let hi = if k == n {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    [lo, hi]
}

/// `k/n (lo–hi)`, the interval in hundredths.
pub fn with_interval(k: usize, n: usize) -> String {
    let [lo, hi] = wilson_interval(k, n);
    format!("{k}/{n} ({lo:.2}–{hi:.2})")
}

/// The findings across runs, and the frame comparison over all their entries.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Findings {
    /// The detection rule of the runs.
    pub detect: String,
    /// Every finding, in the order of the objects.
    pub findings: Vec<FindingCount>,
    /// Entries of all runs and objects.
    pub entries: usize,
    /// Of those, the entries whose wrist-frame I1 is at most their arm-frame I1.
    pub wrist_at_most_arm: usize,
    /// Entries whose I2 in their binding frame is below the I2 threshold
    /// (all of them under the `follow` rule).
    pub i2_below_threshold: usize,
    /// The thresholds the runs used, from their provenance.
    pub thresholds: Thresholds,
}

fn behaviors(e: &EntryJson) -> Vec<Behavior> {
    parse_sequence(&e.sequence.join(" ")).unwrap_or_default()
}

fn is(b: &Behavior, kind: BehaviorKind) -> bool {
    b.kind == kind
}

/// A grasp: a close-gripper whose last touch-object before it was at one
/// of `offsets`, and the entry ends in an arm move (rotate-arm or lift-arm).
fn grasp_ending_in_arm_move(seq: &[Behavior], offsets: &[f64]) -> bool {
    let ends_in_arm_move = seq
        .last()
        .is_some_and(|b| is(b, BehaviorKind::RotateArm) || is(b, BehaviorKind::LiftArm));
    ends_in_arm_move && grasped_at(seq, offsets)
}

/// Whether a close-gripper follows a touch-object at one of `offsets`
/// (the last touch before it).
pub fn grasped_at(seq: &[Behavior], offsets: &[f64]) -> bool {
    let mut touch = None;
    for b in seq {
        match b.kind {
            BehaviorKind::TouchObject => touch = Some(b.parameter),
            BehaviorKind::CloseGripper if touch.is_some_and(|t| offsets.contains(&t)) => {
                return true;
            }
            _ => {}
        }
    }
    false
}

/// touch-object, later open-gripper, then at least one more behavior, and
/// no close-gripper (the paper's β3(−10) β6 β0(−20)).
pub fn opening(seq: &[Behavior]) -> bool {
    let Some(t) = seq.iter().position(|b| is(b, BehaviorKind::TouchObject)) else {
        return false;
    };
    let open = seq[t..]
        .iter()
        .position(|b| is(b, BehaviorKind::OpenGripper))
        .map(|i| i + t);
    open.is_some_and(|o| o + 1 < seq.len())
        && !seq.iter().any(|b| is(b, BehaviorKind::CloseGripper))
}

/// A touch-object, a rotate-arm after it that is the behavior that bound
/// (the entry's last), and no lift-arm (the paper's β6 β3(0) β0(−20)).
fn sliding(seq: &[Behavior]) -> bool {
    let touch = seq.iter().position(|b| is(b, BehaviorKind::TouchObject));
    let ends_turning = seq.last().is_some_and(|b| is(b, BehaviorKind::RotateArm));
    touch.is_some_and(|t| t + 1 < seq.len())
        && ends_turning
        && !seq.iter().any(|b| is(b, BehaviorKind::LiftArm))
}

/// A close-gripper and, after it, a lift-arm.
fn lifts_after_close(seq: &[Behavior]) -> bool {
    seq.iter()
        .position(|b| is(b, BehaviorKind::CloseGripper))
        .is_some_and(|c| seq[c..].iter().any(|b| is(b, BehaviorKind::LiftArm)))
}

/// A grasp at one of `offsets` (as [`grasped_at`]) and a lift-arm after it.
fn lifts_after_grasp_at(seq: &[Behavior], offsets: &[f64]) -> bool {
    let mut touch = None;
    for (i, b) in seq.iter().enumerate() {
        match b.kind {
            BehaviorKind::TouchObject => touch = Some(b.parameter),
            BehaviorKind::CloseGripper
                if touch.is_some_and(|t| offsets.contains(&t))
                    && seq[i..].iter().any(|b| is(b, BehaviorKind::LiftArm)) =>
            {
                return true;
            }
            _ => {}
        }
    }
    false
}

/// One entry as the rules read it.
struct Seen {
    sequence: Vec<Behavior>,
    /// Simulated seconds into the budget when it was first found.
    found_at: f64,
}

impl Seen {
    fn of(t: &TableJson) -> Vec<Seen> {
        t.entries
            .iter()
            .map(|e| Seen {
                sequence: behaviors(e),
                found_at: e.found_at_sim_seconds,
            })
            .collect()
    }
}

/// What a finding claims of a run's entries.
enum Claim {
    /// Some entry is of this kind (found when the first such entry was).
    Some(fn(&Seen) -> bool),
    /// No entry is of this kind.
    No(fn(&Seen) -> bool),
}

impl Claim {
    fn holds(&self, entries: &[Seen]) -> bool {
        match self {
            Claim::Some(f) => entries.iter().any(f),
            Claim::No(f) => !entries.iter().any(f),
        }
    }

    /// When a claim that some entry exists came true: the earliest
    /// `found_at` of such entries (none for a claim that none exists).
    fn found_at(&self, entries: &[Seen]) -> Option<f64> {
        match self {
            Claim::Some(f) => entries
                .iter()
                .filter(|s| f(s))
                .map(|s| s.found_at)
                .reduce(f64::min),
            Claim::No(_) => None,
        }
    }
}

type Rule = (&'static str, Claim);

/// One finding in one run.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RunFinding {
    /// What it says, in words.
    pub finding: String,
    /// Whether the run's table holds it.
    pub holds: bool,
    /// For a finding that some entry exists: the budget's clock (simulated
    /// s) when the first such entry was found as a candidate; null when it
    /// does not hold, or for a finding that no entry of a kind exists.
    pub found_at_sim_seconds: Option<f64>,
}

/// The findings about one run's table, with when each came true.
pub fn of_run(t: &TableJson) -> Vec<RunFinding> {
    of_seen(&t.object, &Seen::of(t))
}

/// The findings about `object` from its reliable entries, each a sequence
/// (without h0) and the simulated seconds into the budget when it was first
/// found.
pub fn of_entries(object: &str, entries: &[(Vec<Behavior>, f64)]) -> Vec<RunFinding> {
    let seen: Vec<Seen> = entries
        .iter()
        .map(|(sequence, found_at)| Seen {
            sequence: sequence.clone(),
            found_at: *found_at,
        })
        .collect();
    of_seen(object, &seen)
}

fn of_seen(object: &str, seen: &[Seen]) -> Vec<RunFinding> {
    rules(object)
        .into_iter()
        .map(|(finding, claim)| RunFinding {
            finding: finding.to_string(),
            holds: claim.holds(seen),
            found_at_sim_seconds: claim.found_at(seen),
        })
        .collect()
}

/// The findings the paper's results say about `object`, as rules over one
/// run's entries.
fn rules(object: &str) -> Vec<Rule> {
    match object {
        "stick" => vec![(
            "a grasp at -10, 0 or +10 ending in rotate-arm or lift-arm",
            Claim::Some(|s| grasp_ending_in_arm_move(&s.sequence, &[-10.0, 0.0, 10.0])),
        )],
        "spindle" => vec![(
            "a grasp at -10 or +10 ending in rotate-arm or lift-arm",
            Claim::Some(|s| grasp_ending_in_arm_move(&s.sequence, &[-10.0, 10.0])),
        )],
        "mallet" => vec![(
            "a grasp at 0 ending in rotate-arm or lift-arm",
            Claim::Some(|s| grasp_ending_in_arm_move(&s.sequence, &[0.0])),
        )],
        "dumbbell" => vec![
            (
                "an entry with touch-object(0) then close-gripper",
                Claim::Some(|s| grasped_at(&s.sequence, &[0.0])),
            ),
            (
                "no entry that lifts after touch-object(±10) and close-gripper without touch-object(0)",
                Claim::No(|s| {
                    lifts_after_grasp_at(&s.sequence, &[-10.0, 10.0])
                        && !s
                            .sequence
                            .iter()
                            .any(|b| is(b, BehaviorKind::TouchObject) && b.parameter == 0.0)
                }),
            ),
        ],
        "beam" => vec![
            (
                "no entry that lifts after close-gripper",
                Claim::No(|s| lifts_after_close(&s.sequence)),
            ),
            (
                "a sliding entry: touch-object, later rotate-arm, which bound, no lift-arm",
                Claim::Some(|s| sliding(&s.sequence)),
            ),
        ],
        "h-frame" | "pi-frame" => vec![(
            "an opening entry: touch-object, open-gripper, one more behavior, no close-gripper",
            Claim::Some(|s| opening(&s.sequence)),
        )],
        _ => vec![("at least one entry", Claim::Some(|_| true))],
    }
}

/// The findings over runs: `runs[o]` holds the R tables of one object.
pub fn count(runs: &[Vec<TableJson>]) -> Findings {
    let mut findings = Vec::new();
    let (mut entries, mut wrist, mut i2) = (0, 0, 0);
    let mut detect = String::new();
    let mut thresholds = Thresholds::default();
    for tables in runs {
        let Some(first) = tables.first() else {
            continue;
        };
        let p = &first.provenance;
        detect.clone_from(&p.detect);
        thresholds = Thresholds {
            version: p.version.clone(),
            base_seed: p.base_seed,
            budget_sim_seconds: p.budget_sim_seconds,
            excursion: p.excursion,
            epsilon_cm: p.epsilon_cm,
            moved_threshold_cm: p.moved_threshold_cm,
            i2_threshold: p.i2_threshold,
            min_reproduction: p.min_reproduction,
            retests: p.retests,
            sample_every: p.sample_every,
        };
        let sequences: Vec<Vec<Seen>> = tables.iter().map(Seen::of).collect();
        for (finding, claim) in rules(&first.object) {
            let held = sequences.iter().filter(|s| claim.holds(s)).count();
            findings.push(FindingCount {
                object: first.object.clone(),
                finding: finding.to_string(),
                runs_holding: held,
                runs: tables.len(),
                interval: wilson_interval(held, tables.len()),
            });
        }
        for t in tables {
            let threshold = t.provenance.i2_threshold;
            for e in &t.entries {
                entries += 1;
                if let (Some(w), Some(a)) = (e.invariant_cm.get("wrist"), e.invariant_cm.get("arm"))
                    && w <= a
                {
                    wrist += 1;
                }
                let follows = e
                    .binding_frame
                    .as_ref()
                    .and_then(|f| e.i2.get(f).copied().flatten())
                    .is_some_and(|r| r < threshold);
                if follows {
                    i2 += 1;
                }
            }
        }
    }
    Findings {
        detect,
        findings,
        entries,
        wrist_at_most_arm: wrist,
        i2_below_threshold: i2,
        thresholds,
    }
}

impl Findings {
    /// As text: a line per finding, then the frame comparison.
    pub fn render(&self) -> String {
        let mut out = format!("Findings (detection rule {}):\n", self.detect);
        let width = self
            .findings
            .iter()
            .map(|f| f.finding.len())
            .max()
            .unwrap_or(0);
        for f in &self.findings {
            out.push_str(&format!(
                "  {:<9} {:<width$}  {}\n",
                f.object,
                f.finding,
                with_interval(f.runs_holding, f.runs)
            ));
        }
        out.push_str(&format!("  {}\n", self.frames_line()));
        out
    }

    /// The frame comparison over all entries, in one sentence.
    fn frames_line(&self) -> String {
        format!(
            "wrist-frame I1 ≤ arm-frame I1 for {} entries ({:.0}%); I2 below its threshold in the binding frame for {} of them.",
            with_interval(self.wrist_at_most_arm, self.entries),
            100.0 * self.wrist_at_most_arm as f64 / self.entries.max(1) as f64,
            self.i2_below_threshold
        )
    }

    /// As a Markdown section.
    pub fn markdown(&self) -> String {
        let mut out = format!(
            "\n## Findings across runs (detection rule `{}`)\n\nEach finding as the runs it holds in, of all runs, with the Wilson 95 % interval of that proportion; the paper reports each from its one run.\n\n| object | finding | runs (95 % interval) |\n|---|---|---|\n",
            self.detect
        );
        for f in &self.findings {
            out.push_str(&format!(
                "| {} | {} | {} |\n",
                f.object,
                f.finding,
                with_interval(f.runs_holding, f.runs)
            ));
        }
        out.push_str(&format!("\nAll objects: {}\n", self.frames_line()));
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seq(s: &str) -> Vec<Behavior> {
        parse_sequence(s).unwrap()
    }

    #[test]
    fn wilson_intervals_match_published_values() {
        // Newcombe (1998), Statistics in Medicine 17:857, table I: 81/263
        // gives 0.2553–0.3662; 15/148 gives 0.0624–0.1605; 0/20, 0–0.1611.
        let close =
            |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).abs() < 1e-4 && (a[1] - b[1]).abs() < 1e-4;
        assert!(close(wilson_interval(81, 263), [0.2553, 0.3662]));
        assert!(close(wilson_interval(15, 148), [0.0624, 0.1605]));
        assert!(close(wilson_interval(0, 20), [0.0, 0.1611]));
        // Symmetric, never empty, never outside [0, 1].
        let [lo, hi] = wilson_interval(30, 30);
        assert!(hi == 1.0 && (lo - 0.8865).abs() < 1e-4);
        assert_eq!(wilson_interval(0, 0), [0.0, 1.0]);
        let a = wilson_interval(21, 30);
        let b = wilson_interval(9, 30);
        assert!((a[0] - (1.0 - b[1])).abs() < 1e-12 && (a[1] - (1.0 - b[0])).abs() < 1e-12);
        assert_eq!(with_interval(26, 30), "26/30 (0.70–0.95)");
    }

    #[test]
    fn grasps_openings_and_lifts_are_recognised() {
        assert!(grasp_ending_in_arm_move(&seq("b3(0) b7 b4(+20)"), &[0.0]));
        assert!(grasp_ending_in_arm_move(
            &seq("b3(0) b2(-20) b7 b0(+20)"),
            &[0.0]
        ));
        assert!(!grasp_ending_in_arm_move(&seq("b3(0) b7 b1(+20)"), &[0.0]));
        // The grasp is made at the last touch before the close.
        assert!(!grasp_ending_in_arm_move(
            &seq("b3(0) b3(+10) b7 b4(+20)"),
            &[0.0]
        ));
        assert!(!grasp_ending_in_arm_move(&seq("b7 b3(0) b4(+20)"), &[0.0]));
        assert!(opening(&seq("b3(-10) b6 b0(-20)")));
        assert!(opening(&seq("b3(-10) b1(-20) b6 b0(-20)")));
        assert!(!opening(&seq("b3(-10) b6")));
        assert!(!opening(&seq("b6 b3(0) b0(-20)")));
        assert!(!opening(&seq("b3(-10) b6 b7 b0(-20)")));
        assert!(sliding(&seq("b6 b3(0) b0(-20)")));
        assert!(sliding(&seq("b3(+10) b7 b1(+20) b0(+20)")));
        assert!(!sliding(&seq("b0(-20) b3(0)")));
        assert!(!sliding(&seq("b3(0) b4(+20) b0(-20)")));
        assert!(!sliding(&seq("b0(+20) b6 b0(-20)")));
        assert!(lifts_after_close(&seq("b7 b3(0) b4(+20)")));
        assert!(!lifts_after_close(&seq("b4(+20) b7")));
    }

    #[test]
    fn rules_say_what_the_paper_found() {
        let holds = |object: &str, which: usize, entries: &[&str]| {
            let e: Vec<Seen> = entries
                .iter()
                .map(|s| Seen {
                    sequence: seq(s),
                    found_at: 0.0,
                })
                .collect();
            rules(object)[which].1.holds(&e)
        };
        assert!(holds("dumbbell", 0, &["b3(0) b7 b0(+20)"]));
        assert!(!holds("dumbbell", 0, &["b3(+10) b7 b0(+20)"]));
        assert!(holds("dumbbell", 1, &["b3(0) b7 b4(+20)"]));
        assert!(!holds("dumbbell", 1, &["b3(+10) b7 b4(+20)"]));
        // The lift came before the grasp at +10: it did not lift it.
        assert!(holds("dumbbell", 1, &["b7 b4(+20) b3(+10) b7"]));
        assert!(holds("beam", 0, &["b6 b3(0) b0(-20)"]));
        assert!(holds("beam", 1, &["b6 b3(0) b0(-20)"]));
        assert!(!holds("beam", 0, &["b7 b3(0) b4(+20)"]));
        assert!(holds("pi-frame", 0, &["b3(-10) b6 b0(-20)"]));
        assert!(!holds("h-frame", 0, &["b3(-10) b7 b0(-20)"]));
        assert!(holds("spindle", 0, &["b3(+10) b7 b4(+20)"]));
        assert!(!holds("spindle", 0, &["b3(0) b7 b4(+20)"]));
    }

    /// A finished table of `object` with these entries (sequence, I1 arm
    /// and wrist in cm, I2 in the wrist frame, which also bound).
    fn table(object: &str, entries: &[(&str, f64, f64, f64)]) -> TableJson {
        let entries: Vec<serde_json::Value> = entries
            .iter()
            .map(|(s, arm, wrist, i2)| {
                serde_json::json!({
                    "sequence": seq(s).iter().map(|b| b.to_string()).collect::<Vec<_>>(),
                    "invariant_cm": {"arm": arm, "wrist": wrist},
                    "i2": {"arm": null, "wrist": i2},
                    "frame_moved": {"arm": false, "wrist": true},
                    "binding_frame": "wrist",
                    "reproduction_rate": 1.0, "retests": 5, "times_found": 1,
                    "found_at_sim_seconds": 1.0
                })
            })
            .collect();
        serde_json::from_value(serde_json::json!({
            "object": object, "seed": 1, "sim_seconds": 1800.0, "retest_sim_seconds": 0.0,
            "behaviors_run": 10, "tests_run": 1, "restarts": 0, "complete": true,
            "entries": entries, "behavior_counts": {}, "shared_by_all": [],
            "wrist_frame_detects_all": true, "wrist_at_most_arm": 0,
            "provenance": {"version": "x", "seed": 1, "base_seed": 0, "budget_sim_seconds": 1800.0,
                "max_len": 4, "retests": 5, "epsilon_cm": 2.0, "moved_threshold_cm": 1.0,
                "detect": "follow", "sample_every": 10, "dt": 0.005, "solver": "s", "servers": []}
        }))
        .unwrap()
    }

    #[test]
    fn a_run_finding_is_timed_by_its_earliest_entry() {
        let mut t = table(
            "dumbbell",
            &[
                ("b3(0) b7 b0(+20)", 0.1, 0.1, 0.01),
                ("b3(0) b7 b4(+20)", 0.1, 0.1, 0.01),
                ("b3(+10) b7 b0(+20)", 0.1, 0.1, 0.01),
            ],
        );
        for (e, at) in t.entries.iter_mut().zip([700.0, 250.0, 10.0]) {
            e.found_at_sim_seconds = at;
        }
        let f = of_run(&t);
        assert_eq!(f.len(), 2);
        assert!(f[0].holds && f[1].holds);
        // The grasp at +10 came first, but it is not a touch-object(0) grasp.
        assert_eq!(f[0].found_at_sim_seconds, Some(250.0));
        // "No entry of a kind" has no time.
        assert_eq!(f[1].found_at_sim_seconds, None);
        let none = of_run(&table("dumbbell", &[]));
        assert!(!none[0].holds && none[0].found_at_sim_seconds.is_none());
    }

    #[test]
    fn findings_are_counted_over_runs() {
        let runs = vec![
            vec![
                table("dumbbell", &[("b3(0) b7 b0(+20)", 0.1, 0.1, 0.01)]),
                table("dumbbell", &[("b3(+10) b7 b4(+20)", 1.0, 0.5, 0.2)]),
                table("dumbbell", &[]),
            ],
            vec![table("beam", &[("b6 b3(0) b0(-20)", 1.7, 1.7, 0.6)])],
        ];
        let f = count(&runs);
        assert_eq!(f.detect, "follow");
        let holding: Vec<(String, usize, usize)> = f
            .findings
            .iter()
            .map(|c| (c.object.clone(), c.runs_holding, c.runs))
            .collect();
        assert_eq!(
            holding,
            [
                ("dumbbell".to_string(), 1, 3),
                ("dumbbell".to_string(), 2, 3),
                ("beam".to_string(), 1, 1),
                ("beam".to_string(), 1, 1),
            ]
        );
        assert_eq!(f.entries, 3);
        // Wrist ≤ arm: 0.1 ≤ 0.1, 0.5 ≤ 1.0, 1.7 ≤ 1.7.
        assert_eq!(f.wrist_at_most_arm, 3);
        // I2 below 0.5 in the binding frame: two of three.
        assert_eq!(f.i2_below_threshold, 2);
        assert_eq!(f.thresholds.epsilon_cm, 2.0);
        assert!(f.render().contains("3/3 (0.44–1.00) entries (100%)"));
    }
}
