//! The command line: every command's arguments, and the checks that
//! belong to them.

use std::path::PathBuf;

use affordance_world::{Catalogue, ObjectKind, parse_sequence};
use anyhow::{Context, bail};
use babbler::client::Target;
use babbler::experiment::{self, Plan};
use clap::{Args, Parser, Subcommand};

/// Learns which behavior sequences bind an object to the robot's body.
#[derive(Parser, Debug)]
#[command(version, about)]
pub(crate) struct Cli {
    #[command(flatten)]
    pub(crate) global: Global,
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(Args, Debug)]
pub(crate) struct Global {
    /// A sim-server to use (repeatable). With none, one is started in this
    /// process and used over loopback gRPC.
    #[arg(long = "server", global = true, value_parser = affordance_proto::connect::parse_server_url)]
    pub(crate) servers: Vec<String>,
    /// Bearer token for the servers (also BABBLER_TOKEN).
    #[arg(long, global = true, env = "BABBLER_TOKEN", hide_env_values = true)]
    pub(crate) token: Option<String>,
    /// PEM certificate of the CA that signed the servers' TLS certificates.
    #[arg(long, global = true)]
    pub(crate) ca_cert: Option<PathBuf>,
    /// An objects file (TOML; repeatable): user-defined objects for the
    /// embedded server, beside the seven. Not with --server: load them on
    /// that server (`sim-server --objects`).
    #[arg(long = "objects", global = true, value_name = "FILE")]
    pub(crate) objects: Vec<PathBuf>,
}

#[derive(Subcommand, Debug)]
pub(crate) enum Command {
    /// Babble with one object (or all seven in parallel) and write its
    /// affordance table.
    Learn(LearnArgs),
    /// Run h0 and then a sequence; print every behavior's invariants.
    Run(RunArgs),
    /// Re-run a learned table's sequences and report which still bind.
    Verify(VerifyArgs),
    /// Without running a behavior: the entries of familiar objects' tables
    /// expected to bind on an object, from its shape as first seen.
    Predict(PredictArgs),
    /// An affordance map: the binding rate at every value of one behavior's
    /// parameter, followed by a fixed sequence.
    Map(MapArgs),
    /// Every combination of objects, strategies and seeds, each a `learn`
    /// run: study.json, study.md and plots (`study merge` combines shards).
    Study(StudyArgs),
}

#[derive(Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
pub(crate) struct StudyArgs {
    #[command(subcommand)]
    pub(crate) action: Option<StudyAction>,
    /// `all` (every object the server offers) or names separated by commas.
    #[arg(long)]
    pub(crate) object: Option<String>,
    /// The strategies, separated by commas.
    #[arg(
        long,
        default_value = "random,prerequisite,progress",
        value_delimiter = ','
    )]
    pub(crate) strategies: Vec<babbler::learner::Strategy>,
    /// Runs per object and strategy; run r has the seed `learn --repeat`
    /// gives its run r.
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub(crate) repeat: u32,
    /// Simulated minutes per run.
    #[arg(long, default_value_t = 30.0)]
    pub(crate) sim_minutes: f64,
    /// Seed; every run's seed derives from it.
    #[arg(long, default_value_t = 0)]
    pub(crate) seed: u64,
    #[command(flatten)]
    pub(crate) learner: LearnerSettings,
    /// Run one share of the runs: `I/N`, I from 0 to N-1 (as Kubernetes'
    /// JOB_COMPLETION_INDEX); `study merge` combines the shards.
    #[arg(long)]
    pub(crate) shard: Option<String>,
    /// Runs at once (default: twice the cores, at most 16, per server).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
    pub(crate) jobs: Option<u32>,
    /// Output folder: study.json, study.md, plots/, and each run's table
    /// in <strategy>/run-<r>/.
    #[arg(long, default_value = "study")]
    pub(crate) out: PathBuf,
    /// Keep the runs found finished in --out, and resume the unfinished.
    #[arg(long)]
    pub(crate) resume: bool,
}

#[derive(Subcommand, Debug)]
pub(crate) enum StudyAction {
    /// Combine the folders of a study's shards (or of whole studies with
    /// the same settings) into one.
    Merge(MergeArgs),
}

#[derive(Args, Debug)]
pub(crate) struct MergeArgs {
    /// The folders, each with its study.json.
    #[arg(required = true)]
    pub(crate) dirs: Vec<PathBuf>,
    /// Where the merged study goes (the runs' tables are copied there).
    #[arg(long)]
    pub(crate) out: PathBuf,
    /// Write the study even when runs are missing (else that is an error).
    #[arg(long)]
    pub(crate) partial: bool,
}

#[derive(Args, Debug)]
pub(crate) struct LearnArgs {
    /// An object name (the seven's, or one of --objects), or `all` (every
    /// object the server offers).
    #[arg(long)]
    pub(crate) object: String,
    /// Simulated minutes of babbling and tests per object.
    #[arg(long, default_value_t = 30.0)]
    pub(crate) sim_minutes: f64,
    /// Seed; each object's seed derives from it.
    #[arg(long, default_value_t = 0)]
    pub(crate) seed: u64,
    #[command(flatten)]
    pub(crate) learner: LearnerSettings,
    /// Output folder.
    #[arg(long, default_value = "results")]
    pub(crate) out: PathBuf,
    /// Continue an interrupted run from the tables in --out.
    #[arg(long)]
    pub(crate) resume: bool,
    /// Run the learner this many times per object, with derived seeds (in
    /// --out/run-<r>/), and report in how many runs each sequence entered
    /// the table.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub(crate) repeat: u32,
    /// Also draw PNG plots into --out/plots/ (entries against simulated
    /// time; I1 arm against wrist) and embed them in report.md.
    #[arg(long)]
    pub(crate) plots: bool,
    /// A folder of familiar objects' tables (as learn writes them): their
    /// entries that the object's shape predicts are tested first, on the
    /// budget, and enter the table marked with where they came from.
    #[arg(long, value_name = "DIR")]
    pub(crate) prior: Option<PathBuf>,
    /// How the walk chooses its behaviors: `random` (the paper's),
    /// `prerequisite` (excursions start more often with the pairs of
    /// behaviors the candidates so far open with, as the evidence grows) or
    /// `progress` (by learning progress: where the outcome of a behavior in
    /// its context is becoming predictable).
    #[arg(long, default_value = "random")]
    pub(crate) strategy: babbler::learner::Strategy,
}

/// The learner's settings, shared by `learn` and `study`.
#[derive(Args, Debug)]
pub(crate) struct LearnerSettings {
    /// Longest test sequence, in behaviors after h0.
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..=10))]
    pub(crate) max_len: u32,
    /// Longest excursion of the random walk: a new sequence from h0 after
    /// this many exploratory behaviors without a binding (0: never).
    #[arg(long, default_value_t = babbler::learner::DEFAULT_EXCURSION as u32, value_parser = clap::value_parser!(u32).range(0..=1000))]
    pub(crate) excursion: u32,
    /// Re-tests of every candidate, from h0 and fresh placements (0: none,
    /// and then no candidate is reliable).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(0..=1000))]
    pub(crate) retests: u32,
    /// The reliability threshold: a candidate enters the affordance table
    /// when at least this fraction of its re-tests bind (0..=1).
    #[arg(long, default_value_t = babbler::table::DEFAULT_MIN_REPRODUCTION)]
    pub(crate) min_reproduction: f64,
    #[command(flatten)]
    pub(crate) detection: Detection,
    /// Physics steps between samples.
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub(crate) sample_every: u32,
    /// How babbling draws parameters: `discrete` (the paper's values) or
    /// `continuous` (from ranges around them, on a 0.1 grid: rotations
    /// 10..30° either way, touch-object -15..15 cm in thirds, lift-arm
    /// 15..25 cm, lower-arm 0..5 cm; recorded in the table).
    #[arg(long, default_value = "discrete")]
    pub(crate) parameters: babbler::parameters::Parameters,
}

impl LearnerSettings {
    pub(crate) fn check(&self) -> anyhow::Result<()> {
        if !(0.0..=1.0).contains(&self.min_reproduction) {
            bail!(Usage(format!(
                "--min-reproduction {} must be a fraction between 0 and 1",
                self.min_reproduction
            )));
        }
        self.detection.check()
    }

    /// The plan of a run with these settings.
    pub(crate) fn plan(&self, sim_minutes: f64, seed: u64, out: PathBuf) -> Plan {
        Plan {
            budget_sim_seconds: sim_minutes * 60.0,
            seed,
            max_len: self.max_len as usize,
            excursion: self.excursion as usize,
            retests: self.retests,
            min_reproduction: self.min_reproduction,
            detection: self.detection.settings(),
            sample_every: self.sample_every,
            out,
            resume: false,
            repeat: 1,
            prior: None,
            strategy: Default::default(),
            parameters: self.parameters,
        }
    }

    /// As a study records them.
    pub(crate) fn recorded(&self) -> std::collections::BTreeMap<String, String> {
        [
            ("max-len", self.max_len.to_string()),
            ("excursion", self.excursion.to_string()),
            ("retests", self.retests.to_string()),
            ("min-reproduction", self.min_reproduction.to_string()),
            ("detect", self.detection.detect.name().to_string()),
            ("i2-threshold", self.detection.i2_threshold.to_string()),
            ("sample-every", self.sample_every.to_string()),
            ("parameters", self.parameters.name().to_string()),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect()
    }
}

pub(crate) fn check_sim_minutes(m: f64) -> anyhow::Result<()> {
    if !(m.is_finite() && m > 0.0 && m <= 100_000.0) {
        bail!(Usage(format!(
            "--sim-minutes {m} must be a positive number of minutes"
        )));
    }
    Ok(())
}

#[derive(Args, Debug)]
pub(crate) struct MapArgs {
    /// The object.
    #[arg(long)]
    pub(crate) object: String,
    /// The parameter swept: `name(A..B step S)`, e.g.
    /// `touch-object(-15..15 step 1)`.
    #[arg(long)]
    pub(crate) sweep: String,
    /// The behaviors after the swept one, e.g. `close-gripper lift-arm(+20)`;
    /// the last is judged.
    #[arg(long)]
    pub(crate) then: String,
    /// Tries at every value, from h0 and fresh placements.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=100))]
    pub(crate) tries: u32,
    /// Seed of the placements.
    #[arg(long, default_value_t = 0)]
    pub(crate) seed: u64,
    #[command(flatten)]
    pub(crate) detection: Detection,
    /// Print JSON on stdout instead of text.
    #[arg(long)]
    pub(crate) json: bool,
    /// Also draw the map as PNG: the rate against the parameter, the
    /// object's outline beneath.
    #[arg(long, value_name = "FILE")]
    pub(crate) plot: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub(crate) struct PredictArgs {
    /// The new object.
    #[arg(long)]
    pub(crate) object: String,
    /// A folder of familiar objects' tables (as learn writes them).
    #[arg(long, value_name = "DIR")]
    pub(crate) prior: PathBuf,
    /// Seed of the placement the object is seen at.
    #[arg(long, default_value_t = 0)]
    pub(crate) seed: u64,
    /// Print JSON on stdout instead of text.
    #[arg(long)]
    pub(crate) json: bool,
}

/// How perception decides that a behavior bound the object.
#[derive(Args, Debug, Clone)]
pub(crate) struct Detection {
    /// The detection rule: `paper` (the object moved and I1 < ε in a frame
    /// that moved at the object) or `follow` (also I2 below --i2-threshold
    /// in that frame).
    #[arg(long, default_value = "paper")]
    pub(crate) detect: babbler::perception::Detect,
    /// Γ2 = 1 when I2 is below this (used by --detect follow).
    #[arg(long, default_value_t = babbler::perception::DEFAULT_I2_THRESHOLD)]
    pub(crate) i2_threshold: f64,
}

impl Detection {
    pub(crate) fn check(&self) -> anyhow::Result<()> {
        babbler::perception::check_i2_threshold(self.i2_threshold)
            .map_err(|e| Usage(format!("--i2-threshold {e}")))?;
        Ok(())
    }

    pub(crate) fn settings(&self) -> experiment::Detection {
        experiment::Detection {
            detect: self.detect,
            i2_threshold: self.i2_threshold,
        }
    }
}

#[derive(Args, Debug)]
pub(crate) struct RunArgs {
    /// The object.
    #[arg(long)]
    pub(crate) object: String,
    /// Seed of the placement.
    #[arg(long, default_value_t = 0)]
    pub(crate) seed: u64,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub(crate) json: bool,
    #[command(flatten)]
    pub(crate) detection: Detection,
    /// Write an animated GIF of h0 and the sequence to this file, with
    /// frames from inside every behavior.
    #[arg(long, value_name = "FILE.gif")]
    pub(crate) video: Option<PathBuf>,
    /// The video's frame size.
    #[arg(long, default_value = "320x240", value_parser = babbler::video::parse_size, requires = "video")]
    pub(crate) video_size: (u32, u32),
    /// The video's camera: oblique (the arm and the object) or overhead (the
    /// observation's camera).
    #[arg(long, default_value = "oblique", value_parser = ["oblique", "overhead"], requires = "video")]
    pub(crate) camera: String,
    /// A video frame every this many samples (a sample is 10 physics steps,
    /// 50 ms, by default).
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..=1000), requires = "video")]
    pub(crate) frame_every: u32,
    /// The sequence, e.g. "touch-object(0) close-gripper lift-arm(+20)".
    pub(crate) sequence: String,
}

#[derive(Args, Debug)]
pub(crate) struct VerifyArgs {
    /// A table written by `learn`, or the JSON of `predict` (to measure
    /// its predictions).
    #[arg(long)]
    pub(crate) table: PathBuf,
    /// Verify with another object than the table's.
    #[arg(long)]
    pub(crate) object: Option<String>,
    /// Seed of the placements.
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    /// Replays of every entry.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub(crate) tries: u32,
    /// The detection rule (default: the one the table was learned with).
    #[arg(long)]
    pub(crate) detect: Option<babbler::perception::Detect>,
    /// The I2 threshold (default: the table's).
    #[arg(long)]
    pub(crate) i2_threshold: Option<f64>,
}

/// A mistake in what the user typed: exit code 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub(crate) struct Usage(pub(crate) String);

pub(crate) fn parse_object(catalogue: &Catalogue, name: &str) -> anyhow::Result<ObjectKind> {
    catalogue
        .find(name)
        .map_err(|e| Usage(e.to_string()).into())
}

/// A name checked before anything starts: against the seven and the files
/// of --objects for the embedded server; for remote servers only a name
/// that no server could offer (the servers' own lists are read later).
pub(crate) fn check_object(catalogue: &Catalogue, remote: bool, name: &str) -> anyhow::Result<()> {
    if remote {
        return Ok(());
    }
    parse_object(catalogue, name).map(|_| ())
}

/// The objects the servers offer, from their specifications: the seven and
/// what their objects files define. Every server must offer the same, and
/// publish the same specification otherwise (version, physics, layout,
/// behaviors): one study, one physics.
pub(crate) fn remote_catalogue(connections: &[Target]) -> anyhow::Result<Catalogue> {
    let mut first: Option<(Catalogue, affordance_proto::v1::Spec, &str)> = None;
    for conn in connections {
        let mut spec = babbler::client::fetch_spec(conn)?;
        let catalogue = babbler::experiment::catalogue_from_spec(&spec)
            .map_err(|e| anyhow::anyhow!("{}: {e}", conn.url))?;
        spec.objects.clear();
        match &first {
            None => first = Some((catalogue, spec, &conn.url)),
            Some((c, _, url)) if *c != catalogue => bail!(Usage(format!(
                "{url} and {} offer different objects: give servers loaded with the same objects files",
                conn.url
            ))),
            Some((_, s, url)) if *s != spec => bail!(Usage(format!(
                "{url} (version {}) and {} (version {}) publish different specifications (their version, physics or behaviors): a run or study uses servers of one version",
                s.version, conn.url, spec.version
            ))),
            Some(_) => {}
        }
    }
    Ok(first.map(|(c, _, _)| c).unwrap_or_default())
}

impl LearnArgs {
    /// What was typed, checked before anything starts.
    pub(crate) fn check(&self, catalogue: &Catalogue, remote: bool) -> anyhow::Result<()> {
        if self.object != "all" {
            check_object(catalogue, remote, &self.object)?;
        }
        check_sim_minutes(self.sim_minutes)?;
        self.learner.check()?;
        if let Some(dir) = &self.prior {
            babbler::prior::read_prior(dir, &self.object).map_err(Usage)?;
        }
        Ok(())
    }
}

impl RunArgs {
    /// What was typed, checked before anything starts.
    pub(crate) fn check(&self, catalogue: &Catalogue, remote: bool) -> anyhow::Result<()> {
        self.detection.check()?;
        check_object(catalogue, remote, &self.object)?;
        parse_sequence(&self.sequence).map_err(|e| Usage(format!("the sequence: {e}")))?;
        Ok(())
    }
}

impl MapArgs {
    /// What was typed, checked before anything starts.
    pub(crate) fn check(&self, catalogue: &Catalogue, remote: bool) -> anyhow::Result<()> {
        check_object(catalogue, remote, &self.object)?;
        self.detection.check()?;
        babbler::map::parse_sweep(&self.sweep).map_err(|e| Usage(format!("--sweep {e}")))?;
        parse_sequence(&self.then).map_err(|e| Usage(format!("--then: {e}")))?;
        Ok(())
    }
}

impl PredictArgs {
    /// What was typed, checked before anything starts.
    pub(crate) fn check(&self, catalogue: &Catalogue, remote: bool) -> anyhow::Result<()> {
        check_object(catalogue, remote, &self.object)?;
        babbler::prior::read_prior(&self.prior, &self.object).map_err(Usage)?;
        Ok(())
    }
}

impl StudyArgs {
    /// What was typed, checked before anything starts.
    pub(crate) fn check(&self, catalogue: &Catalogue, remote: bool) -> anyhow::Result<()> {
        let Some(objects) = &self.object else {
            bail!(Usage("study needs --object all or --object a,b".into()));
        };
        if !remote {
            study_objects(catalogue, objects)?;
        }
        check_sim_minutes(self.sim_minutes)?;
        self.learner.check()?;
        if let Some(s) = &self.shard {
            babbler::study::parse_shard(s).map_err(|e| Usage(format!("--shard {e}")))?;
        }
        Ok(())
    }
}

impl VerifyArgs {
    /// What was typed, checked before anything starts.
    pub(crate) fn check(&self, catalogue: &Catalogue, remote: bool) -> anyhow::Result<()> {
        if let Some(t) = self.i2_threshold {
            Detection {
                detect: Default::default(),
                i2_threshold: t,
            }
            .check()?;
        }
        if let Some(o) = &self.object {
            check_object(catalogue, remote, o)?;
        }
        Ok(())
    }
}

impl Command {
    /// The command's arguments, checked before anything starts (a mistake
    /// is a [`Usage`] error: exit 2).
    pub(crate) fn check(&self, catalogue: &Catalogue, remote: bool) -> anyhow::Result<()> {
        match self {
            Command::Learn(a) => a.check(catalogue, remote),
            Command::Run(a) => a.check(catalogue, remote),
            Command::Map(a) => a.check(catalogue, remote),
            Command::Predict(a) => a.check(catalogue, remote),
            Command::Study(a) => a.check(catalogue, remote),
            Command::Verify(a) => a.check(catalogue, remote),
        }
    }
}

impl Global {
    /// The `--ca-cert` file's bytes, checked against the servers given.
    pub(crate) fn ca_cert(&self) -> anyhow::Result<Option<Vec<u8>>> {
        let Some(path) = &self.ca_cert else {
            return Ok(None);
        };
        if self.servers.is_empty() {
            bail!(Usage(
                "--ca-cert is for a remote server with TLS: give its --server https://… too".into(),
            ));
        }
        for url in &self.servers {
            affordance_proto::connect::check_ca_cert(url, true, "--ca-cert").map_err(Usage)?;
        }
        let bytes =
            std::fs::read(path).with_context(|| format!("reading --ca-cert {}", path.display()))?;
        Ok(Some(bytes))
    }
}

/// The objects of a study's `--object`: `all`, or names separated by commas.
pub(crate) fn study_objects(catalogue: &Catalogue, text: &str) -> anyhow::Result<Vec<ObjectKind>> {
    if text == "all" {
        return Ok(catalogue.objects().to_vec());
    }
    let mut out = Vec::new();
    for name in text.split(',') {
        let o = parse_object(catalogue, name.trim())?;
        if !out.contains(&o) {
            out.push(o);
        }
    }
    Ok(out)
}
