//! `babbler`: learns the binding affordances of objects, runs a sequence, or
//! verifies a learned table, against `sim-server`s given by address or one
//! embedded in this process (still over gRPC on loopback). Parses, wires and
//! prints; the learning is in the library.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, bail};
use babbler::client::{Connection, GrpcEnv};
use babbler::learner::{Counts, Event, Learner, LearnerConfig};
use babbler::perception::{Layout, Perception};
use babbler::table::{Provenance, Table, TableJson, count_noun, markdown_report};
use clap::{Args, Parser, Subcommand};
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use sim_server::{ACTIONS, Behavior, ObjectKind, parse_sequence};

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
    #[arg(long = "server", global = true, value_parser = sim_server::server::parse_server_url)]
    servers: Vec<String>,
    /// Bearer token for the servers (also BABBLER_TOKEN).
    #[arg(long, global = true, env = "BABBLER_TOKEN", hide_env_values = true)]
    token: Option<String>,
    /// PEM certificate of the CA that signed the servers' TLS certificates.
    #[arg(long, global = true)]
    ca_cert: Option<PathBuf>,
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
}

#[derive(Args, Debug)]
struct LearnArgs {
    /// An object name, or `all`.
    #[arg(long)]
    object: String,
    /// Simulated minutes of babbling and tests per object.
    #[arg(long, default_value_t = 30.0)]
    sim_minutes: f64,
    /// Seed; each object's seed derives from it.
    #[arg(long, default_value_t = 0)]
    seed: u64,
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

    fn apply(&self, p: &mut Perception) {
        p.detect = self.detect;
        p.i2_threshold = self.i2_threshold;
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
    /// A table written by `learn`.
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
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_ansi(sim_server::server::stderr_wants_colour())
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn")),
        )
        .init();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            if e.downcast_ref::<Usage>().is_some() {
                ExitCode::from(2)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}

fn parse_object(name: &str) -> anyhow::Result<ObjectKind> {
    name.parse()
        .map_err(|e: sim_server::catalogue::UnknownObject| Usage(e.to_string()).into())
}

fn run(cli: Cli) -> anyhow::Result<()> {
    // Check what was typed before starting anything.
    match &cli.command {
        Command::Learn(a) => {
            if a.object != "all" {
                parse_object(&a.object)?;
            }
            if !(a.sim_minutes.is_finite() && a.sim_minutes > 0.0 && a.sim_minutes <= 100_000.0) {
                bail!(Usage(format!(
                    "--sim-minutes {} must be a positive number of minutes",
                    a.sim_minutes
                )));
            }
            if !(0.0..=1.0).contains(&a.min_reproduction) {
                bail!(Usage(format!(
                    "--min-reproduction {} must be a fraction between 0 and 1",
                    a.min_reproduction
                )));
            }
            a.detection.check()?;
        }
        Command::Run(a) => {
            a.detection.check()?;
            parse_object(&a.object)?;
            parse_sequence(&a.sequence).map_err(|e| Usage(format!("the sequence: {e}")))?;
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
                parse_object(o)?;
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
            sim_server::server::check_ca_cert(url, true, "--ca-cert").map_err(Usage)?;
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
    let urls = if cli.global.servers.is_empty() {
        vec![embedded_server(&server_rt)?]
    } else {
        cli.global.servers.clone()
    };
    let connections: Vec<Connection> = urls
        .iter()
        .map(|url| Connection {
            url: url.clone(),
            token: cli.global.token.clone(),
            ca_cert: ca_cert.clone(),
        })
        .collect();
    match cli.command {
        Command::Learn(a) => learn(&connections, a),
        Command::Run(a) => run_sequence(&connections[0], a),
        Command::Verify(a) => verify(&connections[0], a),
    }
}

fn embedded_server(rt: &tokio::runtime::Runtime) -> anyhow::Result<String> {
    let listener = rt
        .block_on(tokio::net::TcpListener::bind("127.0.0.1:0"))
        .context("binding the embedded server")?;
    let addr = listener.local_addr()?;
    let config = sim_server::server::ServerConfig {
        max_sessions: 64,
        ..Default::default()
    };
    rt.spawn(async move {
        if let Err(e) = sim_server::server::serve(listener, config, std::future::pending()).await {
            eprintln!("error: the embedded server stopped: {e:#}");
        }
    });
    Ok(format!("http://{addr}"))
}

/// Opens a session for `object` and reads the server's layout for perception.
fn open_session(
    conn: &Connection,
    object: &str,
    seed: u64,
    sample_every: u32,
    detection: &Detection,
    notify: Box<dyn Fn(&str) + Send>,
) -> anyhow::Result<(GrpcEnv, Perception)> {
    let mut env = GrpcEnv::new(conn, object, seed, sample_every, notify)?;
    let spec = env.spec()?;
    let layout = Layout::from_spec(&spec).map_err(anyhow::Error::msg)?;
    let mut perception = Perception::new(layout);
    detection.apply(&mut perception);
    Ok((env, perception))
}

/// Each object's seed, from the user's seed and the object.
fn object_seed(seed: u64, object: ObjectKind) -> u64 {
    let mut z = seed ^ (object as u64 + 1).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Writes `text` to `path` atomically and durably: a temporary file of a
/// unique name beside it, flushed to disk, renamed over `path`, and the
/// folder flushed, so that a kill or a power cut leaves the old file or the
/// new one, whole.
fn write_atomic(path: &Path, text: &str) -> anyhow::Result<()> {
    use std::io::Write;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let context = || format!("writing {}", path.display());
    let mut tmp = tempfile::Builder::new()
        .prefix(".partial-")
        .tempfile_in(dir)
        .with_context(context)?;
    tmp.write_all(text.as_bytes()).with_context(context)?;
    tmp.as_file().sync_all().with_context(context)?;
    tmp.persist(path)
        .map_err(|e| e.error)
        .with_context(context)?;
    #[cfg(unix)]
    std::fs::File::open(dir)
        .and_then(|d| d.sync_all())
        .with_context(context)?;
    Ok(())
}

struct ObjectRun {
    json: TableJson,
    table: Table,
    wall: f64,
}

fn learn(connections: &[Connection], a: LearnArgs) -> anyhow::Result<()> {
    let objects: Vec<ObjectKind> = if a.object == "all" {
        ObjectKind::ALL.to_vec()
    } else {
        vec![parse_object(&a.object)?]
    };
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let bars = MultiProgress::new();
    let style = ProgressStyle::with_template("{prefix:>9} [{bar:30}] {pos:>5}/{len} sim s  {msg}")
        .expect("a valid template")
        .progress_chars("=> ");
    let a = Arc::new(a);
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
            let a = Arc::clone(&a);
            let servers: Vec<String> = connections.iter().map(|c| c.url.clone()).collect();
            std::thread::spawn(move || {
                (0..a.repeat)
                    .map(|r| learn_object(&conn, object, &a, &bar, servers.clone(), r))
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
                usage |= e.downcast_ref::<Usage>().is_some();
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
    let mut report = String::new();
    if objects.len() > 1 || a.repeat > 1 {
        let tables: Vec<TableJson> = runs.iter().map(|r| r.json.clone()).collect();
        report = markdown_report(&tables);
    }
    if a.repeat > 1 {
        report.push_str(&format!("\n# Across {} runs\n", a.repeat));
        for runs in &per_object {
            let tables: Vec<TableJson> = runs.iter().map(|r| r.json.clone()).collect();
            let summary = babbler::table::RepeatSummary::new(&tables);
            println!("{}", summary.render());
            report.push_str(&summary.markdown());
            let name = &summary.object;
            write_atomic(
                &a.out.join(format!("{name}.repeat.json")),
                &serde_json::to_string_pretty(&summary)?,
            )?;
        }
    }
    let findings = (a.repeat > 1).then(|| {
        let tables: Vec<Vec<TableJson>> = per_object
            .iter()
            .map(|runs| runs.iter().map(|r| r.json.clone()).collect())
            .collect();
        babbler::findings::count(&tables)
    });
    if let Some(f) = &findings {
        println!("{}", f.render());
        report.push_str(&f.markdown());
        write_atomic(
            &a.out.join("findings.json"),
            &serde_json::to_string_pretty(f)?,
        )?;
    }
    if a.plots {
        let tables: Vec<TableJson> = runs.iter().map(|r| r.json.clone()).collect();
        let dir = a.out.join("plots");
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        babbler::plots::entries_over_time(&tables, &dir.join("entries.png"))?;
        let epsilon = tables
            .first()
            .map(|t| t.provenance.epsilon_cm)
            .unwrap_or(babbler::perception::DEFAULT_EPSILON * 100.0);
        babbler::plots::arm_against_wrist(&tables, epsilon, &dir.join("invariants.png"))?;
        if report.is_empty() {
            let tables: Vec<TableJson> = runs.iter().map(|r| r.json.clone()).collect();
            report = markdown_report(&tables);
        }
        report.push_str(
            "\n# Plots\n\n![Entries found against simulated time](plots/entries.png)\n\n\
             ![I1 in the arm frame against the wrist frame](plots/invariants.png)\n",
        );
        if let Some(f) = &findings {
            babbler::plots::findings(f, &dir.join("findings.png"))?;
            report.push_str("\n![In how many runs each finding holds](plots/findings.png)\n");
        }
    }
    if !report.is_empty() {
        write_atomic(&a.out.join("report.md"), &report)?;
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

fn learn_object(
    conn: &Connection,
    object: ObjectKind,
    a: &LearnArgs,
    bar: &ProgressBar,
    servers: Vec<String>,
    run: u32,
) -> anyhow::Result<ObjectRun> {
    let started = Instant::now();
    let name = object.name();
    let out = if a.repeat > 1 {
        a.out.join(format!("run-{run}"))
    } else {
        a.out.clone()
    };
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let json_path = out.join(format!("{name}.json"));
    let seed = object_seed(a.seed.wrapping_add(u64::from(run)), object);
    let done_before = a.sim_minutes * 60.0 * f64::from(run);
    let notice = bar.clone();
    let (mut env, perception) = open_session(
        conn,
        name,
        seed,
        a.sample_every,
        &a.detection,
        Box::new(move |m: &str| say(&notice, &format!("{name}: {m}"))),
    )?;
    let frames = perception.layout.frame_names();
    let spec = env.spec()?;
    let provenance = Provenance {
        version: env!("CARGO_PKG_VERSION").to_string(),
        seed,
        base_seed: a.seed,
        budget_sim_seconds: a.sim_minutes * 60.0,
        max_len: a.max_len as usize,
        excursion: a.excursion as usize,
        retests: a.retests,
        min_reproduction: a.min_reproduction,
        epsilon_cm: perception.epsilon * 100.0,
        moved_threshold_cm: perception.moved_threshold * 100.0,
        i2_threshold: perception.i2_threshold,
        detect: perception.detect.name().to_string(),
        sample_every: a.sample_every,
        dt: spec.dt,
        solver: format!(
            "rapier3d, {} iterations, {} stabilization iterations, contacts at {} Hz",
            sim_server::scene::SOLVER_ITERATIONS,
            sim_server::scene::STABILIZATION_ITERATIONS,
            sim_server::scene::CONTACT_FREQUENCY
        ),
        servers,
    };

    // Resume from a checkpoint: its entries and what it had used.
    let (mut table, counts) = match (a.resume, std::fs::read_to_string(&json_path)) {
        (true, Ok(text)) => {
            let saved: TableJson = serde_json::from_str(&text)
                .with_context(|| format!("reading the checkpoint {}", json_path.display()))?;
            if saved.complete {
                bar.set_message(format!("done earlier: {} entries", saved.entries.len()));
                let (table, _) = saved.table().map_err(anyhow::Error::msg)?;
                return Ok(ObjectRun {
                    json: saved,
                    table,
                    wall: 0.0,
                });
            }
            let p = &saved.provenance;
            let same = p.detect == provenance.detect
                && p.i2_threshold == provenance.i2_threshold
                && p.max_len == provenance.max_len
                && p.excursion == provenance.excursion
                && p.seed == provenance.seed
                && p.sample_every == provenance.sample_every
                && p.budget_sim_seconds == provenance.budget_sim_seconds;
            if !same {
                bail!(Usage(format!(
                    "{}: the checkpoint was made with other settings (seed {}, --detect {}, --i2-threshold {}, --max-len {}, --excursion {}, --sample-every {}, {} simulated s); resume with the same ones, or start afresh in another --out",
                    json_path.display(),
                    p.seed,
                    p.detect,
                    p.i2_threshold,
                    p.max_len,
                    p.excursion,
                    p.sample_every,
                    p.budget_sim_seconds
                )));
            }
            say(
                bar,
                &format!(
                    "{name}: resuming with {} candidates after {:.0} simulated s",
                    saved.entries.len() + saved.candidates.len(),
                    saved.sim_seconds
                ),
            );
            saved.table().map_err(anyhow::Error::msg)?
        }
        _ => (Table::new(frames), Counts::default()),
    };
    table.min_reproduction = a.min_reproduction;
    let config = LearnerConfig {
        seed,
        budget: a.sim_minutes * 60.0,
        max_len: a.max_len as usize,
        retests: a.retests,
        excursion: a.excursion as usize,
    };
    let mut learner = Learner::new(config, &perception, counts);
    let mut checkpoint_error = None;
    let mut last_checkpoint = 0u64;
    learner.learn(&mut env, &mut table, &mut |event, table, counts| {
        bar.set_position((done_before + counts.used) as u64);
        bar.set_message(format!(
            "{} behaviors, {} entries",
            counts.behaviors,
            table.len()
        ));
        let due = matches!(event, Event::Entry) || counts.behaviors >= last_checkpoint + 500;
        if due {
            last_checkpoint = counts.behaviors;
            let json = TableJson::new(
                name,
                table,
                counts,
                &Default::default(),
                false,
                provenance.clone(),
            );
            if let Err(e) = write_atomic(
                &json_path,
                &serde_json::to_string_pretty(&json).unwrap_or_default(),
            ) {
                checkpoint_error = Some(e);
            }
        }
    })?;
    if let Some(e) = checkpoint_error {
        return Err(e);
    }
    bar.set_message(format!("re-testing {} candidates", table.len()));
    let retesting = learner.retest(&mut env, &mut table)?;
    let json = TableJson::new(name, &table, &learner.counts, &retesting, true, provenance);
    write_atomic(&json_path, &serde_json::to_string_pretty(&json)?)?;
    write_atomic(&out.join(format!("{name}.csv")), &json.csv())?;
    let message = format!(
        "run {}/{}: {} behaviors, {} entries, {} other candidates, {:.1} s wall",
        run + 1,
        a.repeat,
        learner.counts.behaviors,
        json.entries.len(),
        json.candidates.len(),
        started.elapsed().as_secs_f64()
    );
    if run + 1 == a.repeat {
        bar.finish_with_message(message);
    } else {
        bar.set_message(message);
    }
    env.close();
    Ok(ObjectRun {
        json,
        table,
        wall: started.elapsed().as_secs_f64(),
    })
}

fn run_sequence(conn: &Connection, a: RunArgs) -> anyhow::Result<()> {
    let object = parse_object(&a.object)?;
    let sequence = parse_sequence(&a.sequence).map_err(|e| Usage(e.to_string()))?;
    let (mut env, perception) = open_session(
        conn,
        object.name(),
        a.seed,
        0,
        &a.detection,
        Box::new(|m: &str| eprintln!("{m}")),
    )?;
    let frames = perception.layout.frame_names();
    let mut steps = Vec::new();
    let all: Vec<Behavior> = std::iter::once(ACTIONS[0])
        .chain(sequence.iter().copied())
        .collect();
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
    for (i, b) in all.iter().enumerate() {
        let r = env
            .step_with_frames(*b, frame_request.clone())
            .context("the run cannot go on")?;
        if let Some(v) = video.as_mut() {
            v.behavior(&r.frames, i > 0).map_err(anyhow::Error::msg)?;
        }
        if i == 0 {
            continue; // h0 is not listed.
        }
        let samples: Vec<&[f32]> = r.trajectory.iter().map(|o| o.values.as_slice()).collect();
        let corners = r.observation.as_ref().map(|o| o.corner_count).unwrap_or(0) as usize;
        let j = perception.judge(&samples, corners);
        let invariant_cm: serde_json::Map<String, serde_json::Value> = frames
            .iter()
            .zip(&j.invariants)
            .map(|(f, v)| (f.clone(), serde_json::json!((v * 1e4).round() / 100.0)))
            .collect();
        let i2: serde_json::Map<String, serde_json::Value> = frames
            .iter()
            .zip(&j.i2)
            .map(|(f, v)| {
                (
                    f.clone(),
                    serde_json::json!(v.map(|v| (v * 1e3).round() / 1e3)),
                )
            })
            .collect();
        let frame_moved: serde_json::Map<String, serde_json::Value> = frames
            .iter()
            .zip(&j.frame_moved)
            .map(|(f, v)| (f.clone(), serde_json::json!(v)))
            .collect();
        steps.push(serde_json::json!({
            "behavior": b.to_string(),
            "invariant_cm": invariant_cm,
            "i2": i2,
            "frame_moved": frame_moved,
            "gamma": j.gamma,
            "moved": j.moved,
            "bound": j.bound(),
            "outcome": babbler::client::outcome_of(r.outcome).map(|o| o.name()).unwrap_or("unspecified"),
            "object_out_of_reach": r.object_out_of_reach,
            "sim_time": r.observation.map(|o| o.sim_time).unwrap_or(0.0),
        }));
    }
    env.close();
    if let (Some(v), Some(path)) = (video, &a.video) {
        let n = v.frames();
        v.finish()
            .map_err(anyhow::Error::msg)
            .with_context(|| format!("writing the video {}", path.display()))?;
        eprintln!("wrote {n} frames to {}", path.display());
    }
    if a.json {
        let out = serde_json::json!({
            "object": object.name(),
            "seed": a.seed,
            "steps": steps,
            "detect": perception.detect.name(),
            "epsilon_cm": perception.epsilon * 100.0,
            "moved_threshold_cm": perception.moved_threshold * 100.0,
            "i2_threshold": perception.i2_threshold,
            "version": env!("CARGO_PKG_VERSION"),
        });
        println!("{}", serde_json::to_string(&out)?);
    } else {
        let mut header = format!("{:<24}", "behavior");
        for f in &frames {
            header.push_str(&format!(" {:>9}", format!("I1 {f}")));
        }
        println!("{header}  gamma  moved  bound  outcome");
        for s in &steps {
            let mut line = format!("{:<24}", s["behavior"].as_str().unwrap_or(""));
            for f in &frames {
                line.push_str(&format!(
                    " {:>6.2} cm",
                    s["invariant_cm"][f].as_f64().unwrap_or(f64::NAN)
                ));
            }
            let flag = |k: &str| s[k].as_bool().unwrap_or(false).to_string();
            println!(
                "{line}  {:<5}  {:<5}  {:<5}  {}",
                flag("gamma"),
                flag("moved"),
                flag("bound"),
                s["outcome"].as_str().unwrap_or("")
            );
        }
    }
    Ok(())
}

fn verify(conn: &Connection, a: VerifyArgs) -> anyhow::Result<()> {
    let text = std::fs::read_to_string(&a.table)
        .with_context(|| format!("reading {}", a.table.display()))?;
    let saved: TableJson = serde_json::from_str(&text).map_err(|e| {
        Usage(format!(
            "{} is not a table written by learn: {e}",
            a.table.display()
        ))
    })?;
    let object = parse_object(a.object.as_deref().unwrap_or(&saved.object))?;
    let mut saved = saved;
    saved.candidates.clear();
    let (mut table, _) = saved
        .table()
        .map_err(|e| Usage(format!("{}: {e}", a.table.display())))?;
    // Judged as the table was made, unless told otherwise.
    let p = &saved.provenance;
    let detection = Detection {
        detect: match a.detect {
            Some(d) => d,
            None => p
                .detect
                .parse()
                .map_err(|e: String| Usage(format!("{}: provenance: {e}", a.table.display())))?,
        },
        i2_threshold: a.i2_threshold.unwrap_or(p.i2_threshold),
    };
    let (mut env, perception) = open_session(
        conn,
        object.name(),
        a.seed,
        p.sample_every,
        &detection,
        Box::new(|m: &str| eprintln!("{m}")),
    )?;
    // The affordance table's entries (not its other candidates), re-tested
    // as the learner re-tests its candidates: from h0 and fresh
    // placements, setups that fail drawn again.
    let min = table.min_reproduction;
    for e in &mut table.entries {
        e.reproduction = None;
    }
    let config = LearnerConfig {
        seed: a.seed,
        budget: 0.0,
        max_len: saved.provenance.max_len,
        retests: a.tries,
        excursion: saved.provenance.excursion,
    };
    let mut learner = Learner::new(config, &perception, Counts::default());
    let report = learner.retest(&mut env, &mut table)?;
    let mut still = 0;
    for e in &table.entries {
        let (bound, tries) = e.reproduction.unwrap_or((0, a.tries));
        if table.is_reliable(e) {
            still += 1;
        }
        println!("{:<60} binds {bound}/{tries}", e.text());
    }
    println!(
        "{object}: {still} of {} entries still bind reliably (at least {:.0}% of {} tries; {} setups drawn again)",
        table.len(),
        min * 100.0,
        a.tries,
        report.redrawn
    );
    env.close();
    Ok(())
}
