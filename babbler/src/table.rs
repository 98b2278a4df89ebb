//! The affordance table of one object: the candidates the learner found,
//! the reliable ones among them (the table proper: those whose re-tests
//! reproduced the binding at least at the reliability threshold), and what
//! can be read from the table beyond the paper — how often each behavior
//! appears (prerequisites), whether the wrist frame alone detects every
//! entry (compression). Printed as the paper prints it, and written as
//! JSON, CSV and Markdown.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use sim_server::{Behavior, behavior::format_sequence, parse_sequence};

use crate::budget::{Counts, RetestReport, Spending};
use crate::perception::Judgement;

/// The default reliability threshold: an entry's re-tests must bind at
/// least this often (SPEC §5).
pub const DEFAULT_MIN_REPRODUCTION: f64 = 0.8;

/// One learned sequence.
#[derive(Clone, Debug, PartialEq)]
pub struct Entry {
    /// The sequence, without the h0 that starts it.
    pub sequence: Vec<Behavior>,
    /// I1 of its last behavior per frame, when it first reproduced (m).
    pub invariants: Vec<f64>,
    /// I2 per frame at the same test (`None` where undefined).
    pub i2: Vec<Option<f64>>,
    /// Whether each frame moved at the object in that test.
    pub frame_moved: Vec<bool>,
    /// The frame in which the detection rule held in that test.
    pub binding_frame: Option<usize>,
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
    /// Every candidate, in the order found; the reliable ones are the table.
    pub entries: Vec<Entry>,
    /// The reliability threshold: the re-test rate an entry needs.
    pub min_reproduction: f64,
}

impl Table {
    /// An empty table over these frames, with the default reliability threshold.
    pub fn new(frames: Vec<String>) -> Self {
        Table {
            frames,
            entries: Vec::new(),
            min_reproduction: DEFAULT_MIN_REPRODUCTION,
        }
    }

    /// Number of candidates, reliable or not.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether no candidate was found.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Whether a candidate's re-tests reproduced it reliably.
    pub fn is_reliable(&self, e: &Entry) -> bool {
        e.reproduction_rate()
            .is_some_and(|r| r >= self.min_reproduction - 1e-12)
    }

    /// The affordance table proper: the reliable candidates.
    pub fn reliable(&self) -> impl Iterator<Item = &Entry> {
        self.entries.iter().filter(|e| self.is_reliable(e))
    }

    /// The candidates that are not (or not yet) reliable.
    pub fn unreliable(&self) -> impl Iterator<Item = &Entry> {
        self.entries.iter().filter(|e| !self.is_reliable(e))
    }

    /// Records a reproduced sequence with the judgement of its test: a new
    /// candidate, or one more finding of a known one (never a duplicate).
    pub fn record(&mut self, sequence: &[Behavior], j: &Judgement, at: f64) {
        if let Some(e) = self.entries.iter_mut().find(|e| e.sequence == sequence) {
            e.times_found += 1;
        } else {
            self.entries.push(Entry {
                sequence: sequence.to_vec(),
                invariants: j.invariants.clone(),
                i2: j.i2.clone(),
                frame_moved: j.frame_moved.clone(),
                binding_frame: j.binding_frame,
                times_found: 1,
                found_at: at,
                reproduction: None,
            });
        }
    }

    fn frame_index(&self, name: &str) -> Option<usize> {
        self.frames.iter().position(|f| f == name)
    }

    /// How many reliable entries each behavior appears in (each counted
    /// once per entry).
    pub fn behavior_counts(&self) -> BTreeMap<String, usize> {
        let mut counts = BTreeMap::new();
        for e in self.reliable() {
            let mut seen: Vec<String> = e.sequence.iter().map(|b| b.to_string()).collect();
            seen.sort();
            seen.dedup();
            for b in seen {
                *counts.entry(b).or_insert(0) += 1;
            }
        }
        counts
    }

    /// The behaviors every reliable entry contains (prerequisites of binding).
    pub fn shared_by_all(&self) -> Vec<String> {
        let n = self.reliable().count();
        if n == 0 {
            return Vec::new();
        }
        self.behavior_counts()
            .into_iter()
            .filter(|&(_, c)| c == n)
            .map(|(b, _)| b)
            .collect()
    }

    /// Whether I1 in frame `name` is below ε for every reliable entry.
    pub fn frame_detects_all(&self, name: &str, epsilon: f64) -> bool {
        let Some(i) = self.frame_index(name) else {
            return false;
        };
        self.reliable().all(|e| e.invariants[i] < epsilon)
    }

    /// Reliable entries whose I1 in `a` is at most that in `b`.
    pub fn count_at_most(&self, a: &str, b: &str) -> usize {
        match (self.frame_index(a), self.frame_index(b)) {
            (Some(i), Some(j)) => self
                .reliable()
                .filter(|e| e.invariants[i] <= e.invariants[j] + 1e-12)
                .count(),
            _ => 0,
        }
    }

    /// The table as the paper prints it (sequence without h0, I1 per frame
    /// in cm): the reliable entries, then a line on the other candidates.
    pub fn render(&self, object: &str) -> String {
        let width = self
            .reliable()
            .map(|e| e.text().len())
            .max()
            .unwrap_or(0)
            .max("Learned sequences".len() + object.len() + 3);
        let mut out = format!("{:<width$}", format!("Learned sequences ({object})"));
        for f in &self.frames {
            out.push_str(&format!("  {:>8}", format!("I1 {f}")));
        }
        out.push_str("  reproduced  found\n");
        for e in self.reliable() {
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
        if self.reliable().next().is_none() {
            out.push_str("(no reliable entries)\n");
        }
        let others = self.unreliable().count();
        out.push_str(&format!(
            "{} that did not reproduce reliably (below {:.0}% of their re-tests)\n",
            count_noun(others, "candidate"),
            self.min_reproduction * 100.0
        ));
        out
    }
}

/// "1 candidate", "3 candidates".
pub fn count_noun(n: usize, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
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
    /// Longest excursion of the walk from h0 (0: unbounded).
    #[serde(default)]
    pub excursion: usize,
    /// Re-tests per candidate.
    pub retests: u32,
    /// The reliability threshold: the re-test rate an entry needs.
    #[serde(default = "default_min_reproduction")]
    pub min_reproduction: f64,
    /// ε (cm).
    pub epsilon_cm: f64,
    /// The moved threshold (cm), for the object and for a frame at the object.
    pub moved_threshold_cm: f64,
    /// Γ2 = 1 when I2 is below this.
    #[serde(default = "default_i2_threshold")]
    pub i2_threshold: f64,
    /// The detection rule: `paper` or `follow`.
    #[serde(default = "default_detect")]
    pub detect: String,
    /// Physics steps between samples.
    pub sample_every: u32,
    /// Physics time step (s).
    pub dt: f64,
    /// Solver: iterations, stabilization iterations, contact frequency (Hz).
    pub solver: String,
    /// The servers used.
    pub servers: Vec<String>,
}

fn default_min_reproduction() -> f64 {
    DEFAULT_MIN_REPRODUCTION
}

fn default_i2_threshold() -> f64 {
    crate::perception::DEFAULT_I2_THRESHOLD
}

fn default_detect() -> String {
    crate::perception::Detect::Paper.name().to_string()
}

/// One entry (or candidate) in the JSON file.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct EntryJson {
    /// Behaviors in the canonical long form, without h0.
    pub sequence: Vec<String>,
    /// I1 of the last behavior per frame (cm), in the test that made it a candidate.
    pub invariant_cm: BTreeMap<String, f64>,
    /// I2 per frame in that test (null where undefined).
    #[serde(default)]
    pub i2: BTreeMap<String, Option<f64>>,
    /// Whether each frame moved at the object in that test.
    #[serde(default)]
    pub frame_moved: BTreeMap<String, bool>,
    /// The frame in which the detection rule held in that test.
    #[serde(default)]
    pub binding_frame: Option<String>,
    /// Fraction of re-tests that bound (null before re-testing).
    pub reproduction_rate: Option<f64>,
    /// Re-tests run.
    pub retests: u32,
    /// How many times babbling found it.
    pub times_found: u32,
    /// Simulated seconds into the budget when first found.
    pub found_at_sim_seconds: f64,
}

impl EntryJson {
    fn new(frames: &[String], e: &Entry) -> Self {
        EntryJson {
            sequence: e.sequence.iter().map(|b| b.to_string()).collect(),
            invariant_cm: frames
                .iter()
                .cloned()
                .zip(e.invariants.iter().map(|i| round(i * 100.0)))
                .collect(),
            i2: frames
                .iter()
                .cloned()
                .zip(
                    e.i2.iter()
                        .map(|r| r.map(|r| (r * 1000.0).round() / 1000.0)),
                )
                .collect(),
            frame_moved: frames
                .iter()
                .cloned()
                .zip(e.frame_moved.iter().copied())
                .collect(),
            binding_frame: e.binding_frame.and_then(|i| frames.get(i).cloned()),
            reproduction_rate: e.reproduction_rate(),
            retests: e.reproduction.map(|(_, n)| n).unwrap_or(0),
            times_found: e.times_found,
            found_at_sim_seconds: e.found_at,
        }
    }

    fn entry(&self, frames: &[String]) -> Result<Entry, String> {
        let sequence = parse_sequence(&self.sequence.join(" ")).map_err(|err| err.to_string())?;
        let get = |f: &String| {
            self.invariant_cm
                .get(f)
                .map(|v| v / 100.0)
                .ok_or_else(|| format!("an entry has no invariant_cm for frame {f:?}"))
        };
        Ok(Entry {
            sequence,
            invariants: frames.iter().map(get).collect::<Result<_, _>>()?,
            i2: frames
                .iter()
                .map(|f| self.i2.get(f).copied().flatten())
                .collect(),
            frame_moved: frames
                .iter()
                .map(|f| self.frame_moved.get(f).copied().unwrap_or(false))
                .collect(),
            binding_frame: self
                .binding_frame
                .as_ref()
                .and_then(|b| frames.iter().position(|f| f == b)),
            times_found: self.times_found,
            found_at: self.found_at_sim_seconds,
            reproduction: self
                .reproduction_rate
                .map(|r| ((r * f64::from(self.retests)).round() as u32, self.retests)),
        })
    }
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
    /// New placements after the object left reach or an h0 failed.
    pub restarts: u64,
    /// h0s (babbling and tests) that did not complete.
    #[serde(default)]
    pub h0_failures: u64,
    /// Sessions the server lost (restarted, expired); the learner went on
    /// from h0 in a new one.
    #[serde(default)]
    pub sessions_lost: u64,
    /// Behaviors run (babbling and tests) up to and including the first one
    /// that bound; absent when none did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first_binding_behaviors: Option<u64>,
    /// Whether the budget was spent and the candidates re-tested (false in
    /// a checkpoint of a run under way).
    pub complete: bool,
    /// The affordance table: the candidates that reproduced reliably.
    pub entries: Vec<EntryJson>,
    /// The other candidates, with their rates (null before re-testing).
    #[serde(default)]
    pub candidates: Vec<EntryJson>,
    /// How many entries each behavior appears in.
    pub behavior_counts: BTreeMap<String, usize>,
    /// The behaviors every entry contains.
    pub shared_by_all: Vec<String>,
    /// Whether the wrist frame alone detects every entry (I1 < ε).
    pub wrist_frame_detects_all: bool,
    /// Entries whose wrist-frame I1 is at most their arm-frame I1.
    pub wrist_at_most_arm: usize,
    /// Where the budget went: babbling, tests, placements, by behavior and by outcome.
    #[serde(default)]
    pub spending: Spending,
    /// What the re-tests cost, apart from the budget.
    #[serde(default)]
    pub retesting: RetestReport,
    /// How it was made.
    pub provenance: Provenance,
}

impl TableJson {
    /// The JSON form of `table`.
    pub fn new(
        object: &str,
        table: &Table,
        counts: &Counts,
        retesting: &RetestReport,
        complete: bool,
        provenance: Provenance,
    ) -> Self {
        let epsilon = provenance.epsilon_cm / 100.0;
        TableJson {
            object: object.to_string(),
            seed: provenance.seed,
            sim_seconds: counts.used,
            retest_sim_seconds: retesting.sim_seconds,
            behaviors_run: counts.behaviors,
            tests_run: counts.tests,
            restarts: counts.restarts,
            h0_failures: counts.h0_failures,
            sessions_lost: counts.sessions_lost,
            first_binding_behaviors: counts.first_binding,
            complete,
            entries: table
                .reliable()
                .map(|e| EntryJson::new(&table.frames, e))
                .collect(),
            candidates: table
                .unreliable()
                .map(|e| EntryJson::new(&table.frames, e))
                .collect(),
            behavior_counts: table.behavior_counts(),
            shared_by_all: table.shared_by_all(),
            wrist_frame_detects_all: table.frame_detects_all("wrist", epsilon),
            wrist_at_most_arm: table.count_at_most("wrist", "arm"),
            spending: counts.spending.clone(),
            retesting: retesting.clone(),
            provenance,
        }
    }

    /// The table back from its JSON form (to resume or verify): entries and
    /// candidates together, in the order they were found.
    pub fn table(&self) -> Result<(Table, Counts), String> {
        let frames: Vec<String> = self
            .entries
            .iter()
            .chain(&self.candidates)
            .next()
            .map(|e| e.invariant_cm.keys().cloned().collect())
            .unwrap_or_else(|| vec!["arm".into(), "wrist".into()]);
        let mut table = Table::new(frames.clone());
        table.min_reproduction = self.provenance.min_reproduction;
        for e in self.entries.iter().chain(&self.candidates) {
            table.entries.push(e.entry(&frames)?);
        }
        table
            .entries
            .sort_by(|a, b| a.found_at.total_cmp(&b.found_at));
        let counts = Counts {
            used: self.sim_seconds,
            behaviors: self.behaviors_run,
            tests: self.tests_run,
            restarts: self.restarts,
            h0_failures: self.h0_failures,
            sessions_lost: self.sessions_lost,
            first_binding: self.first_binding_behaviors,
            spending: self.spending.clone(),
        };
        Ok((table, counts))
    }

    /// CSV: one row per entry and per candidate, with a column saying which.
    pub fn csv(&self) -> String {
        let frames: Vec<String> = self
            .entries
            .iter()
            .chain(&self.candidates)
            .next()
            .map(|e| e.invariant_cm.keys().cloned().collect())
            .unwrap_or_default();
        let mut out = String::from("object,kind,sequence");
        for f in &frames {
            out.push_str(&format!(",i1_{f}_cm,i2_{f},frame_moved_{f}"));
        }
        out.push_str(",reproduction_rate,retests,times_found,found_at_sim_seconds\n");
        let rows = self
            .entries
            .iter()
            .map(|e| ("entry", e))
            .chain(self.candidates.iter().map(|e| ("candidate", e)));
        for (kind, e) in rows {
            out.push_str(&format!(
                "{},{kind},\"{}\"",
                self.object,
                e.sequence.join(" ")
            ));
            for f in &frames {
                let i2 =
                    e.i2.get(f)
                        .copied()
                        .flatten()
                        .map(|v| v.to_string())
                        .unwrap_or_default();
                let moved = e.frame_moved.get(f).copied().unwrap_or(false);
                out.push_str(&format!(",{},{i2},{moved}", e.invariant_cm[f]));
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

/// A value per frame, formatted for a report cell.
fn cell(map: &BTreeMap<String, f64>, frame: &str) -> String {
    map.get(frame)
        .map(|v| format!("{v:.1}"))
        .unwrap_or_default()
}

fn i2_cell(e: &EntryJson, frame: &str) -> String {
    match e.i2.get(frame).copied().flatten() {
        Some(v) => format!("{v:.2}"),
        None => "—".into(),
    }
}

/// The Markdown report of several objects' tables.
pub fn markdown_report(tables: &[TableJson]) -> String {
    let mut out = String::from("# Affordance tables\n\n");
    if let Some(p) = tables.first().map(|t| &t.provenance) {
        out.push_str(&format!(
            "binding-affordances {}, base seed {}, budget {} simulated s per object, max length {}, excursions of up to {} behaviors from h0, \
             detection rule `{}`, ε = {} cm, moved threshold {} cm, I2 threshold {}, \
             {} re-tests per candidate and entries at ≥ {:.0}% of them, \
             a sample every {} steps of {} s, solver {}.\n\n",
            p.version, p.base_seed, p.budget_sim_seconds, p.max_len, p.excursion, p.detect, p.epsilon_cm,
            p.moved_threshold_cm, p.i2_threshold, p.retests, p.min_reproduction * 100.0,
            p.sample_every, p.dt, p.solver
        ));
    }
    out.push_str("| object | entries | candidates | behaviors run | shared by all entries | wrist frame detects all | wrist I1 ≤ arm I1 |\n|---|---|---|---|---|---|---|\n");
    for t in tables {
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {}/{} |\n",
            t.object,
            t.entries.len(),
            t.candidates.len(),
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
             | sequence | I1 arm (cm) | I1 wrist (cm) | I2 arm | I2 wrist | reproduced | found |\n|---|---|---|---|---|---|---|\n",
            t.object, t.seed, t.sim_seconds, t.retest_sim_seconds
        ));
        for e in &t.entries {
            let rate = e
                .reproduction_rate
                .map(|r| format!("{:.0}% of {}", r * 100.0, e.retests))
                .unwrap_or_else(|| "—".into());
            out.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {} |\n",
                e.sequence.join(" "),
                cell(&e.invariant_cm, "arm"),
                cell(&e.invariant_cm, "wrist"),
                i2_cell(e, "arm"),
                i2_cell(e, "wrist"),
                rate,
                e.times_found
            ));
        }
        if t.entries.is_empty() {
            out.push_str("| (none) | | | | | | |\n");
        }
        let mut counts: Vec<_> = t.behavior_counts.iter().collect();
        counts.sort_by(|a, b| b.1.cmp(a.1).then(a.0.cmp(b.0)));
        if !counts.is_empty() {
            let list: Vec<String> = counts.iter().map(|(b, c)| format!("{b} ×{c}")).collect();
            out.push_str(&format!("\nBehaviors in entries: {}.\n", list.join(", ")));
        }
        let rates: Vec<String> = t
            .candidates
            .iter()
            .map(|c| {
                let r = c
                    .reproduction_rate
                    .map(|r| format!("{:.0}%", r * 100.0))
                    .unwrap_or_else(|| "—".into());
                format!("`{}` {r}", c.sequence.join(" "))
            })
            .collect();
        out.push_str(&format!(
            "\n{} that did not reproduce reliably{}{}\n",
            count_noun(t.candidates.len(), "candidate"),
            if rates.is_empty() { "." } else { ": " },
            rates.join(", ")
        ));
        out.push_str(&spending_markdown(&t.spending, &t.retesting));
    }
    out
}

/// Where a run's simulated time went, as a short Markdown paragraph.
fn spending_markdown(s: &Spending, r: &RetestReport) -> String {
    let total = s.total().max(1e-9);
    let pct = |x: f64| 100.0 * x / total;
    let mut kinds: Vec<_> = s.by_behavior.iter().collect();
    kinds.sort_by(|a, b| b.1.seconds.total_cmp(&a.1.seconds));
    let kinds: Vec<String> = kinds
        .iter()
        .map(|(k, v)| {
            format!(
                "{k} {:.0}% ({} × {:.1} s)",
                pct(v.seconds),
                v.count,
                v.seconds / v.count.max(1) as f64
            )
        })
        .collect();
    let outcomes: Vec<String> = s
        .by_outcome
        .iter()
        .map(|(k, v)| format!("{k} {:.0}%", pct(v.seconds)))
        .collect();
    format!(
        "\nBudget: babbling {:.0}%, tests {:.0}%, new placements {:.0}%; by behavior: {}; by how behaviors ended: {}. \
         Re-tests apart: {} runs, {:.0} simulated s, {} setups drawn again.\n",
        pct(s.babbling.seconds),
        pct(s.tests.seconds),
        pct(s.placements.seconds),
        kinds.join(", "),
        outcomes.join(", "),
        r.runs,
        r.sim_seconds,
        r.redrawn
    )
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

    /// A judgement with these I1s, both frames moved at the object.
    fn judged(invariants: &[f64]) -> Judgement {
        Judgement {
            invariants: invariants.to_vec(),
            i2: invariants.iter().map(|i| Some(i / 0.05)).collect(),
            frame_moved: vec![true; invariants.len()],
            moved: true,
            gamma: true,
            binding_frame: Some(0),
        }
    }

    fn provenance(retests: u32) -> Provenance {
        Provenance {
            version: "x".into(),
            seed: 1,
            base_seed: 0,
            budget_sim_seconds: 100.0,
            max_len: 4,
            excursion: 6,
            retests,
            min_reproduction: 0.8,
            epsilon_cm: 2.0,
            moved_threshold_cm: 1.0,
            i2_threshold: 0.5,
            detect: "paper".into(),
            sample_every: 10,
            dt: 0.005,
            solver: "s".into(),
            servers: vec![],
        }
    }

    #[test]
    fn a_sequence_found_again_is_counted_not_duplicated() {
        let mut t = Table::new(vec!["arm".into(), "wrist".into()]);
        t.record(&seq("b3(0) b7 b4(+20)"), &judged(&[0.01, 0.002]), 10.0);
        t.record(&seq("b3(0) b7 b4(+20)"), &judged(&[0.5, 0.5]), 20.0);
        t.record(&seq("b3(0) b7 b0(+20)"), &judged(&[0.001, 0.001]), 30.0);
        t.record(&seq("b0(+20)"), &judged(&[0.019, 0.03]), 40.0);
        assert_eq!(t.len(), 3);
        assert_eq!(t.entries[0].times_found, 2);
        assert_eq!(t.entries[0].invariants, [0.01, 0.002]);
        // Only re-tested candidates at or above the threshold are the table.
        assert_eq!(t.reliable().count(), 0);
        t.entries[0].reproduction = Some((5, 5));
        t.entries[1].reproduction = Some((4, 5));
        t.entries[2].reproduction = Some((3, 5));
        assert_eq!(t.reliable().count(), 2);
        assert_eq!(t.shared_by_all(), ["close-gripper", "touch-object(0)"]);
        assert!(t.frame_detects_all("wrist", 0.02));
        assert_eq!(t.count_at_most("wrist", "arm"), 2);
        let text = t.render("dumbbell");
        assert!(text.contains("touch-object(0) close-gripper lift-arm(+20)"));
        assert!(!text.contains("\nrotate-arm(+20)"), "{text}");
        assert!(
            text.contains("1 candidate that did not reproduce reliably"),
            "{text}"
        );
    }

    #[test]
    fn the_json_form_round_trips() {
        let mut t = Table::new(vec!["arm".into(), "wrist".into()]);
        t.record(&seq("b6 b3(0) b0(-20)"), &judged(&[0.017, 0.0171]), 1.5);
        t.entries[0].reproduction = Some((3, 5));
        t.record(&seq("b7 b3(0) b0(+20)"), &judged(&[0.015, 0.015]), 2.5);
        t.entries[1].reproduction = Some((5, 5));
        let counts = Counts {
            used: 12.0,
            behaviors: 40,
            tests: 3,
            restarts: 1,
            h0_failures: 2,
            sessions_lost: 1,
            first_binding: Some(17),
            spending: Spending::default(),
        };
        let p = provenance(5);
        let j = TableJson::new("beam", &t, &counts, &RetestReport::default(), true, p);
        assert_eq!(j.entries.len(), 1);
        assert_eq!(j.candidates.len(), 1);
        assert_eq!(j.candidates[0].i2["wrist"], Some(0.342));
        let text = serde_json::to_string(&j).unwrap();
        let back: TableJson = serde_json::from_str(&text).unwrap();
        assert_eq!(back, j);
        let (t2, c2) = back.table().unwrap();
        // Sequences, rates and counts come back exactly; the invariants as
        // the file rounds them.
        for (a, b) in t2.entries.iter().zip(&t.entries) {
            assert_eq!(a.sequence, b.sequence);
            assert_eq!(a.reproduction, b.reproduction);
            assert_eq!(a.frame_moved, b.frame_moved);
        }
        assert_eq!(t2.entries.len(), 2);
        assert_eq!(c2, counts);
        let csv = j.csv();
        assert!(
            csv.contains(
                "beam,candidate,\"open-gripper touch-object(0) rotate-arm(-20)\",1.7,0.34,true,1.71,0.342,true,0.6,5,1,1.5"
            ),
            "{csv}"
        );
        assert!(csv.contains("beam,entry,\"close-gripper"), "{csv}");
        assert!(markdown_report(&[j]).contains("| beam | 1 | 1 |"));
    }

    #[test]
    fn repeated_runs_count_each_sequence_once_per_run() {
        let p = provenance(5);
        let counts = Counts::default();
        let run = |seqs: &[&str], rate: u32| {
            let mut t = Table::new(vec!["arm".into(), "wrist".into()]);
            for s in seqs {
                t.record(&seq(s), &judged(&[0.01, 0.01]), 0.0);
                t.entries.last_mut().unwrap().reproduction = Some((rate, 2));
            }
            TableJson::new(
                "stick",
                &t,
                &counts,
                &RetestReport::default(),
                true,
                p.clone(),
            )
        };
        // The third run's candidate did not reproduce: it is in no table.
        let summary = RepeatSummary::new(&[
            run(&["b3(0) b7 b4(+20)", "b0(+20)"], 2),
            run(&["b3(0) b7 b4(+20)"], 2),
            run(&["b6"], 1),
        ]);
        assert_eq!(summary.runs, 3);
        let first = &summary.sequences[0];
        assert_eq!(
            first.sequence,
            "touch-object(0) close-gripper lift-arm(+20)"
        );
        assert_eq!(first.runs, 2);
        assert_eq!(first.mean_reproduction_rate, Some(1.0));
        assert_eq!(summary.sequences.len(), 2);
        assert!(summary.render().contains("2/3  touch-object(0)"));
        assert!(summary.markdown().contains("| 2/3 | 100% |"));
    }
}
