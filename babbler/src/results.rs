//! The files a run writes, as types: `<object>.json` (the affordance table
//! with its candidates, counts, spending and provenance; also the
//! checkpoint of a run under way), `<object>.csv`, `<object>.repeat.json`,
//! the output of `run --json`; and the durable write they all go through.

use std::collections::BTreeMap;

use affordance_world::parse_sequence;
use serde::{Deserialize, Serialize};

use crate::budget::{Counts, RetestReport, Spending};
use crate::shape::Shape;
use crate::table::{DEFAULT_MIN_REPRODUCTION, Entry, Table, round};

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
    /// The server's version (its `Spec`); empty in tables made before it
    /// was recorded.
    #[serde(default)]
    pub server_version: String,
    /// The server's solver as its `Spec` publishes it: engine, iterations,
    /// stabilization iterations, contact frequency between moving bodies and
    /// with the table, damping, allowed error, prediction distance, contact
    /// recycling.
    pub solver: String,
    /// The server's arm model as its `Spec` publishes it: the model, the
    /// servos' response, the press bound and the table's stiffness; empty in
    /// tables made before it was recorded.
    #[serde(default)]
    pub arm: String,
    /// The friction of every pair of surfaces, and the rule for an object's
    /// own (from the server's `Spec.materials`; empty from servers that do
    /// not publish them).
    #[serde(default)]
    pub materials: String,
    /// The servers used.
    pub servers: Vec<String>,
    /// The folder of familiar objects' tables carried over (`--prior`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prior: Option<String>,
    /// How the walk chose its behaviors (`--strategy`).
    #[serde(default)]
    pub strategy: crate::strategy::Strategy,
    /// How babbling drew parameters (`--parameters`).
    #[serde(default = "default_parameters")]
    pub parameters: String,
    /// Under `continuous`: each slot's range (its values on a 0.1 grid).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parameter_ranges: Option<Vec<crate::parameters::SlotRange>>,
}

fn default_parameters() -> String {
    crate::parameters::Parameters::Discrete.name().to_string()
}

/// The solver of `spec` in words, as [`Provenance::solver`] records it.
pub fn solver_text(spec: &affordance_proto::v1::Spec) -> String {
    match &spec.solver {
        Some(s) => format!(
            "{}, {} iteration{}, {} stabilization iteration{}, contacts at {} Hz and with the table at {} Hz (damping ratio {}), allowed error {} mm, prediction distance {} mm, contact recycling {}",
            s.engine,
            s.iterations,
            plural(s.iterations),
            s.stabilization_iterations,
            plural(s.stabilization_iterations),
            s.contact_frequency_hz,
            s.table_contact_frequency_hz,
            s.contact_damping_ratio,
            s.allowed_error_m * 1000.0,
            s.prediction_distance_m * 1000.0,
            if s.contact_recycling { "on" } else { "off" }
        ),
        None => "not published by the server".to_string(),
    }
}

/// The arm model of `spec` in words, as [`Provenance::arm`] records it.
pub fn arm_text(spec: &affordance_proto::v1::Spec) -> String {
    match &spec.arm {
        Some(a) => format!(
            "{}, servos at {} rad/s, press bound {} N (read through {} ms), table contacts at {:e} N/m, touch force {} N, lower-arm hold {} N",
            a.model,
            a.servo_frequency_rad_s,
            a.press_bound_n,
            a.press_filter_s * 1000.0,
            a.table_stiffness_n_per_m,
            a.touch_force_n,
            a.lower_hold_n
        ),
        None => "not published by the server".to_string(),
    }
}

/// The materials table a server publishes, in one line: each material's
/// coefficient against itself and each surface, the hand on the table, the
/// rule for an object's own friction.
pub fn materials_text(spec: &affordance_proto::v1::Spec) -> String {
    if spec.materials.is_empty() {
        return "not published by the server".to_string();
    }
    let mut rows: Vec<String> = Vec::new();
    for p in &spec.materials {
        let row = format!("{} {}", p.surface, p.coefficient);
        match rows.last_mut() {
            Some(last) if last.starts_with(&format!("{}:", p.material)) => {
                last.push_str(&format!(", {row}"));
            }
            _ => rows.push(format!("{}: {row}", p.material)),
        }
    }
    let hand = spec
        .hand_on_table
        .as_ref()
        .map(|p| format!("; the hand on the table {}", p.coefficient))
        .unwrap_or_default();
    format!(
        "{}{hand}; an object's own friction by {}",
        rows.join("; "),
        spec.friction_rule
    )
}

fn plural(n: u32) -> &'static str {
    if n == 1 { "" } else { "s" }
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

/// The finished runs of `object` that `learn` wrote into `dir`:
/// `run-<r>/<object>.json` for r = 0, 1, … (`--repeat` above 1), or
/// `<object>.json` (a single run). A run not finished (a checkpoint) is an
/// error.
pub fn read_runs(dir: &std::path::Path, object: &str) -> Result<Vec<TableJson>, String> {
    let file = format!("{object}.json");
    let paths: Vec<std::path::PathBuf> = if dir.join("run-0").exists() {
        (0..)
            .map(|r| dir.join(format!("run-{r}")).join(&file))
            .take_while(|p| p.exists())
            .collect()
    } else {
        Some(dir.join(&file))
            .filter(|p| p.exists())
            .into_iter()
            .collect()
    };
    paths
        .iter()
        .map(|path| {
            let text =
                std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
            let table: TableJson =
                serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
            if !table.complete {
                return Err(format!("{}: the run is not finished", path.display()));
            }
            Ok(table)
        })
        .collect()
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
    /// The familiar object it was carried over from (`learn --prior`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from_prior: Option<String>,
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
            from_prior: e.from_prior.clone(),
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
            from_prior: self.from_prior.clone(),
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
    /// The object's shape as the learner saw it in its first observation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shape: Option<Shape>,
    /// The strategy's state at the end of babbling, under its name (for
    /// `prerequisite` what it did, for `progress` its model: its regions and
    /// how its choices were made; nothing for `random`). Read, this also
    /// holds any key of the file that no other field names; only the
    /// walk's own key is written.
    #[serde(flatten)]
    pub strategy_state: BTreeMap<String, serde_json::Value>,
    /// How a run with `--prior` spent its budget (absent without).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub aim: Option<crate::budget::AimReport>,
    /// Under `--parameters continuous`: the entries merged where they differ
    /// only in nearby parameters (see [`crate::parameters::merge_nearby`]),
    /// each group as intervals and how many entries it holds.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub merged: Vec<MergedEntries>,
    /// How it was made.
    pub provenance: Provenance,
}

/// Entries merged into intervals of their parameters.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct MergedEntries {
    /// The sequence with intervals: `touch-object(+4.1..+6.5) close-gripper`.
    pub sequence: String,
    /// Entries in the group.
    pub entries: usize,
    /// The runs they come from.
    pub runs: usize,
}

impl Provenance {
    /// The run settings (the flags that decide what a run finds) in which
    /// `self` and `other` differ, by flag name; empty when a checkpoint of
    /// one may be resumed with the other. Versions, the solver and the
    /// servers are what the run met, not settings, and are not compared.
    pub fn settings_differing_from(&self, other: &Provenance) -> Vec<&'static str> {
        let mut differ = Vec::new();
        let mut check = |same: bool, flag: &'static str| {
            if !same {
                differ.push(flag);
            }
        };
        check(self.seed == other.seed, "--seed");
        check(self.detect == other.detect, "--detect");
        check(self.i2_threshold == other.i2_threshold, "--i2-threshold");
        check(self.max_len == other.max_len, "--max-len");
        check(self.excursion == other.excursion, "--excursion");
        check(self.sample_every == other.sample_every, "--sample-every");
        check(
            self.budget_sim_seconds == other.budget_sim_seconds,
            "--sim-minutes",
        );
        check(self.retests == other.retests, "--retests");
        check(
            self.min_reproduction == other.min_reproduction,
            "--min-reproduction",
        );
        check(self.prior == other.prior, "--prior");
        check(self.strategy == other.strategy, "--strategy");
        check(self.parameters == other.parameters, "--parameters");
        differ
    }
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
            shape: None,
            aim: provenance.prior.is_some().then(|| counts.aim.clone()),
            strategy_state: counts
                .walk
                .state()
                .map(|v| (counts.walk.strategy().name().to_string(), v))
                .into_iter()
                .collect(),
            merged: if provenance.parameters == crate::parameters::Parameters::Continuous.name() {
                let seqs: Vec<Vec<affordance_world::Behavior>> =
                    table.reliable().map(|e| e.sequence.clone()).collect();
                crate::parameters::merge_nearby(&seqs)
                    .into_iter()
                    .map(|(sequence, members)| MergedEntries {
                        sequence,
                        entries: members.len(),
                        runs: 1,
                    })
                    .collect()
            } else {
                Vec::new()
            },
            provenance,
        }
    }

    /// The frames' names, as the first entry or candidate holds them.
    fn frames(&self) -> Option<Vec<String>> {
        self.entries
            .iter()
            .chain(&self.candidates)
            .next()
            .map(|e| e.invariant_cm.keys().cloned().collect())
    }

    /// The table back from its JSON form (to resume or verify): entries and
    /// candidates together, in the order they were found.
    pub fn table(&self) -> Result<(Table, Counts), String> {
        let frames = self
            .frames()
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
            walk: self.provenance.strategy.start(
                self.strategy_state
                    .get(self.provenance.strategy.name())
                    .filter(|v| !v.is_null()),
            )?,
            aim: self.aim.clone().unwrap_or_default(),
        };
        Ok((table, counts))
    }

    /// CSV: one row per entry and per candidate, with a column saying which.
    pub fn csv(&self) -> String {
        let frames = self.frames().unwrap_or_default();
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
    /// Under `--parameters continuous`: the entries of all runs merged where
    /// they differ only in nearby parameters, largest groups first.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub merged: Vec<MergedEntries>,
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
        let continuous = crate::parameters::Parameters::Continuous.name();
        let mut merged = Vec::new();
        if tables.iter().any(|t| t.provenance.parameters == continuous) {
            let (mut seqs, mut run_of) = (Vec::new(), Vec::new());
            for (r, t) in tables.iter().enumerate() {
                for e in &t.entries {
                    if let Ok(s) = affordance_world::parse_sequence(&e.sequence.join(" ")) {
                        seqs.push(s);
                        run_of.push(r);
                    }
                }
            }
            merged = crate::parameters::merge_nearby(&seqs)
                .into_iter()
                .map(|(sequence, members)| {
                    let mut runs: Vec<usize> = members.iter().map(|&m| run_of[m]).collect();
                    runs.dedup();
                    runs.sort_unstable();
                    runs.dedup();
                    MergedEntries {
                        sequence,
                        entries: members.len(),
                        runs: runs.len(),
                    }
                })
                .collect();
        }
        RepeatSummary {
            merged,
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
}

/// One behavior of `run --json`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct StepReport {
    /// The behavior, canonical long form.
    pub behavior: String,
    /// Whether the behavior bound the object.
    pub bound: bool,
    /// Whether each frame moved at the object.
    pub frame_moved: BTreeMap<String, bool>,
    /// Γ: I1 < ε in a frame that moved at the object.
    pub gamma: bool,
    /// I2 per frame (null where undefined).
    pub i2: BTreeMap<String, Option<f64>>,
    /// I1 per frame (cm, hundredths).
    pub invariant_cm: BTreeMap<String, f64>,
    /// Whether the object moved.
    pub moved: bool,
    /// Whether the object is out of the arm's reach after it.
    pub object_out_of_reach: bool,
    /// How the behavior ended (`completed`, `touched`, `blocked`,
    /// `timed-out`; `unspecified` from a server that does not say).
    pub outcome: String,
    /// Simulated time at its end (s).
    pub sim_time: f64,
}

/// The output of `run --json`: h0, then every behavior of the sequence
/// judged (h0 not listed), and how it was judged. The fields are in
/// alphabetical order, as the keys have always been written.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RunReport {
    /// The detection rule.
    pub detect: String,
    /// ε (cm).
    pub epsilon_cm: f64,
    /// The I2 threshold.
    pub i2_threshold: f64,
    /// The moved threshold (cm).
    pub moved_threshold_cm: f64,
    /// The object.
    pub object: String,
    /// The placement's seed.
    pub seed: u64,
    /// The behaviors after h0.
    pub steps: Vec<StepReport>,
    /// binding-affordances version.
    pub version: String,
}

/// `values` keyed by the frames' names.
pub fn per_frame<T>(frames: &[String], values: impl IntoIterator<Item = T>) -> BTreeMap<String, T> {
    frames.iter().cloned().zip(values).collect()
}

#[cfg(test)]
mod tests;
