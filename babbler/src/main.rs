//! `babbler`: learns the binding affordances of objects, runs a sequence, or
//! verifies a learned table, against `sim-server`s given by address or one
//! embedded in this process (still over gRPC on loopback). Parses, wires and
//! prints; the learning is in the library.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;

use affordance_world::{Catalogue, ObjectKind, parse_sequence};
use anyhow::{Context, bail};
use babbler::client::Target;
use babbler::experiment::{self, ObjectRun, Plan, Progress, SettingsMismatch};
use babbler::results::TableJson;
use babbler::table::count_noun;
use clap::{Args, Parser, Subcommand};
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};

/// Learns which behavior sequences bind an object to the robot's body.
#[derive(Parser, Debug)]
#[command(version, about)]
struct Cli {
    #[command(flatten)]
    global: Global,
    #[command(subcommand)]
    command: Command,
}

#[derive(Args, Debug)]
struct Global {
    /// A sim-server to use (repeatable). With none, one is started in this
    /// process and used over loopback gRPC.
    #[arg(long = "server", global = true, value_parser = affordance_proto::connect::parse_server_url)]
    servers: Vec<String>,
    /// Bearer token for the servers (also BABBLER_TOKEN).
    #[arg(long, global = true, env = "BABBLER_TOKEN", hide_env_values = true)]
    token: Option<String>,
    /// PEM certificate of the CA that signed the servers' TLS certificates.
    #[arg(long, global = true)]
    ca_cert: Option<PathBuf>,
    /// An objects file (TOML; repeatable): user-defined objects for the
    /// embedded server, beside the seven. Not with --server: load them on
    /// that server (`sim-server --objects`).
    #[arg(long = "objects", global = true, value_name = "FILE")]
    objects: Vec<PathBuf>,
}

#[derive(Subcommand, Debug)]
enum Command {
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
struct StudyArgs {
    #[command(subcommand)]
    action: Option<StudyAction>,
    /// `all` (every object the server offers) or names separated by commas.
    #[arg(long)]
    object: Option<String>,
    /// The strategies, separated by commas.
    #[arg(
        long,
        default_value = "random,prerequisite,progress",
        value_delimiter = ','
    )]
    strategies: Vec<babbler::learner::Strategy>,
    /// Runs per object and strategy; run r has the seed `learn --repeat`
    /// gives its run r.
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..=1000))]
    repeat: u32,
    /// Simulated minutes per run.
    #[arg(long, default_value_t = 30.0)]
    sim_minutes: f64,
    /// Seed; every run's seed derives from it.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    #[command(flatten)]
    learner: LearnerSettings,
    /// Run one share of the runs: `I/N`, I from 0 to N-1 (as Kubernetes'
    /// JOB_COMPLETION_INDEX); `study merge` combines the shards.
    #[arg(long)]
    shard: Option<String>,
    /// Runs at once (default: twice the cores, at most 16, per server).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
    jobs: Option<u32>,
    /// Output folder: study.json, study.md, plots/, and each run's table
    /// in <strategy>/run-<r>/.
    #[arg(long, default_value = "study")]
    out: PathBuf,
    /// Keep the runs found finished in --out, and resume the unfinished.
    #[arg(long)]
    resume: bool,
}

#[derive(Subcommand, Debug)]
enum StudyAction {
    /// Combine the folders of a study's shards (or of whole studies with
    /// the same settings) into one.
    Merge(MergeArgs),
}

#[derive(Args, Debug)]
struct MergeArgs {
    /// The folders, each with its study.json.
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Where the merged study goes (the runs' tables are copied there).
    #[arg(long)]
    out: PathBuf,
    /// Write the study even when runs are missing (else that is an error).
    #[arg(long)]
    partial: bool,
}

#[derive(Args, Debug)]
struct LearnArgs {
    /// An object name (the seven's, or one of --objects), or `all` (every
    /// object the server offers).
    #[arg(long)]
    object: String,
    /// Simulated minutes of babbling and tests per object.
    #[arg(long, default_value_t = 30.0)]
    sim_minutes: f64,
    /// Seed; each object's seed derives from it.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    #[command(flatten)]
    learner: LearnerSettings,
    /// Output folder.
    #[arg(long, default_value = "results")]
    out: PathBuf,
    /// Continue an interrupted run from the tables in --out.
    #[arg(long)]
    resume: bool,
    /// Run the learner this many times per object, with derived seeds (in
    /// --out/run-<r>/), and report in how many runs each sequence entered
    /// the table.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=1000))]
    repeat: u32,
    /// Also draw PNG plots into --out/plots/ (entries against simulated
    /// time; I1 arm against wrist) and embed them in report.md.
    #[arg(long)]
    plots: bool,
    /// A folder of familiar objects' tables (as learn writes them): their
    /// entries that the object's shape predicts are tested first, on the
    /// budget, and enter the table marked with where they came from.
    #[arg(long, value_name = "DIR")]
    prior: Option<PathBuf>,
    /// How the walk chooses its behaviors: `random` (the paper's),
    /// `prerequisite` (excursions start more often with the pairs of
    /// behaviors the candidates so far open with, as the evidence grows) or
    /// `progress` (by learning progress: where the outcome of a behavior in
    /// its context is becoming predictable).
    #[arg(long, default_value = "random")]
    strategy: babbler::learner::Strategy,
}

/// The learner's settings, shared by `learn` and `study`.
#[derive(Args, Debug)]
struct LearnerSettings {
    /// Longest test sequence, in behaviors after h0.
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..=10))]
    max_len: u32,
    /// Longest excursion of the random walk: a new sequence from h0 after
    /// this many exploratory behaviors without a binding (0: never).
    #[arg(long, default_value_t = babbler::learner::DEFAULT_EXCURSION as u32, value_parser = clap::value_parser!(u32).range(0..=1000))]
    excursion: u32,
    /// Re-tests of every candidate, from h0 and fresh placements (0: none,
    /// and then no candidate is reliable).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(0..=1000))]
    retests: u32,
    /// The reliability threshold: a candidate enters the affordance table
    /// when at least this fraction of its re-tests bind (0..=1).
    #[arg(long, default_value_t = babbler::table::DEFAULT_MIN_REPRODUCTION)]
    min_reproduction: f64,
    #[command(flatten)]
    detection: Detection,
    /// Physics steps between samples.
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..=1000))]
    sample_every: u32,
    /// How babbling draws parameters: `discrete` (the paper's values) or
    /// `continuous` (from ranges around them, on a 0.1 grid: rotations
    /// 10..30° either way, touch-object -15..15 cm in thirds, lift-arm
    /// 15..25 cm, lower-arm 0..5 cm; recorded in the table).
    #[arg(long, default_value = "discrete")]
    parameters: babbler::parameters::Parameters,
}

impl LearnerSettings {
    fn check(&self) -> anyhow::Result<()> {
        if !(0.0..=1.0).contains(&self.min_reproduction) {
            bail!(Usage(format!(
                "--min-reproduction {} must be a fraction between 0 and 1",
                self.min_reproduction
            )));
        }
        self.detection.check()
    }

    /// The plan of a run with these settings.
    fn plan(&self, sim_minutes: f64, seed: u64, out: PathBuf) -> Plan {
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
    fn recorded(&self) -> std::collections::BTreeMap<String, String> {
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

fn check_sim_minutes(m: f64) -> anyhow::Result<()> {
    if !(m.is_finite() && m > 0.0 && m <= 100_000.0) {
        bail!(Usage(format!(
            "--sim-minutes {m} must be a positive number of minutes"
        )));
    }
    Ok(())
}

#[derive(Args, Debug)]
struct MapArgs {
    /// The object.
    #[arg(long)]
    object: String,
    /// The parameter swept: `name(A..B step S)`, e.g.
    /// `touch-object(-15..15 step 1)`.
    #[arg(long)]
    sweep: String,
    /// The behaviors after the swept one, e.g. `close-gripper lift-arm(+20)`;
    /// the last is judged.
    #[arg(long)]
    then: String,
    /// Tries at every value, from h0 and fresh placements.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=100))]
    tries: u32,
    /// Seed of the placements.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    #[command(flatten)]
    detection: Detection,
    /// Print JSON on stdout instead of text.
    #[arg(long)]
    json: bool,
    /// Also draw the map as PNG: the rate against the parameter, the
    /// object's outline beneath.
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct PredictArgs {
    /// The new object.
    #[arg(long)]
    object: String,
    /// A folder of familiar objects' tables (as learn writes them).
    #[arg(long, value_name = "DIR")]
    prior: PathBuf,
    /// Seed of the placement the object is seen at.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Print JSON on stdout instead of text.
    #[arg(long)]
    json: bool,
}

/// How perception decides that a behavior bound the object.
#[derive(Args, Debug, Clone)]
struct Detection {
    /// The detection rule: `paper` (the object moved and I1 < ε in a frame
    /// that moved at the object) or `follow` (also I2 below --i2-threshold
    /// in that frame).
    #[arg(long, default_value = "paper")]
    detect: babbler::perception::Detect,
    /// Γ2 = 1 when I2 is below this (used by --detect follow).
    #[arg(long, default_value_t = babbler::perception::DEFAULT_I2_THRESHOLD)]
    i2_threshold: f64,
}

impl Detection {
    fn check(&self) -> anyhow::Result<()> {
        babbler::perception::check_i2_threshold(self.i2_threshold)
            .map_err(|e| Usage(format!("--i2-threshold {e}")))?;
        Ok(())
    }

    fn settings(&self) -> experiment::Detection {
        experiment::Detection {
            detect: self.detect,
            i2_threshold: self.i2_threshold,
        }
    }
}

#[derive(Args, Debug)]
struct RunArgs {
    /// The object.
    #[arg(long)]
    object: String,
    /// Seed of the placement.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    detection: Detection,
    /// Write an animated GIF of h0 and the sequence to this file, with
    /// frames from inside every behavior.
    #[arg(long, value_name = "FILE.gif")]
    video: Option<PathBuf>,
    /// The video's frame size.
    #[arg(long, default_value = "320x240", value_parser = babbler::video::parse_size, requires = "video")]
    video_size: (u32, u32),
    /// The video's camera: oblique (the arm and the object) or overhead (the
    /// observation's camera).
    #[arg(long, default_value = "oblique", value_parser = ["oblique", "overhead"], requires = "video")]
    camera: String,
    /// A video frame every this many samples (a sample is 10 physics steps,
    /// 50 ms, by default).
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..=1000), requires = "video")]
    frame_every: u32,
    /// The sequence, e.g. "touch-object(0) close-gripper lift-arm(+20)".
    sequence: String,
}

#[derive(Args, Debug)]
struct VerifyArgs {
    /// A table written by `learn`, or the JSON of `predict` (to measure
    /// its predictions).
    #[arg(long)]
    table: PathBuf,
    /// Verify with another object than the table's.
    #[arg(long)]
    object: Option<String>,
    /// Seed of the placements.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Replays of every entry.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=1000))]
    tries: u32,
    /// The detection rule (default: the one the table was learned with).
    #[arg(long)]
    detect: Option<babbler::perception::Detect>,
    /// The I2 threshold (default: the table's).
    #[arg(long)]
    i2_threshold: Option<f64>,
}

/// A mistake in what the user typed: exit code 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
struct Usage(String);

fn main() -> ExitCode {
    let cli = Cli::parse();
    sim_server::server::init_logs("warn");
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            if e.downcast_ref::<Usage>().is_some() || e.downcast_ref::<SettingsMismatch>().is_some()
            {
                ExitCode::from(2)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}

fn parse_object(catalogue: &Catalogue, name: &str) -> anyhow::Result<ObjectKind> {
    catalogue
        .find(name)
        .map_err(|e| Usage(e.to_string()).into())
}

/// A name checked before anything starts: against the seven and the files
/// of --objects for the embedded server; for remote servers only a name
/// that no server could offer (the servers' own lists are read later).
fn check_object(catalogue: &Catalogue, remote: bool, name: &str) -> anyhow::Result<()> {
    if remote {
        return Ok(());
    }
    parse_object(catalogue, name).map(|_| ())
}

/// The objects the servers offer, from their specifications: the seven and
/// what their objects files define. Every server must offer the same, and
/// publish the same specification otherwise (version, physics, layout,
/// behaviors): one study, one physics.
fn remote_catalogue(connections: &[Target]) -> anyhow::Result<Catalogue> {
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

fn run(cli: Cli) -> anyhow::Result<()> {
    if let Command::Study(StudyArgs {
        action: Some(StudyAction::Merge(m)),
        ..
    }) = &cli.command
    {
        return merge_study(m);
    }
    if !cli.global.objects.is_empty() && !cli.global.servers.is_empty() {
        bail!(Usage(
            "--objects is for the embedded server: with --server, load the file on that server (sim-server --objects FILE)".into()
        ));
    }
    // A bad file is a mistake in what was typed: exit 2, naming the field.
    let catalogue = affordance_world::load_objects_files(&cli.global.objects)
        .map_err(|e| Usage(e.to_string()))?;
    let remote = !cli.global.servers.is_empty();
    // Check what was typed before starting anything.
    match &cli.command {
        Command::Learn(a) => {
            if a.object != "all" {
                check_object(&catalogue, remote, &a.object)?;
            }
            check_sim_minutes(a.sim_minutes)?;
            a.learner.check()?;
            if let Some(dir) = &a.prior {
                babbler::prior::read_prior(dir, &a.object).map_err(Usage)?;
            }
        }
        Command::Run(a) => {
            a.detection.check()?;
            check_object(&catalogue, remote, &a.object)?;
            parse_sequence(&a.sequence).map_err(|e| Usage(format!("the sequence: {e}")))?;
        }
        Command::Map(a) => {
            check_object(&catalogue, remote, &a.object)?;
            a.detection.check()?;
            babbler::map::parse_sweep(&a.sweep).map_err(|e| Usage(format!("--sweep {e}")))?;
            parse_sequence(&a.then).map_err(|e| Usage(format!("--then: {e}")))?;
        }
        Command::Predict(a) => {
            check_object(&catalogue, remote, &a.object)?;
            babbler::prior::read_prior(&a.prior, &a.object).map_err(Usage)?;
        }
        Command::Study(a) => {
            let Some(objects) = &a.object else {
                bail!(Usage("study needs --object all or --object a,b".into()));
            };
            if !remote {
                study_objects(&catalogue, objects)?;
            }
            check_sim_minutes(a.sim_minutes)?;
            a.learner.check()?;
            if let Some(s) = &a.shard {
                babbler::study::parse_shard(s).map_err(|e| Usage(format!("--shard {e}")))?;
            }
        }
        Command::Verify(a) => {
            if let Some(t) = a.i2_threshold {
                Detection {
                    detect: Default::default(),
                    i2_threshold: t,
                }
                .check()?;
            }
            if let Some(o) = &a.object {
                check_object(&catalogue, remote, o)?;
            }
        }
    }
    if cli.global.ca_cert.is_some() {
        if cli.global.servers.is_empty() {
            return Err(Usage(
                "--ca-cert is for a remote server with TLS: give its --server https://… too".into(),
            )
            .into());
        }
        for url in &cli.global.servers {
            affordance_proto::connect::check_ca_cert(url, true, "--ca-cert").map_err(Usage)?;
        }
    }
    let ca_cert = match &cli.global.ca_cert {
        Some(p) => {
            Some(std::fs::read(p).with_context(|| format!("reading --ca-cert {}", p.display()))?)
        }
        None => None,
    };
    // The embedded server, when no --server is given; it lives as long as
    // this runtime.
    let server_rt = tokio::runtime::Runtime::new().context("starting the runtime")?;
    let mut _embedded = None;
    let urls = if cli.global.servers.is_empty() {
        let config = sim_server::server::ServerConfig {
            max_sessions: 64,
            catalogue: catalogue.clone(),
            ..Default::default()
        };
        let server = sim_server::server::Loopback::start_on(&server_rt, config)
            .context("starting the embedded server")?;
        let url = server.url();
        _embedded = Some(server);
        vec![url]
    } else {
        cli.global.servers.clone()
    };
    let connections: Vec<Target> = urls
        .iter()
        .map(|url| Target {
            url: url.clone(),
            token: cli.global.token.clone(),
            ca_cert: ca_cert.clone(),
            ca_option: "--ca-cert",
        })
        .collect();
    // A remote server's objects are what it lists; the seven need no call.
    let known = |name: &str| name != "all" && catalogue.find(name).is_ok();
    let named = match &cli.command {
        Command::Learn(a) => Some(a.object.as_str()),
        Command::Run(a) => Some(a.object.as_str()),
        // The table's object, read later, may be any the server offers.
        Command::Verify(a) => Some(a.object.as_deref().unwrap_or("all")),
        Command::Predict(a) => Some(a.object.as_str()),
        Command::Map(a) => Some(a.object.as_str()),
        Command::Study(a) => a.object.as_deref(),
    };
    let catalogue = match named {
        Some(name) if remote && !known(name) => remote_catalogue(&connections)?,
        _ => catalogue,
    };
    match cli.command {
        Command::Learn(a) => learn(&connections, &catalogue, a),
        Command::Run(a) => run_sequence(&connections[0], &catalogue, a),
        Command::Verify(a) => verify(&connections[0], &catalogue, a),
        Command::Predict(a) => predict(&connections[0], &catalogue, a),
        Command::Map(a) => map(&connections[0], &catalogue, a),
        Command::Study(a) => study(&connections, &catalogue, a),
    }
}

/// The objects of a study's `--object`: `all`, or names separated by commas.
fn study_objects(catalogue: &Catalogue, text: &str) -> anyhow::Result<Vec<ObjectKind>> {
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

/// A worker's bar: one run at a time.
struct RunBar {
    bar: ProgressBar,
    /// The simulated seconds `learn_object` counts before this run.
    offset: f64,
}

impl Progress for RunBar {
    fn position(&self, sim_seconds: f64) {
        self.bar
            .set_position((sim_seconds - self.offset).max(0.0) as u64);
    }

    fn status(&self, message: String) {
        self.bar.set_message(message);
    }

    fn notice(&self, message: &str) {
        say(&self.bar, message);
    }

    fn finish(&self, message: String) {
        self.bar.set_message(message);
    }
}

fn study(connections: &[Target], catalogue: &Catalogue, a: StudyArgs) -> anyhow::Result<()> {
    use babbler::study::{self as st, Settings};
    let objects = study_objects(catalogue, a.object.as_deref().unwrap_or("all"))?;
    let mut strategies = Vec::new();
    for s in &a.strategies {
        if !strategies.contains(s) {
            strategies.push(*s);
        }
    }
    // Sorted, so that the same plan typed in another order is the same study.
    let sorted = |mut v: Vec<String>| {
        v.sort();
        v
    };
    let settings = Settings {
        objects: sorted(objects.iter().map(|o| o.name().to_string()).collect()),
        strategies: sorted(strategies.iter().map(|s| s.name().to_string()).collect()),
        repeat: a.repeat,
        seed: a.seed,
        sim_minutes: a.sim_minutes,
        learner: a.learner.recorded(),
    };
    let all = st::plan(&settings);
    let (shard_text, runs) = match &a.shard {
        Some(text) => {
            let shard = st::parse_shard(text).map_err(|e| Usage(format!("--shard {e}")))?;
            (
                format!("{}/{}", shard.0, shard.1),
                st::shard_of(&all, shard),
            )
        }
        None => ("all".to_string(), all.clone()),
    };
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
    // Sessions at once per server: at most 16 by default (a server holds
    // 64 unless told otherwise).
    let jobs = a
        .jobs
        .map_or((2 * cores).min(16) * connections.len(), |j| j as usize)
        .clamp(1, runs.len().max(1));
    eprintln!(
        "study: {} runs{} ({} objects x {} strategies x {} runs), {jobs} at once over {}",
        runs.len(),
        if a.shard.is_some() {
            format!(" of {} in shard {shard_text}", all.len())
        } else {
            String::new()
        },
        objects.len(),
        strategies.len(),
        a.repeat,
        count_noun(connections.len(), "server")
    );
    let servers: Vec<String> = connections.iter().map(|c| c.url.clone()).collect();
    let queue = Arc::new(std::sync::Mutex::new(
        runs.iter()
            .cloned()
            .collect::<std::collections::VecDeque<_>>(),
    ));
    let bars = MultiProgress::new();
    let total = bars.add(ProgressBar::new(runs.len() as u64));
    total.set_style(
        ProgressStyle::with_template("{prefix:>24} [{bar:30}] {pos:>5}/{len} runs  {elapsed}")
            .expect("a valid template")
            .progress_chars("=> "),
    );
    total.set_prefix("study");
    let style = ProgressStyle::with_template("{prefix:>24} [{bar:30}] {pos:>5}/{len} sim s  {msg}")
        .expect("a valid template")
        .progress_chars("=> ");
    let budget = a.sim_minutes * 60.0;
    let base = Arc::new(a.learner.plan(a.sim_minutes, a.seed, a.out.clone()));
    let handles: Vec<_> = (0..jobs)
        .map(|w| {
            let conn = connections[w % connections.len()].clone();
            let queue = Arc::clone(&queue);
            let base = Arc::clone(&base);
            let servers = servers.clone();
            let bar = bars.add(ProgressBar::new(budget.ceil() as u64));
            bar.set_style(style.clone());
            let total = total.clone();
            let (out, repeat, resume) = (a.out.clone(), a.repeat, a.resume);
            let catalogue = catalogue.clone();
            std::thread::spawn(move || {
                let mut done = Vec::new();
                loop {
                    let next = queue.lock().map(|mut q| q.pop_front()).unwrap_or(None);
                    let Some((object, strategy, r)) = next else {
                        break;
                    };
                    // A panic in one run costs that run only, named.
                    let attempt =
                        std::panic::AssertUnwindSafe(|| -> anyhow::Result<babbler::study::Run> {
                            let kind = catalogue
                                .find(&object)
                                .map_err(|e| anyhow::anyhow!("{e}"))?;
                            let strategy_kind: babbler::learner::Strategy =
                                strategy.parse().map_err(anyhow::Error::msg)?;
                            // The run's table, relative to the study's folder,
                            // where `learn_object` writes it.
                            let table = if repeat > 1 {
                                format!("{strategy}/run-{r}/{object}.json")
                            } else {
                                format!("{strategy}/{object}.json")
                            };
                            // --resume keeps the runs that finished; one cut off
                            // starts over, so that every run of a study is the
                            // run an uninterrupted study makes.
                            let finished = std::fs::read_to_string(out.join(&table))
                                .ok()
                                .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
                                .is_some_and(|t| t["complete"] == true);
                            let plan = Plan {
                                out: out.join(&strategy),
                                repeat,
                                resume: resume && finished,
                                strategy: strategy_kind,
                                ..(*base).clone()
                            };
                            bar.set_prefix(format!("{object} {strategy} {r}"));
                            bar.set_position(0);
                            let notice = bar.clone();
                            let label = format!("{object} {strategy} {r}");
                            let notify =
                                Box::new(move |m: &str| say(&notice, &format!("{label}: {m}")));
                            let progress = RunBar {
                                bar: bar.clone(),
                                offset: budget * f64::from(r),
                            };
                            let run = experiment::learn_object(
                                &conn,
                                kind,
                                &plan,
                                servers.clone(),
                                r,
                                &progress,
                                notify,
                            )?;
                            Ok(babbler::study::Run::of(&run.json, &strategy, r, table))
                        });
                    let result = std::panic::catch_unwind(attempt)
                        .unwrap_or_else(|_| Err(anyhow::anyhow!("the run crashed")));
                    total.inc(1);
                    done.push(result.map_err(|e| {
                        (
                            e.downcast_ref::<SettingsMismatch>().is_some(),
                            format!("{object} {strategy} run {r}: {e:#}"),
                        )
                    }));
                }
                bar.finish_and_clear();
                done
            })
        })
        .collect();
    let mut finished = Vec::new();
    let mut failed = Vec::new();
    // A checkpoint made with other settings is a mistake in what was typed.
    let mut usage = false;
    for h in handles {
        match h.join() {
            Ok(results) => {
                for r in results {
                    match r {
                        Ok(run) => finished.push(run),
                        Err((mismatch, e)) => {
                            usage |= mismatch;
                            failed.push(e);
                        }
                    }
                }
            }
            Err(_) => failed.push("a worker crashed".into()),
        }
    }
    total.finish();
    let study = st::Study::new(settings, vec![shard_text], servers, finished);
    write_study_files(&a.out, &study)?;
    if !failed.is_empty() {
        if usage {
            bail!(Usage(failed.join("; ")));
        }
        bail!("{}", failed.join("; "));
    }
    Ok(())
}

/// study.json, study.md and plots/entries.png into `out`; study.md also on
/// stdout.
fn write_study_files(out: &std::path::Path, study: &babbler::study::Study) -> anyhow::Result<()> {
    experiment::write_atomic(
        &out.join("study.json"),
        &serde_json::to_string_pretty(study)?,
    )?;
    let mut md = babbler::study::markdown(study);
    let mut objects: Vec<&str> = study.runs.iter().map(|r| r.object.as_str()).collect();
    objects.dedup();
    if !objects.is_empty() {
        let dir = out.join("plots");
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        let panels: Vec<babbler::plots::Panel> = objects
            .iter()
            .map(|o| {
                let mut strategies: Vec<&str> = study
                    .runs
                    .iter()
                    .filter(|r| r.object == *o)
                    .map(|r| r.strategy.as_str())
                    .collect();
                strategies.dedup();
                let series = strategies
                    .iter()
                    .map(|s| {
                        let runs = study
                            .runs
                            .iter()
                            .filter(|r| r.object == *o && r.strategy == *s)
                            .map(|r| {
                                r.entries
                                    .iter()
                                    .map(|e| e.found_at_sim_seconds / 60.0)
                                    .collect()
                            })
                            .collect();
                        (s.to_string(), runs)
                    })
                    .collect();
                (o.to_string(), series)
            })
            .collect();
        babbler::plots::entries_by_condition(
            &panels,
            study.settings.sim_minutes,
            &dir.join("entries.png"),
        )?;
        md.push_str("\n![Reliable entries found against simulated minutes, per strategy](plots/entries.png)\n");
    }
    experiment::write_atomic(&out.join("study.md"), &md)?;
    println!("{md}");
    Ok(())
}

fn merge_study(m: &MergeArgs) -> anyhow::Result<()> {
    let mut parts = Vec::new();
    for dir in &m.dirs {
        let path = dir.join("study.json");
        let text = std::fs::read_to_string(&path)
            .map_err(|e| Usage(format!("reading {}: {e}", path.display())))?;
        let study: babbler::study::Study = serde_json::from_str(&text)
            .map_err(|e| Usage(format!("{} is not a study.json: {e}", path.display())))?;
        parts.push((dir.clone(), study));
    }
    let sources: Vec<(PathBuf, Vec<String>)> = parts
        .iter()
        .map(|(dir, s)| {
            (
                dir.clone(),
                s.runs.iter().map(|r| r.table.clone()).collect(),
            )
        })
        .collect();
    let merged =
        babbler::study::merge(parts.into_iter().map(|(_, s)| s).collect()).map_err(Usage)?;
    let expected = babbler::study::plan(&merged.settings).len();
    if !merged.complete && !m.partial {
        bail!(
            "the parts hold {} of the study's {} runs: merge them all, or give --partial to write an incomplete study",
            merged.runs.len(),
            expected
        );
    }
    std::fs::create_dir_all(&m.out).with_context(|| format!("creating {}", m.out.display()))?;
    // Each run's table (and its CSV) comes along, so that the merged folder
    // is whole; a path that leaves the folder is refused.
    for (dir, tables) in &sources {
        for table in tables {
            let rel = std::path::Path::new(table);
            if rel.is_absolute()
                || rel
                    .components()
                    .any(|c| !matches!(c, std::path::Component::Normal(_)))
            {
                bail!(Usage(format!(
                    "{}: the table path {table:?} is not inside the study's folder",
                    dir.display()
                )));
            }
            for path in [rel.to_path_buf(), rel.with_extension("csv")] {
                let (from, to) = (dir.join(&path), m.out.join(&path));
                if from == to {
                    continue;
                }
                if !from.exists() {
                    eprintln!(
                        "merge: {} is missing; study.json still holds its run",
                        from.display()
                    );
                    continue;
                }
                if let Some(parent) = to.parent() {
                    std::fs::create_dir_all(parent)?;
                }
                std::fs::copy(&from, &to).with_context(|| format!("copying {}", from.display()))?;
            }
        }
    }
    if !merged.complete {
        eprintln!(
            "merge: {} of the study's {expected} runs are here; the study is incomplete",
            merged.runs.len()
        );
    }
    write_study_files(&m.out, &merged)
}

fn learn(connections: &[Target], catalogue: &Catalogue, a: LearnArgs) -> anyhow::Result<()> {
    let objects: Vec<ObjectKind> = if a.object == "all" {
        catalogue.objects().to_vec()
    } else {
        vec![parse_object(catalogue, &a.object)?]
    };
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let bars = MultiProgress::new();
    let style = ProgressStyle::with_template("{prefix:>9} [{bar:30}] {pos:>5}/{len} sim s  {msg}")
        .expect("a valid template")
        .progress_chars("=> ");
    let plan = Arc::new(Plan {
        resume: a.resume,
        repeat: a.repeat,
        prior: a.prior.clone(),
        strategy: a.strategy,
        ..a.learner.plan(a.sim_minutes, a.seed, a.out.clone())
    });
    let started = Instant::now();
    let handles: Vec<_> = objects
        .iter()
        .enumerate()
        .map(|(i, &object)| {
            let conn = connections[i % connections.len()].clone();
            let bar = bars.add(ProgressBar::new(
                (a.sim_minutes * 60.0 * f64::from(a.repeat)).ceil() as u64,
            ));
            bar.set_style(style.clone());
            bar.set_prefix(object.name());
            let plan = Arc::clone(&plan);
            let servers: Vec<String> = connections.iter().map(|c| c.url.clone()).collect();
            std::thread::spawn(move || {
                let name = object.name();
                (0..plan.repeat)
                    .map(|r| {
                        let notice = bar.clone();
                        let notify = Box::new(move |m: &str| say(&notice, &format!("{name}: {m}")));
                        experiment::learn_object(
                            &conn,
                            object,
                            &plan,
                            servers.clone(),
                            r,
                            &Bar(bar.clone()),
                            notify,
                        )
                    })
                    .collect::<anyhow::Result<Vec<_>>>()
            })
        })
        .collect();
    let mut per_object = Vec::new();
    let mut failed = Vec::new();
    // A mistake in what was typed (a checkpoint made with other settings)
    // keeps its exit code 2.
    let mut usage = false;
    for (h, object) in handles.into_iter().zip(&objects) {
        match h.join() {
            Ok(Ok(r)) => per_object.push(r),
            Ok(Err(e)) => {
                usage |= e.downcast_ref::<SettingsMismatch>().is_some();
                failed.push(format!("{object}: {e:#}"));
            }
            Err(_) => failed.push(format!("{object}: the learner crashed")),
        }
    }
    let runs: Vec<&ObjectRun> = per_object.iter().filter_map(|r| r.first()).collect();
    let wall = started.elapsed().as_secs_f64();
    for r in &runs {
        println!("{}", r.table.render(&r.json.object));
    }
    let sim: f64 = per_object
        .iter()
        .flatten()
        .map(|r| r.json.sim_seconds + r.json.retest_sim_seconds)
        .sum();
    eprintln!(
        "{} x {} in {wall:.1} s wall: {sim:.0} simulated s, {:.0}x real time (slowest run {:.1} s)",
        count_noun(runs.len(), "object"),
        count_noun(a.repeat as usize, "run"),
        sim / wall.max(1e-9),
        per_object
            .iter()
            .flatten()
            .map(|r| r.wall)
            .fold(0.0, f64::max)
    );
    for text in experiment::write_study(&plan, &per_object, objects.len() > 1, a.plots)? {
        println!("{text}");
    }
    if !failed.is_empty() {
        if usage {
            bail!(Usage(failed.join("; ")));
        }
        bail!("{}", failed.join("; "));
    }
    Ok(())
}

/// A notice above the progress bars, or on stderr when they are hidden
/// (stderr is not a terminal).
fn say(bar: &ProgressBar, message: &str) {
    if bar.is_hidden() {
        eprintln!("{message}");
    } else {
        bar.println(message);
    }
}

/// The progress bar of one object.
struct Bar(ProgressBar);

impl Progress for Bar {
    fn position(&self, sim_seconds: f64) {
        self.0.set_position(sim_seconds as u64);
    }

    fn status(&self, message: String) {
        self.0.set_message(message);
    }

    fn notice(&self, message: &str) {
        say(&self.0, message);
    }

    fn finish(&self, message: String) {
        self.0.finish_with_message(message);
    }
}

fn map(conn: &Target, catalogue: &Catalogue, a: MapArgs) -> anyhow::Result<()> {
    let object = parse_object(catalogue, &a.object)?;
    let sweep = babbler::map::parse_sweep(&a.sweep).map_err(|e| Usage(format!("--sweep {e}")))?;
    let then = parse_sequence(&a.then).map_err(|e| Usage(format!("--then: {e}")))?;
    let (points, shape) = experiment::map(
        conn,
        object,
        a.seed,
        &sweep,
        &then,
        a.tries,
        a.detection.settings(),
        Box::new(|m: &str| eprintln!("{m}")),
    )?;
    let threshold = babbler::table::DEFAULT_MIN_REPRODUCTION;
    // A value counts when at least half its tries had a setup.
    let intervals = babbler::map::intervals(&points, threshold, a.tries.div_ceil(2));
    let behavior = sweep.kind.spec().name;
    let then_text = affordance_world::behavior::format_sequence(&then);
    if let Some(path) = &a.plot {
        let title = format!(
            "{object}: {behavior}(x) {then_text}, {} tries each",
            a.tries
        );
        babbler::plots::affordance_map(&title, &points, shape.as_ref(), threshold, path)?;
    }
    if a.json {
        let out = serde_json::json!({
            "object": object.name(),
            "behavior": behavior,
            "then": then.iter().map(|b| b.to_string()).collect::<Vec<_>>(),
            "seed": a.seed,
            "tries": a.tries,
            "detect": a.detection.detect.name(),
            "threshold": threshold,
            "intervals": intervals,
            "shape": shape,
            "points": points,
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!(
        "{object}: {behavior}(x) then {then_text}, {} tries at each x",
        a.tries
    );
    for p in &points {
        println!(
            "  {:>7}  {:>5.0}% of {}",
            p.parameter,
            p.rate * 100.0,
            p.tries
        );
    }
    let shown: Vec<String> = intervals.iter().map(|[a, b]| format!("{a}..{b}")).collect();
    println!(
        "binds at least {:.0}% of the time at: {}",
        threshold * 100.0,
        if shown.is_empty() {
            "nowhere".to_string()
        } else {
            shown.join(", ")
        }
    );
    Ok(())
}

fn predict(conn: &Target, catalogue: &Catalogue, a: PredictArgs) -> anyhow::Result<()> {
    let object = parse_object(catalogue, &a.object)?;
    let (familiar, without) = babbler::prior::read_prior(&a.prior, object.name()).map_err(Usage)?;
    let (env, perception, _) = experiment::open_session(
        conn,
        object.name(),
        a.seed,
        0,
        experiment::Detection {
            detect: Default::default(),
            i2_threshold: babbler::perception::DEFAULT_I2_THRESHOLD,
        },
        Box::new(|m: &str| eprintln!("{m}")),
    )?;
    let (values, corners) = env.first_observation();
    let shape = babbler::shape::Shape::from_observation(&perception.layout, values, corners)
        .context("the first observation shows no object")?;
    env.close();
    let predictions = babbler::prior::predict(&shape, &familiar);
    if a.json {
        let out = serde_json::json!({
            "object": object.name(),
            "prior": a.prior.display().to_string(),
            "threshold": babbler::prior::PREDICT_THRESHOLD,
            "passed_over": without,
            "predictions": predictions,
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!(
        "{}: {} entries expected to bind (likeness where the entry acts >= {})",
        object.name(),
        predictions.len(),
        babbler::prior::PREDICT_THRESHOLD
    );
    for p in &predictions {
        println!(
            "  {:<45} from {:<10} alike there {:.2}, overall {:.2}",
            p.sequence.join(" "),
            p.from,
            p.similarity,
            p.object_similarity
        );
    }
    if !without.is_empty() {
        println!(
            "passed over (tables without a shape): {}",
            without.join(", ")
        );
    }
    Ok(())
}

fn run_sequence(conn: &Target, catalogue: &Catalogue, a: RunArgs) -> anyhow::Result<()> {
    let object = parse_object(catalogue, &a.object)?;
    let sequence = parse_sequence(&a.sequence).map_err(|e| Usage(e.to_string()))?;
    let (mut env, perception, _) = experiment::open_session(
        conn,
        object.name(),
        a.seed,
        0,
        a.detection.settings(),
        Box::new(|m: &str| eprintln!("{m}")),
    )?;
    let (width, height) = a.video_size;
    let mut video = match &a.video {
        Some(path) => {
            let file = std::fs::File::create(path)
                .with_context(|| format!("creating the video {}", path.display()))?;
            Some(
                babbler::video::GifWriter::new(std::io::BufWriter::new(file), width, height)
                    .map_err(anyhow::Error::msg)?,
            )
        }
        None => None,
    };
    let frame_request = video.as_ref().map(|_| affordance_proto::v1::FrameRequest {
        every: a.frame_every,
        settings: Some(affordance_proto::v1::RenderSettings {
            camera: a.camera.clone(),
            width,
            height,
            format: affordance_proto::v1::ImageFormat::Rgb as i32,
        }),
    });
    let report = experiment::run_sequence(
        &mut env,
        &perception,
        object,
        a.seed,
        &sequence,
        frame_request,
        &mut |frames, after_h0| match video.as_mut() {
            Some(v) => v.behavior(frames, after_h0).map_err(anyhow::Error::msg),
            None => Ok(()),
        },
    )?;
    env.close();
    if let (Some(v), Some(path)) = (video, &a.video) {
        let n = v.frames();
        v.finish()
            .map_err(anyhow::Error::msg)
            .with_context(|| format!("writing the video {}", path.display()))?;
        eprintln!("wrote {n} frames to {}", path.display());
    }
    if a.json {
        println!("{}", serde_json::to_string(&report)?);
        return Ok(());
    }
    let frames = perception.layout.frame_names();
    let mut header = format!("{:<24}", "behavior");
    for f in &frames {
        header.push_str(&format!(" {:>9}", format!("I1 {f}")));
    }
    println!("{header}  gamma  moved  bound  outcome");
    for s in &report.steps {
        let mut line = format!("{:<24}", s.behavior);
        for f in &frames {
            line.push_str(&format!(
                " {:>6.2} cm",
                s.invariant_cm.get(f).copied().unwrap_or(f64::NAN)
            ));
        }
        println!(
            "{line}  {:<5}  {:<5}  {:<5}  {}",
            s.gamma, s.moved, s.bound, s.outcome
        );
    }
    Ok(())
}

fn verify(conn: &Target, catalogue: &Catalogue, a: VerifyArgs) -> anyhow::Result<()> {
    let text = std::fs::read_to_string(&a.table)
        .with_context(|| format!("reading {}", a.table.display()))?;
    let saved: TableJson = match serde_json::from_str(&text) {
        Ok(t) => t,
        Err(e) => babbler::prior::prediction_table(&text).ok_or_else(|| {
            Usage(format!(
                "{} is not a table written by learn, nor the JSON of predict: {e}",
                a.table.display()
            ))
        })?,
    };
    let object = parse_object(catalogue, a.object.as_deref().unwrap_or(&saved.object))?;
    // Judged as the table was made, unless told otherwise.
    let p = &saved.provenance;
    let detection = experiment::Detection {
        detect: match a.detect {
            Some(d) => d,
            None => p
                .detect
                .parse()
                .map_err(|e: String| Usage(format!("{}: provenance: {e}", a.table.display())))?,
        },
        i2_threshold: a.i2_threshold.unwrap_or(p.i2_threshold),
    };
    let found = experiment::verify(
        conn,
        saved,
        object,
        a.seed,
        a.tries,
        detection,
        Box::new(|m: &str| eprintln!("{m}")),
    )
    .map_err(|e| match e.downcast::<SettingsMismatch>() {
        Ok(m) => Usage(format!("{}: {m}", a.table.display())).into(),
        Err(e) => e,
    })?;
    for e in &found.entries {
        println!("{:<60} binds {}/{}", e.sequence, e.bound, e.tries);
    }
    println!(
        "{object}: {} of {} entries still bind reliably (at least {:.0}% of {} tries; {} setups drawn again)",
        found.entries.iter().filter(|e| e.reliable).count(),
        found.entries.len(),
        found.min_reproduction * 100.0,
        a.tries,
        found.redrawn
    );
    Ok(())
}
