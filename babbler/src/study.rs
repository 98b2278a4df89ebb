//! Studies (`babbler study`): every combination of object, strategy and
//! seed, each run a `learn` run; `study.json` with the runs (sorted by
//! object, strategy, seed) and, per object and strategy, the simulated
//! time to each of the paper's findings, the reliable entries at 5,
//! 10 and 30 minutes and how often each finding holds. A study can run in
//! shards (`--shard I/N`, I from 0 as Kubernetes' completion index) that
//! [`merge`] combines into the study one unsharded run would have written.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::findings::{RunFinding, of_run};
use crate::results::{EntryJson, TableJson};
use crate::strategy::Strategy;

/// The minutes at which a study counts the reliable entries found so far.
pub const CHECKPOINT_MINUTES: [u32; 3] = [5, 10, 30];

/// What a study is: everything that decides its runs.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Settings {
    /// The objects, by name.
    pub objects: Vec<String>,
    /// The strategies (written by name).
    pub strategies: Vec<Strategy>,
    /// Runs per object and strategy.
    pub repeat: u32,
    /// The user's seed: run r of an object has the seed `learn --seed S
    /// --repeat R` gives its run r (the same under every strategy).
    pub seed: u64,
    /// Simulated minutes per run.
    pub sim_minutes: f64,
    /// The learner's other settings, as `learn` takes them.
    pub learner: BTreeMap<String, String>,
}

/// One run: which, and what it found.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Run {
    /// The object.
    pub object: String,
    /// The strategy.
    pub strategy: Strategy,
    /// The run's seed (derived from the study's seed, the run and the object).
    pub seed: u64,
    /// Which run of the object and strategy (from 0).
    pub run: u32,
    /// Its table, relative to the study's folder.
    pub table: String,
    /// The affordance table: its reliable entries.
    pub entries: Vec<EntryJson>,
    /// Candidates that did not prove reliable.
    pub candidates: usize,
    /// Behaviors run (babbling and tests).
    pub behaviors_run: u64,
    /// Simulated seconds of the budget used.
    pub sim_seconds: f64,
    /// The paper's findings (`crate::findings`), and when each came true.
    pub findings: Vec<RunFinding>,
    /// Reliable entries found by 5, 10 and 30 simulated minutes.
    pub reliable_by_minute: BTreeMap<u32, usize>,
}

impl Run {
    /// The study's view of a finished table.
    pub fn of(table: &TableJson, strategy: Strategy, run: u32, path: String) -> Self {
        let reliable_by_minute = CHECKPOINT_MINUTES
            .iter()
            .map(|&m| {
                let by = f64::from(m) * 60.0;
                (
                    m,
                    table
                        .entries
                        .iter()
                        .filter(|e| e.found_at_sim_seconds <= by)
                        .count(),
                )
            })
            .collect();
        Run {
            object: table.object.clone(),
            strategy,
            seed: table.seed,
            run,
            table: path,
            entries: table.entries.clone(),
            candidates: table.candidates.len(),
            behaviors_run: table.behaviors_run,
            sim_seconds: table.sim_seconds,
            findings: of_run(table),
            reliable_by_minute,
        }
    }

    /// Where a study lists it: by object, strategy and seed (docs/babbler.md, studies).
    fn order(&self) -> (String, Strategy, u64, u32) {
        (self.object.clone(), self.strategy, self.seed, self.run)
    }

    fn key(&self) -> (String, Strategy, u32) {
        (self.object.clone(), self.strategy, self.run)
    }
}

/// A median and the quartiles around it.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Spread {
    /// The lower quartile.
    pub q1: Option<f64>,
    /// The median.
    pub median: Option<f64>,
    /// The upper quartile.
    pub q3: Option<f64>,
}

/// The `q`-quantile (0..=1) of `values`, interpolated between order
/// statistics; a `None` (a finding a run never reached) counts as later
/// than every time, and a quantile that falls on one is `None`.
pub fn quantile(values: &[Option<f64>], q: f64) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let mut x: Vec<f64> = values.iter().map(|v| v.unwrap_or(f64::INFINITY)).collect();
    x.sort_by(f64::total_cmp);
    let at = q * (x.len() - 1) as f64;
    let (lo, hi) = (at.floor() as usize, at.ceil() as usize);
    let v = if lo == hi {
        x[lo]
    } else {
        x[lo] + (x[hi] - x[lo]) * (at - lo as f64)
    };
    v.is_finite().then_some(v)
}

impl Spread {
    /// The spread of `values` (see [`quantile`]).
    pub fn of(values: &[Option<f64>]) -> Self {
        Spread {
            q1: quantile(values, 0.25),
            median: quantile(values, 0.5),
            q3: quantile(values, 0.75),
        }
    }
}

/// One finding over the runs of an object and strategy.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct FindingSummary {
    /// What it says.
    pub finding: String,
    /// Runs whose table holds it.
    pub holds_in: usize,
    /// Simulated seconds to it (for a finding that some entry exists):
    /// quartiles over the runs, a run that never reached it counted as
    /// later than all.
    pub time_sim_seconds: Option<Spread>,
}

/// The runs of one object under one strategy.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Summary {
    /// The object.
    pub object: String,
    /// The strategy.
    pub strategy: Strategy,
    /// Runs.
    pub runs: usize,
    /// Each finding.
    pub findings: Vec<FindingSummary>,
    /// Reliable entries by 5, 10 and 30 minutes: quartiles over the runs.
    pub reliable_by_minute: BTreeMap<u32, Spread>,
}

/// The summaries of `runs` (sorted as a study's are: by object and
/// strategy first), one per object and strategy.
pub fn summarize(runs: &[Run]) -> Vec<Summary> {
    let mut groups: Vec<(String, Strategy, Vec<&Run>)> = Vec::new();
    for r in runs {
        match groups.last_mut() {
            Some((o, s, g)) if *o == r.object && *s == r.strategy => g.push(r),
            _ => groups.push((r.object.clone(), r.strategy, vec![r])),
        }
    }
    groups
        .into_iter()
        .map(|(object, strategy, g)| {
            let findings = g[0]
                .findings
                .iter()
                .enumerate()
                .map(|(i, f)| {
                    let times: Vec<Option<f64>> = g
                        .iter()
                        .map(|r| r.findings[i].found_at_sim_seconds)
                        .collect();
                    let timed = g
                        .iter()
                        .any(|r| r.findings[i].found_at_sim_seconds.is_some());
                    FindingSummary {
                        finding: f.finding.clone(),
                        holds_in: g.iter().filter(|r| r.findings[i].holds).count(),
                        time_sim_seconds: timed.then(|| Spread::of(&times)),
                    }
                })
                .collect();
            let reliable_by_minute = CHECKPOINT_MINUTES
                .iter()
                .map(|&m| {
                    let counts: Vec<Option<f64>> = g
                        .iter()
                        .map(|r| r.reliable_by_minute.get(&m).map(|&n| n as f64))
                        .collect();
                    (m, Spread::of(&counts))
                })
                .collect();
            Summary {
                object,
                strategy,
                runs: g.len(),
                findings,
                reliable_by_minute,
            }
        })
        .collect()
}

/// `study.json`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Study {
    /// What decides the runs.
    pub settings: Settings,
    /// The shards whose runs this holds (`"I/N"`; `["all"]` unsharded).
    pub shards: Vec<String>,
    /// Whether every run of the settings is here.
    pub complete: bool,
    /// binding-affordances version.
    pub version: String,
    /// The servers the runs ran on (provenance only: the runs do not depend
    /// on them).
    pub servers: Vec<String>,
    /// The runs, sorted by object, strategy and seed.
    pub runs: Vec<Run>,
    /// Per object and strategy.
    pub summary: Vec<Summary>,
}

/// Every run of a study, sorted by object, strategy and run: (object,
/// strategy, run).
pub fn plan(settings: &Settings) -> Vec<(String, Strategy, u32)> {
    let mut objects = settings.objects.clone();
    objects.sort();
    let mut strategies = settings.strategies.clone();
    strategies.sort();
    let mut out = Vec::new();
    for o in &objects {
        for s in &strategies {
            for r in 0..settings.repeat {
                out.push((o.clone(), *s, r));
            }
        }
    }
    out
}

/// A shard `I/N` as typed (I from 0 to N−1).
pub fn parse_shard(text: &str) -> Result<(u32, u32), String> {
    let bad = || format!("{text:?} is not I/N with 0 <= I < N (e.g. 0/4)");
    let (i, n) = text.split_once('/').ok_or_else(bad)?;
    let (i, n): (u32, u32) = (
        i.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if n == 0 || i >= n {
        return Err(bad());
    }
    Ok((i, n))
}

/// The runs of shard `i` of `n`: every n-th of the plan, from the i-th.
pub fn shard_of<T: Clone>(plan: &[T], (i, n): (u32, u32)) -> Vec<T> {
    plan.iter()
        .skip(i as usize)
        .step_by(n as usize)
        .cloned()
        .collect()
}

impl Study {
    /// A study of `runs` (any order) made with `settings`.
    pub fn new(
        settings: Settings,
        shards: Vec<String>,
        servers: Vec<String>,
        mut runs: Vec<Run>,
    ) -> Self {
        runs.sort_by_key(Run::order);
        let complete = plan(&settings).len() == runs.len();
        Study {
            summary: summarize(&runs),
            settings,
            shards,
            complete,
            version: env!("CARGO_PKG_VERSION").to_string(),
            servers,
            runs,
        }
    }
}

/// Shards (or whole studies) of one study combined: their settings must be
/// the same, a run found twice must be the same both times, and the shards
/// are listed as given.
pub fn merge(parts: Vec<Study>) -> Result<Study, String> {
    let Some(first) = parts.first() else {
        return Err("nothing to merge".into());
    };
    let settings = first.settings.clone();
    let version = first.version.clone();
    let mut shards = Vec::new();
    let mut servers: Vec<String> = Vec::new();
    let mut runs: BTreeMap<(String, Strategy, u32), Run> = BTreeMap::new();
    for (i, p) in parts.into_iter().enumerate() {
        if p.settings != settings {
            return Err(format!(
                "part {} was made with other settings than part 1: {} against {}",
                i + 1,
                serde_json::to_string(&p.settings).unwrap_or_default(),
                serde_json::to_string(&settings).unwrap_or_default()
            ));
        }
        if p.version != version {
            return Err(format!(
                "part {} was made by binding-affordances {}, part 1 by {}",
                i + 1,
                p.version,
                version
            ));
        }
        for s in p.shards {
            if !shards.contains(&s) {
                shards.push(s);
            }
        }
        for s in p.servers {
            if !servers.contains(&s) {
                servers.push(s);
            }
        }
        for r in p.runs {
            match runs.get(&r.key()) {
                Some(old) if *old != r => {
                    return Err(format!(
                        "{} under {}, run {}, is in part {} with other results than in an earlier part",
                        r.object,
                        r.strategy,
                        r.run,
                        i + 1
                    ));
                }
                _ => {
                    runs.insert(r.key(), r);
                }
            }
        }
    }
    Ok(Study::new(
        settings,
        shards,
        servers,
        runs.into_values().collect(),
    ))
}

/// A spread as `median (q1–q3)`, `missing` standing for a quantile that
/// is not a number.
fn show_spread(s: &Spread, digits: usize, missing: &str) -> String {
    let f = |v: Option<f64>| v.map_or(missing.to_string(), |v| format!("{v:.digits$}"));
    format!("{} ({}–{})", f(s.median), f(s.q1), f(s.q3))
}

/// `study.md`: per finding, each strategy's median time (quartiles) and
/// how often it holds; then the reliable entries at 5, 10 and 30 minutes.
pub fn markdown(study: &Study) -> String {
    let s = &study.settings;
    let mut strategies = s.strategies.clone();
    strategies.sort();
    let mut out = format!(
        "# Study: {} strategies × {} objects × {} runs, {} simulated minutes each\n\n\
         Seed {}; the learner's settings: {}. Shards: {}. {} runs{}.\n\n\
         Times are the budget's clock (simulated s) when the candidate that later \
         proved reliable was found: the median over runs and the quartiles in \
         brackets, a run that never found it counting as later than all (∞ where \
         that decides it). `k/R`: the runs whose table holds the finding.\n",
        s.strategies.len(),
        s.objects.len(),
        s.repeat,
        s.sim_minutes,
        s.seed,
        s.learner
            .iter()
            .map(|(k, v)| format!("--{k} {v}"))
            .collect::<Vec<_>>()
            .join(" "),
        study.shards.join(", "),
        study.runs.len(),
        if study.complete {
            ""
        } else {
            " (incomplete: runs are missing)"
        }
    );
    let find = |object: &str, strategy: &Strategy| {
        study
            .summary
            .iter()
            .find(|x| x.object == object && x.strategy == *strategy)
    };
    // The paper's walk, against which the others' times are put.
    let paper = Strategy::default();
    let mut objects: Vec<String> = study.summary.iter().map(|x| x.object.clone()).collect();
    objects.dedup();
    out.push_str("\n## Findings: time to each, and how often it holds\n\n| object | finding |");
    for st in &strategies {
        out.push_str(&format!(" {st} |"));
    }
    if strategies.contains(&paper) && strategies.len() > 1 {
        for st in strategies.iter().filter(|x| **x != paper) {
            out.push_str(&format!(" {st} / {paper} (median) |"));
        }
    }
    out.push_str("\n|---|---|");
    let ratios = if strategies.contains(&paper) {
        strategies.len() - 1
    } else {
        0
    };
    for _ in 0..strategies.len() + ratios {
        out.push_str("---|");
    }
    out.push('\n');
    for o in &objects {
        let Some(any) = strategies.iter().find_map(|st| find(o, st)) else {
            continue;
        };
        for (i, f) in any.findings.iter().enumerate() {
            out.push_str(&format!("| {o} | {} |", f.finding));
            let mut medians = BTreeMap::new();
            for st in &strategies {
                match find(o, st).and_then(|x| x.findings.get(i)) {
                    Some(fs) => {
                        let time = fs
                            .time_sim_seconds
                            .as_ref()
                            .map(|t| {
                                medians.insert(*st, t.median);
                                format!("{} s, ", show_spread(t, 0, "∞"))
                            })
                            .unwrap_or_default();
                        out.push_str(&format!(
                            " {time}{} |",
                            crate::findings::with_interval(
                                fs.holds_in,
                                find(o, st).map_or(0, |x| x.runs)
                            )
                        ));
                    }
                    None => out.push_str(" |"),
                }
            }
            if ratios > 0 {
                let base = medians.get(&paper).copied().flatten();
                for st in strategies.iter().filter(|x| **x != paper) {
                    let r = match (base, medians.get(st).copied().flatten()) {
                        (Some(b), Some(x)) if b > 0.0 => format!("{:.2}", x / b),
                        _ => "—".into(),
                    };
                    out.push_str(&format!(" {r} |"));
                }
            }
            out.push('\n');
        }
    }
    out.push_str("\n## Reliable entries found by 5, 10 and 30 simulated minutes\n\nMedian (quartiles) over runs.\n\n| object | strategy |");
    for m in CHECKPOINT_MINUTES {
        out.push_str(&format!(" by {m} min |"));
    }
    out.push_str("\n|---|---|---|---|---|\n");
    for x in &study.summary {
        out.push_str(&format!("| {} | {} |", x.object, x.strategy));
        for m in CHECKPOINT_MINUTES {
            let s = x.reliable_by_minute.get(&m).cloned().unwrap_or_default();
            out.push_str(&format!(" {} |", show_spread(&s, 1, "—")));
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn named(name: &str) -> Strategy {
        name.parse().unwrap()
    }

    fn settings() -> Settings {
        Settings {
            objects: vec!["stick".into(), "beam".into()],
            strategies: vec![named("random"), named("progress")],
            repeat: 3,
            seed: 0,
            sim_minutes: 1.0,
            learner: BTreeMap::new(),
        }
    }

    fn run(object: &str, strategy: &str, r: u32, found: &[f64]) -> Run {
        Run {
            object: object.into(),
            strategy: named(strategy),
            seed: u64::from(r),
            run: r,
            table: String::new(),
            entries: Vec::new(),
            candidates: 0,
            behaviors_run: 0,
            sim_seconds: 60.0,
            findings: vec![RunFinding {
                finding: "f".into(),
                holds: !found.is_empty(),
                found_at_sim_seconds: found.first().copied(),
            }],
            reliable_by_minute: [(5, found.len())].into_iter().collect(),
        }
    }

    #[test]
    fn the_plan_is_sorted_and_shards_partition_it() {
        let plan = plan(&settings());
        assert_eq!(plan.len(), 12);
        assert_eq!(plan[0], ("beam".to_string(), named("progress"), 0));
        assert_eq!(plan[11], ("stick".to_string(), named("random"), 2));
        let mut all: Vec<_> = (0..5).flat_map(|i| shard_of(&plan, (i, 5))).collect();
        all.sort();
        assert_eq!(all, plan);
        assert_eq!(parse_shard("2/4"), Ok((2, 4)));
        for bad in ["4/4", "1/0", "x", "-1/3", "1/3/4"] {
            assert!(parse_shard(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn quantiles_count_a_finding_never_reached_as_latest() {
        let v = [Some(10.0), None, Some(30.0), Some(20.0)];
        assert_eq!(quantile(&v, 0.0), Some(10.0));
        assert_eq!(quantile(&v, 0.5), Some(25.0));
        assert_eq!(quantile(&v, 1.0), None);
        assert_eq!(quantile(&[None, None, Some(1.0)], 0.5), None);
        assert_eq!(quantile(&[], 0.5), None);
    }

    #[test]
    fn merged_shards_are_the_unsharded_study() {
        let s = settings();
        let runs: Vec<Run> = plan(&s)
            .into_iter()
            .map(|(o, st, r)| run(&o, st.name(), r, &[f64::from(r) * 10.0]))
            .collect();
        let whole = Study::new(
            s.clone(),
            vec!["all".into()],
            vec!["a".into()],
            runs.clone(),
        );
        assert!(whole.complete);
        let parts: Vec<Study> = (0..3)
            .map(|i| {
                Study::new(
                    s.clone(),
                    vec![format!("{i}/3")],
                    vec![format!("server-{i}")],
                    shard_of(&runs, (i, 3)),
                )
            })
            .collect();
        assert!(!parts[0].complete);
        let merged = merge(parts.clone()).unwrap();
        assert_eq!(merged.runs, whole.runs);
        assert_eq!(merged.summary, whole.summary);
        assert!(merged.complete);
        assert_eq!(merged.shards, ["0/3", "1/3", "2/3"]);
        // A part of another study, or a run that came out otherwise, is refused.
        let mut other = parts[1].clone();
        other.settings.seed = 1;
        assert!(merge(vec![parts[0].clone(), other]).is_err());
        let mut changed = parts[1].clone();
        changed.runs[0].sim_seconds += 1.0;
        assert!(merge(vec![parts[1].clone(), changed]).is_err());
        // The same part twice is no harm.
        assert_eq!(
            merge(vec![parts[2].clone(), parts[2].clone()])
                .unwrap()
                .runs
                .len(),
            4
        );
    }

    #[test]
    fn the_summary_counts_holds_and_times_per_object_and_strategy() {
        let runs = vec![
            run("beam", "random", 0, &[100.0]),
            run("beam", "random", 1, &[]),
            run("beam", "random", 2, &[300.0]),
        ];
        let s = summarize(&runs);
        assert_eq!(s.len(), 1);
        assert_eq!(s[0].findings[0].holds_in, 2);
        let t = s[0].findings[0].time_sim_seconds.clone().unwrap();
        assert_eq!(t.median, Some(300.0));
        assert_eq!(t.q1, Some(200.0));
        assert_eq!(t.q3, None);
        assert_eq!(s[0].reliable_by_minute[&5].median, Some(1.0));
        let md = markdown(&Study::new(settings(), vec!["all".into()], vec![], runs));
        assert!(
            md.contains("| beam | f | | 300 (200–∞) s, 2/3 (0.21–0.94) | — |"),
            "{md}"
        );
    }
}
