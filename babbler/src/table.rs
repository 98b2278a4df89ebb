//! The affordance table of one object: its entries, and what can be read
//! from them beyond the paper — how often each behavior appears
//! (prerequisites), whether the wrist frame alone detects every entry
//! (compression) and how reliably each entry reproduces. Printed as the
//! paper prints it, and written as JSON, CSV and Markdown.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use sim_server::{Behavior, behavior::format_sequence, parse_sequence};

/// One learned sequence.
#[derive(Clone, Debug, PartialEq)]
pub struct Entry {
    /// The sequence, without the h0 that starts it.
    pub sequence: Vec<Behavior>,
    /// I1 of its last behavior per frame, when it first reproduced (m).
    pub invariants: Vec<f64>,
    /// How many times babbling found it.
    pub times_found: u32,
    /// Simulated seconds into the budget when it was first found.
    pub found_at: f64,
    /// Re-tests that bound, of those run.
    pub reproduction: Option<(u32, u32)>,
}

impl Entry {
    /// The sequence in the canonical long form.
    pub fn text(&self) -> String {
        format_sequence(&self.sequence)
    }

    /// The fraction of re-tests that bound.
    pub fn reproduction_rate(&self) -> Option<f64> {
        self.reproduction.map(|(b, n)| {
            if n == 0 {
                0.0
            } else {
                f64::from(b) / f64::from(n)
            }
        })
    }
}

/// The table of one object.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// Frame names, in the order of every entry's invariants.
    pub frames: Vec<String>,
    /// Entries, in the order they were found.
    pub entries: Vec<Entry>,
}

impl Table {
    /// An empty table over these frames.
    pub fn new(frames: Vec<String>) -> Self {
        Table {
            frames,
            entries: Vec::new(),
        }
    }

    /// Number of entries.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether the table is empty.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Records a reproduced sequence: a new entry, or one more finding of a
    /// known one (never a duplicate).
    pub fn record(&mut self, sequence: &[Behavior], invariants: &[f64], at: f64) {
        if let Some(e) = self.entries.iter_mut().find(|e| e.sequence == sequence) {
            e.times_found += 1;
        } else {
            self.entries.push(Entry {
                sequence: sequence.to_vec(),
                invariants: invariants.to_vec(),
                times_found: 1,
                found_at: at,
                reproduction: None,
            });
        }
    }

    fn frame_index(&self, name: &str) -> Option<usize> {
        self.frames.iter().position(|f| f == name)
    }

    /// How many entries each behavior appears in (each counted once per entry).
    pub fn behavior_counts(&self) -> BTreeMap<String, usize> {
        let mut counts = BTreeMap::new();
        for e in &self.entries {
            let mut seen: Vec<String> = e.sequence.iter().map(|b| b.to_string()).collect();
            seen.sort();
            seen.dedup();
            for b in seen {
                *counts.entry(b).or_insert(0) += 1;
            }
        }
        counts
    }

    /// The behaviors every entry contains (prerequisites of binding).
    pub fn shared_by_all(&self) -> Vec<String> {
        let n = self.entries.len();
        if n == 0 {
            return Vec::new();
        }
        self.behavior_counts()
            .into_iter()
            .filter(|&(_, c)| c == n)
            .map(|(b, _)| b)
            .collect()
    }

    /// Whether I1 in frame `name` is below ε for every entry.
    pub fn frame_detects_all(&self, name: &str, epsilon: f64) -> bool {
        let Some(i) = self.frame_index(name) else {
            return false;
        };
        self.entries.iter().all(|e| e.invariants[i] < epsilon)
    }

    /// Entries whose I1 in `a` is at most that in `b`.
    pub fn count_at_most(&self, a: &str, b: &str) -> usize {
        match (self.frame_index(a), self.frame_index(b)) {
            (Some(i), Some(j)) => self
                .entries
                .iter()
                .filter(|e| e.invariants[i] <= e.invariants[j] + 1e-12)
                .count(),
            _ => 0,
        }
    }

    /// The table as the paper prints it: sequence without h0, I1 per frame in cm.
    pub fn render(&self, object: &str) -> String {
        let width = self
            .entries
            .iter()
            .map(|e| e.text().len())
            .max()
            .unwrap_or(0)
            .max("Learned sequences".len() + object.len() + 3);
        let mut out = format!("{:<width$}", format!("Learned sequences ({object})"));
        for f in &self.frames {
            out.push_str(&format!("  {:>8}", format!("I1 {f}")));
        }
        out.push_str("  reproduced  found\n");
        for e in &self.entries {
            out.push_str(&format!("{:<width$}", e.text()));
            for i in &e.invariants {
                // The value the JSON and the report hold (cm to 0.01), so all three agree.
                out.push_str(&format!("  {:>8.1}", round(i * 100.0)));
            }
            let rate = e
                .reproduction
                .map(|(b, n)| format!("{b}/{n}"))
                .unwrap_or_else(|| "-".into());
            out.push_str(&format!("  {rate:>10}  {:>5}\n", e.times_found));
        }
        if self.entries.is_empty() {
            out.push_str("(no entries)\n");
        }
        out
    }
}

/// How a table was made.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Provenance {
    /// binding-affordances version.
    pub version: String,
    /// The seed of this object's run.
    pub seed: u64,
    /// The seed the user gave (`--seed`), from which this one derives.
    pub base_seed: u64,
    /// Budget of simulated seconds.
    pub budget_sim_seconds: f64,
    /// Longest test sequence after h0.
    pub max_len: usize,
    /// Re-tests per entry.
    pub retests: u32,
    /// ε (cm).
    pub epsilon_cm: f64,
    /// The moved threshold (cm).
    pub moved_threshold_cm: f64,
    /// Physics steps between samples.
    pub sample_every: u32,
    /// Physics time step (s).
    pub dt: f64,
    /// Solver: iterations, stabilization iterations, contact frequency (Hz).
    pub solver: String,
    /// The servers used.
    pub servers: Vec<String>,
}

/// One entry in the JSON file.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct EntryJson {
    /// Behaviors in the canonical long form, without h0.
    pub sequence: Vec<String>,
    /// I1 of the last behavior per frame (cm).
    pub invariant_cm: BTreeMap<String, f64>,
    /// Fraction of re-tests that bound (null before re-testing).
    pub reproduction_rate: Option<f64>,
    /// Re-tests run.
    pub retests: u32,
    /// How many times babbling found it.
    pub times_found: u32,
    /// Simulated seconds into the budget when first found.
    pub found_at_sim_seconds: f64,
}

/// `<object>.json`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct TableJson {
    /// The object.
    pub object: String,
    /// This run's seed.
    pub seed: u64,
    /// Simulated seconds of the budget used.
    pub sim_seconds: f64,
    /// Simulated seconds the re-tests took, apart from the budget.
    pub retest_sim_seconds: f64,
    /// Behaviors run (babbling and tests).
    pub behaviors_run: u64,
    /// Test sequences replayed.
    pub tests_run: u64,
    /// New placements after the object left reach.
    pub restarts: u64,
    /// Behaviors run (babbling and tests) up to and including the first one
    /// that bound; absent when none did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first_binding_behaviors: Option<u64>,
    /// Whether the budget was spent (false in a checkpoint of a run under way).
    pub complete: bool,
    /// The entries.
    pub entries: Vec<EntryJson>,
    /// How many entries each behavior appears in.
    pub behavior_counts: BTreeMap<String, usize>,
    /// The behaviors every entry contains.
    pub shared_by_all: Vec<String>,
    /// Whether the wrist frame alone detects every entry (I1 < ε).
    pub wrist_frame_detects_all: bool,
    /// Entries whose wrist-frame I1 is at most their arm-frame I1.
    pub wrist_at_most_arm: usize,
    /// How it was made.
    pub provenance: Provenance,
}

impl TableJson {
    /// The JSON form of `table`.
    pub fn new(
        object: &str,
        table: &Table,
        counts: &crate::learner::Counts,
        retest_sim_seconds: f64,
        complete: bool,
        provenance: Provenance,
    ) -> Self {
        let epsilon = provenance.epsilon_cm / 100.0;
        TableJson {
            object: object.to_string(),
            seed: provenance.seed,
            sim_seconds: counts.used,
            retest_sim_seconds,
            behaviors_run: counts.behaviors,
            tests_run: counts.tests,
            restarts: counts.restarts,
            first_binding_behaviors: counts.first_binding,
            complete,
            entries: table
                .entries
                .iter()
                .map(|e| EntryJson {
                    sequence: e.sequence.iter().map(|b| b.to_string()).collect(),
                    invariant_cm: table
                        .frames
                        .iter()
                        .cloned()
                        .zip(e.invariants.iter().map(|i| round(i * 100.0)))
                        .collect(),
                    reproduction_rate: e.reproduction_rate(),
                    retests: e.reproduction.map(|(_, n)| n).unwrap_or(0),
                    times_found: e.times_found,
                    found_at_sim_seconds: e.found_at,
                })
                .collect(),
            behavior_counts: table.behavior_counts(),
            shared_by_all: table.shared_by_all(),
            wrist_frame_detects_all: table.frame_detects_all("wrist", epsilon),
            wrist_at_most_arm: table.count_at_most("wrist", "arm"),
            provenance,
        }
    }

    /// The table back from its JSON form (to resume or verify).
    pub fn table(&self) -> Result<(Table, crate::learner::Counts), String> {
        let frames: Vec<String> = self
            .entries
            .first()
            .map(|e| e.invariant_cm.keys().cloned().collect())
            .unwrap_or_else(|| vec!["arm".into(), "wrist".into()]);
        let mut table = Table::new(frames.clone());
        for e in &self.entries {
            let sequence = parse_sequence(&e.sequence.join(" ")).map_err(|err| err.to_string())?;
            table.entries.push(Entry {
                sequence,
                invariants: frames.iter().map(|f| e.invariant_cm[f] / 100.0).collect(),
                times_found: e.times_found,
                found_at: e.found_at_sim_seconds,
                reproduction: e
                    .reproduction_rate
                    .map(|r| ((r * f64::from(e.retests)).round() as u32, e.retests)),
            });
        }
        let counts = crate::learner::Counts {
            used: self.sim_seconds,
            behaviors: self.behaviors_run,
            tests: self.tests_run,
            restarts: self.restarts,
            first_binding: self.first_binding_behaviors,
        };
        Ok((table, counts))
    }

    /// CSV: one row per entry.
    pub fn csv(&self) -> String {
        let frames: Vec<String> = self
            .entries
            .first()
            .map(|e| e.invariant_cm.keys().cloned().collect())
            .unwrap_or_default();
        let mut out = String::from("object,sequence");
        for f in &frames {
            out.push_str(&format!(",i1_{f}_cm"));
        }
        out.push_str(",reproduction_rate,retests,times_found,found_at_sim_seconds\n");
        for e in &self.entries {
            out.push_str(&format!("{},\"{}\"", self.object, e.sequence.join(" ")));
            for f in &frames {
                out.push_str(&format!(",{}", e.invariant_cm[f]));
            }
            let rate = e
                .reproduction_rate
                .map(|r| r.to_string())
                .unwrap_or_default();
            out.push_str(&format!(
                ",{rate},{},{},{}\n",
                e.retests, e.times_found, e.found_at_sim_seconds
            ));
        }
        out
    }
}

fn round(x: f64) -> f64 {
    (x * 100.0).round() / 100.0
}

/// The Markdown report of several objects' tables.
pub fn markdown_report(tables: &[TableJson]) -> String {
    let mut out = String::from("# Affordance tables\n\n");
    if let Some(p) = tables.first().map(|t| &t.provenance) {
        out.push_str(&format!(
            "binding-affordances {}, base seed {}, budget {} simulated s per object, max length {}, \
             {} re-tests per entry, ε = {} cm, moved threshold {} cm, a sample every {} steps of {} s, solver {}.\n\n",
            p.version, p.base_seed, p.budget_sim_seconds, p.max_len, p.retests, p.epsilon_cm,
            p.moved_threshold_cm, p.sample_every, p.dt, p.solver
        ));
    }
    out.push_str("| object | entries | behaviors run | shared by all entries | wrist frame detects all | wrist I1 ≤ arm I1 |\n|---|---|---|---|---|---|\n");
    for t in tables {
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} | {}/{} |\n",
            t.object,
            t.entries.len(),
            t.behaviors_run,
            if t.shared_by_all.is_empty() {
                "—".to_string()
            } else {
                t.shared_by_all.join(", ")
            },
            if t.wrist_frame_detects_all {
                "yes"
            } else {
                "no"
            },
            t.wrist_at_most_arm,
            t.entries.len()
        ));
    }
    for t in tables {
        out.push_str(&format!(
            "\n## {}\n\nSeed {}; {:.0} simulated s of babbling and tests, {:.0} s of re-tests.\n\n\
             | sequence | I1 arm (cm) | I1 wrist (cm) | reproduced | found |\n|---|---|---|---|---|\n",
            t.object, t.seed, t.sim_seconds, t.retest_sim_seconds
        ));
        for e in &t.entries {
            let get = |f: &str| {
                e.invariant_cm
                    .get(f)
                    .map(|v| format!("{v:.1}"))
                    .unwrap_or_default()
            };
            let rate = e
                .reproduction_rate
                .map(|r| format!("{:.0}% of {}", r * 100.0, e.retests))
                .unwrap_or_else(|| "—".into());
            out.push_str(&format!(
                "| {} | {} | {} | {} | {} |\n",
                e.sequence.join(" "),
                get("arm"),
                get("wrist"),
                rate,
                e.times_found
            ));
        }
        if t.entries.is_empty() {
            out.push_str("| (none) | | | | |\n");
        }
        let mut counts: Vec<_> = t.behavior_counts.iter().collect();
        counts.sort_by(|a, b| b.1.cmp(a.1).then(a.0.cmp(b.0)));
        if !counts.is_empty() {
            let list: Vec<String> = counts.iter().map(|(b, c)| format!("{b} ×{c}")).collect();
            out.push_str(&format!("\nBehaviors in entries: {}.\n", list.join(", ")));
        }
    }
    out
}

/// One sequence across repeated runs.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RepeatedSequence {
    /// The sequence, canonical long form.
    pub sequence: String,
    /// In how many runs it entered the table.
    pub runs: usize,
    /// Its mean reproduction rate over those runs (null without re-tests).
    pub mean_reproduction_rate: Option<f64>,
}

/// `<object>.repeat.json`: what `learn --repeat R` found across its runs.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RepeatSummary {
    /// The object.
    pub object: String,
    /// Number of runs.
    pub runs: usize,
    /// The seeds of the runs.
    pub seeds: Vec<u64>,
    /// Every sequence found, most runs first.
    pub sequences: Vec<RepeatedSequence>,
}

impl RepeatSummary {
    /// The summary of one object's runs.
    pub fn new(tables: &[TableJson]) -> Self {
        let mut by: BTreeMap<String, (usize, Vec<f64>)> = BTreeMap::new();
        for t in tables {
            for e in &t.entries {
                let slot = by.entry(e.sequence.join(" ")).or_default();
                slot.0 += 1;
                slot.1.extend(e.reproduction_rate);
            }
        }
        let mut sequences: Vec<RepeatedSequence> = by
            .into_iter()
            .map(|(sequence, (runs, rates))| RepeatedSequence {
                sequence,
                runs,
                mean_reproduction_rate: (!rates.is_empty())
                    .then(|| rates.iter().sum::<f64>() / rates.len() as f64),
            })
            .collect();
        sequences.sort_by(|a, b| b.runs.cmp(&a.runs).then(a.sequence.cmp(&b.sequence)));
        RepeatSummary {
            object: tables.first().map(|t| t.object.clone()).unwrap_or_default(),
            runs: tables.len(),
            seeds: tables.iter().map(|t| t.seed).collect(),
            sequences,
        }
    }

    /// As text: the sequences found in more than one run, then a count of the rest.
    pub fn render(&self) -> String {
        let mut out = format!("{} across {} runs:\n", self.object, self.runs);
        let once = self.sequences.iter().filter(|s| s.runs == 1).count();
        for s in self.sequences.iter().filter(|s| s.runs > 1) {
            out.push_str(&format!("  {:>3}/{}  {}\n", s.runs, self.runs, s.sequence));
        }
        out.push_str(&format!("  and {once} sequences found in one run only\n"));
        out
    }

    /// As a Markdown section.
    pub fn markdown(&self) -> String {
        let mut out = format!(
            "\n## {} across {} runs\n\n| sequence | runs | mean reproduction |\n|---|---|---|\n",
            self.object, self.runs
        );
        for s in &self.sequences {
            let rate = s
                .mean_reproduction_rate
                .map(|r| format!("{:.0}%", r * 100.0))
                .unwrap_or_else(|| "—".into());
            out.push_str(&format!(
                "| {} | {}/{} | {rate} |\n",
                s.sequence, s.runs, self.runs
            ));
        }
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
    fn a_sequence_found_again_is_counted_not_duplicated() {
        let mut t = Table::new(vec!["arm".into(), "wrist".into()]);
        t.record(&seq("b3(0) b7 b4(+20)"), &[0.01, 0.002], 10.0);
        t.record(&seq("b3(0) b7 b4(+20)"), &[0.5, 0.5], 20.0);
        t.record(&seq("b3(0) b7 b0(+20)"), &[0.001, 0.001], 30.0);
        assert_eq!(t.len(), 2);
        assert_eq!(t.entries[0].times_found, 2);
        assert_eq!(t.entries[0].invariants, [0.01, 0.002]);
        assert_eq!(t.shared_by_all(), ["close-gripper", "touch-object(0)"]);
        assert!(t.frame_detects_all("wrist", 0.02));
        assert_eq!(t.count_at_most("wrist", "arm"), 2);
        assert!(
            t.render("dumbbell")
                .contains("touch-object(0) close-gripper lift-arm(+20)")
        );
    }

    #[test]
    fn the_json_form_round_trips() {
        let mut t = Table::new(vec!["arm".into(), "wrist".into()]);
        t.record(&seq("b6 b3(0) b0(-20)"), &[0.017, 0.0171], 1.5);
        t.entries[0].reproduction = Some((3, 5));
        let counts = crate::learner::Counts {
            used: 12.0,
            behaviors: 40,
            tests: 3,
            restarts: 1,
            first_binding: Some(17),
        };
        let p = Provenance {
            version: "x".into(),
            seed: 1,
            base_seed: 0,
            budget_sim_seconds: 100.0,
            max_len: 4,
            retests: 5,
            epsilon_cm: 2.0,
            moved_threshold_cm: 1.0,
            sample_every: 10,
            dt: 0.005,
            solver: "s".into(),
            servers: vec![],
        };
        let j = TableJson::new("beam", &t, &counts, 4.0, true, p);
        let text = serde_json::to_string(&j).unwrap();
        let back: TableJson = serde_json::from_str(&text).unwrap();
        assert_eq!(back, j);
        let (t2, c2) = back.table().unwrap();
        assert_eq!(t2.entries[0].sequence, t.entries[0].sequence);
        assert_eq!(t2.entries[0].reproduction, Some((3, 5)));
        assert_eq!(c2, counts);
        assert!(
            j.csv()
                .contains("\"open-gripper touch-object(0) rotate-arm(-20)\",1.7,1.71,0.6,5,1,1.5")
        );
        assert!(markdown_report(&[j]).contains("| beam | 1 |"));
    }

    #[test]
    fn repeated_runs_count_each_sequence_once_per_run() {
        let p = Provenance {
            version: "x".into(),
            seed: 1,
            base_seed: 0,
            budget_sim_seconds: 1.0,
            max_len: 4,
            retests: 2,
            epsilon_cm: 2.0,
            moved_threshold_cm: 1.0,
            sample_every: 10,
            dt: 0.005,
            solver: "s".into(),
            servers: vec![],
        };
        let counts = crate::learner::Counts::default();
        let run = |seqs: &[&str], rate: u32| {
            let mut t = Table::new(vec!["arm".into(), "wrist".into()]);
            for s in seqs {
                t.record(&seq(s), &[0.01, 0.01], 0.0);
                t.entries.last_mut().unwrap().reproduction = Some((rate, 2));
            }
            TableJson::new("stick", &t, &counts, 0.0, true, p.clone())
        };
        let summary = RepeatSummary::new(&[
            run(&["b3(0) b7 b4(+20)", "b0(+20)"], 2),
            run(&["b3(0) b7 b4(+20)"], 1),
            run(&["b6"], 0),
        ]);
        assert_eq!(summary.runs, 3);
        let first = &summary.sequences[0];
        assert_eq!(
            first.sequence,
            "touch-object(0) close-gripper lift-arm(+20)"
        );
        assert_eq!(first.runs, 2);
        assert_eq!(first.mean_reproduction_rate, Some(0.75));
        assert_eq!(summary.sequences.len(), 3);
        assert!(summary.render().contains("2/3  touch-object(0)"));
        assert!(summary.markdown().contains("| 2/3 | 75% |"));
    }
}
