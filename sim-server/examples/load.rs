//! A load and soak harness for a real `sim-server` process.
//!
//! It starts the `sim-server` binary found next to this example
//! (`target/<profile>/sim-server`, or `--server-bin PATH`) on a free
//! loopback port, or aims at a running server (`--server URL`, with
//! `--server-pid PID` to read its memory). For each client count N of
//! `--clients` (default 1,2,4,8,16,32,64) it runs N client tasks for
//! `--seconds` (default 10), each on a channel of its own with a session of
//! its own (`--object`, default stick), repeating a fixed cycle: a Reset
//! (the session's seed again, so the object is placed where it was at the
//! start), then the discrete actions touch-object(0), close-gripper,
//! lift-arm(+20), rotate-arm(+20), rotate-wrist(+20), rotate-wrist(-20),
//! rotate-arm(-20), lower-arm, open-gripper: the object is held from the
//! lift to the lowering, most of the simulated time, and set down where it
//! was picked up. Each N prints one row: behaviors (Steps) per wall
//! second, simulated seconds per wall second (the Steps' physics steps
//! times the time step, summed over the clients), the share of simulated
//! time in behaviors that end with the object held (both inner finger
//! sensors pressed), the p50 and p99 latency of a Step, the errors by status code,
//! and the server's resident memory (VmRSS) before the sessions were
//! created and at the end of the run, the sessions still open (the next
//! row's "before" shows what closing them gave back).
//!
//! With `--sequence`, each cycle's behaviors go as one StepSequence after
//! the Reset instead of a Step each: two round trips a cycle instead of
//! ten (the p50 and p99 are then of the StepSequences).
//!
//! `--soak MINUTES` runs one client count (`--clients`, default 4) for that
//! long instead, prints a line every `--every` seconds (default 30) with
//! the RSS, and the RSS growth at the end.
//!
//! ```sh
//! cargo build --release -p sim-server --bin sim-server
//! cargo run --release -p sim-server --example load -- --seconds 10
//! cargo run --release -p sim-server --example load -- --soak 120
//! ```
//!
//! The clients run in this process on one current-thread runtime (as the
//! babbler's do): on a small machine they share the cores with the server,
//! so read the figures as what one machine does with both.

use std::collections::BTreeMap;
use std::net::TcpListener;
use std::path::PathBuf;
use std::process::{Child, Command, ExitCode, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use affordance_proto::v1::simulator_client::SimulatorClient;
use affordance_proto::v1::{self, step_request::Action};
use affordance_world::observation::LAYOUT;
use affordance_world::{ACTIONS, HOLDING_CYCLE, ObjectKind, robot, scene};
use anyhow::{Context, bail};
use clap::{CommandFactory, Parser, error::ErrorKind};
use tokio::task::JoinSet;
use tonic::transport::Channel;

/// The client counts of a load run when `--clients` is not given.
const DEFAULT_CLIENTS: [u32; 7] = [1, 2, 4, 8, 16, 32, 64];

/// The client count of a soak run when `--clients` is not given.
const DEFAULT_SOAK_CLIENTS: u32 = 4;

/// Load and soak a sim-server: behaviors/s, simulated s per wall s,
/// latency, errors and memory for each number of concurrent clients.
#[derive(Parser, Debug)]
#[command(name = "load", about)]
struct Cli {
    /// Client counts, comma-separated (a load run: 1,2,4,8,16,32,64; a
    /// soak: 4).
    #[arg(long, value_delimiter = ',', value_parser = clap::value_parser!(u32).range(1..=4096))]
    clients: Option<Vec<u32>>,
    /// Wall seconds per client count.
    #[arg(long, default_value = "10", allow_negative_numbers = true, value_parser = positive_seconds)]
    seconds: f64,
    /// The object of every session.
    #[arg(long, default_value = "stick", value_parser = object_name)]
    object: String,
    /// Seed of the first client's session; client i uses seed + i.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Run one client count for this many minutes, printing the server's
    /// memory as it goes.
    #[arg(long, value_name = "MINUTES", allow_negative_numbers = true, value_parser = positive_minutes)]
    soak: Option<f64>,
    /// Seconds between the lines of a soak.
    #[arg(long, default_value = "30", requires = "soak", allow_negative_numbers = true, value_parser = positive_seconds)]
    every: f64,
    /// The sim-server binary to start (default: `sim-server` in the target
    /// directory this example was built into).
    #[arg(long, value_name = "PATH", conflicts_with = "server")]
    server_bin: Option<PathBuf>,
    /// Aim at a running plain-text server instead of starting one.
    #[arg(long, value_name = "URL", value_parser = plain_server_url)]
    server: Option<String>,
    /// The process id of the --server, to read its memory from /proc.
    #[arg(long, value_name = "PID", requires = "server")]
    server_pid: Option<u32>,
    /// Send each cycle's behaviors as one StepSequence instead of a Step
    /// each (a row's latencies are then of the StepSequences).
    #[arg(long)]
    sequence: bool,
}

fn positive_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= 1e7 => Ok(v),
        _ => Err(format!(
            "{s:?} is not a positive number of seconds (e.g. 10 or 0.5)"
        )),
    }
}

fn positive_minutes(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= 1e5 => Ok(v),
        _ => Err(format!(
            "{s:?} is not a positive number of minutes (e.g. 2 or 0.5)"
        )),
    }
}

fn object_name(s: &str) -> Result<String, String> {
    s.parse::<ObjectKind>()
        .map(|o| o.name().to_string())
        .map_err(|e| e.to_string())
}

fn plain_server_url(s: &str) -> Result<String, String> {
    let url = affordance_proto::connect::parse_server_url(s)?;
    if url.starts_with("https://") {
        return Err(format!(
            "{url}: this harness speaks plain http:// only (no TLS, no token); aim it at a server on loopback"
        ));
    }
    Ok(url)
}

/// What one run of N clients measured.
#[derive(Default)]
struct Tally {
    behaviors: u64,
    sim_seconds: f64,
    /// Simulated seconds of the behaviors that ended with the object held.
    held_seconds: f64,
    latencies_us: Vec<u32>,
    errors: BTreeMap<String, u64>,
}

impl Tally {
    fn add(&mut self, other: Tally) {
        self.behaviors += other.behaviors;
        self.sim_seconds += other.sim_seconds;
        self.held_seconds += other.held_seconds;
        self.latencies_us.extend(other.latencies_us);
        for (code, n) in other.errors {
            *self.errors.entry(code).or_default() += n;
        }
    }

    fn error(&mut self, code: String) {
        *self.errors.entry(code).or_default() += 1;
    }

    /// Counts a request that failed, here and in `progress`.
    fn refused(&mut self, code: String, progress: &Progress) {
        self.error(code);
        progress.errors.fetch_add(1, Ordering::Relaxed);
    }

    fn latency(&mut self, elapsed: Duration) {
        self.latencies_us
            .push(elapsed.as_micros().min(u128::from(u32::MAX)) as u32);
    }

    /// Counts a behavior that ran, here and in `progress`.
    fn behavior(&mut self, r: &v1::StepResponse, progress: &Progress) {
        let advance = f64::from(r.steps) * f64::from(scene::DT);
        self.behaviors += 1;
        self.sim_seconds += advance;
        if held(r) {
            self.held_seconds += advance;
        }
        progress.behaviors.fetch_add(1, Ordering::Relaxed);
        progress
            .sim_nanos
            .fetch_add((advance * 1e9) as u64, Ordering::Relaxed);
    }

    /// The share of the simulated time with the object held, in per cent.
    fn held_percent(&self) -> String {
        if self.sim_seconds > 0.0 {
            format!("{:.0}", 100.0 * self.held_seconds / self.sim_seconds)
        } else {
            "-".to_string()
        }
    }
}

/// Whether a Step ends holding the object: both inner finger sensors
/// pressed (in this cycle only the object can be between the fingers).
fn held(r: &v1::StepResponse) -> bool {
    let tactile = LAYOUT
        .iter()
        .find(|b| b.name == "touch")
        .map_or(usize::MAX, |b| b.offset);
    r.observation.as_ref().is_some_and(|o| {
        [robot::LEFT_INNER, robot::RIGHT_INNER]
            .iter()
            .all(|&i| o.values.get(tactile + i).is_some_and(|&f| f > 0.0))
    })
}

/// Counters the clients of a soak update as they go.
#[derive(Default)]
struct Progress {
    behaviors: AtomicU64,
    sim_nanos: AtomicU64,
    errors: AtomicU64,
}

/// The server under load: a child process, or one already running.
struct Target {
    url: String,
    pid: Option<u32>,
    child: Option<Child>,
}

impl Target {
    fn rss_kb(&self) -> Option<u64> {
        rss_kb(self.pid?)
    }

    /// Fails when the child server has exited.
    fn check_alive(&mut self) -> anyhow::Result<()> {
        if let Some(child) = &mut self.child
            && let Some(status) = child.try_wait()?
        {
            bail!("the sim-server exited during the run: {status}");
        }
        Ok(())
    }
}

impl Drop for Target {
    fn drop(&mut self) {
        if let Some(child) = &mut self.child {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

/// VmRSS of a process, in kB.
fn rss_kb(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
}

fn mb(kb: Option<u64>) -> String {
    kb.map_or_else(
        || "-".to_string(),
        |kb| format!("{:.1}", kb as f64 / 1024.0),
    )
}

/// The sim-server binary beside this example: examples are built into
/// `target/<profile>/examples/`, binaries into `target/<profile>/`.
fn default_server_bin() -> anyhow::Result<PathBuf> {
    let exe = std::env::current_exe().context("finding this example's own path")?;
    let profile_dir = exe
        .parent()
        .and_then(|examples| examples.parent())
        .context("this example is not inside a target directory")?;
    Ok(profile_dir.join(format!("sim-server{}", std::env::consts::EXE_SUFFIX)))
}

fn start_server(bin: PathBuf, max_sessions: u32) -> anyhow::Result<Target> {
    if !bin.is_file() {
        bail!(
            "no sim-server binary at {}: build it with `cargo build --release -p sim-server --bin sim-server` (the same profile as this example), or give --server-bin PATH",
            bin.display()
        );
    }
    // A free port: the operating system picks one, and the server takes it
    // over a moment later.
    let port = TcpListener::bind("127.0.0.1:0")?.local_addr()?.port();
    let child = Command::new(&bin)
        .arg("--listen")
        .arg(format!("127.0.0.1:{port}"))
        .arg("--max-sessions")
        .arg(max_sessions.max(64).to_string())
        .env("RUST_LOG", "warn")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .spawn()
        .with_context(|| format!("starting {}", bin.display()))?;
    Ok(Target {
        url: format!("http://127.0.0.1:{port}"),
        pid: Some(child.id()),
        child: Some(child),
    })
}

/// Waits until the server answers GetSpec; returns its version.
async fn wait_ready(target: &mut Target) -> anyhow::Result<String> {
    let give_up = Instant::now() + Duration::from_secs(20);
    loop {
        target.check_alive()?;
        let answer = async {
            let mut c = SimulatorClient::connect(target.url.clone()).await.ok()?;
            c.get_spec(v1::GetSpecRequest {}).await.ok()
        }
        .await;
        if let Some(spec) = answer {
            return Ok(spec.into_inner().version);
        }
        if Instant::now() > give_up {
            bail!("the server at {} did not answer within 20 s", target.url);
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

/// One client with its session, ready to run.
struct Client {
    client: SimulatorClient<Channel>,
    session_id: String,
    seed: u64,
    sequence: bool,
}

async fn open_client(
    url: String,
    object: String,
    seed: u64,
    sequence: bool,
) -> Result<Client, String> {
    let channel = Channel::from_shared(url)
        .map_err(|e| format!("bad URL: {e}"))?
        .connect()
        .await
        .map_err(|_| "connect".to_string())?;
    let mut client = SimulatorClient::new(channel);
    let created = client
        .create_session(v1::CreateSessionRequest {
            object,
            seed,
            ..Default::default()
        })
        .await
        .map_err(|s| format!("{:?}", s.code()))?
        .into_inner();
    Ok(Client {
        client,
        session_id: created.session_id,
        seed,
        sequence,
    })
}

/// Runs the cycle until `deadline`; a Step started before it runs to its end.
async fn run_client(mut c: Client, deadline: Instant, progress: Arc<Progress>) -> (Client, Tally) {
    let mut tally = Tally::default();
    // Each cycle is a Reset, then HOLDING_CYCLE; a Reset that fails is
    // tried again (numbered anew), so that no cycle starts elsewhere than
    // the seed's placement. Requests are numbered from 1, in the order they are sent.
    let mut turn = 0usize;
    for request_id in 1u64.. {
        if Instant::now() >= deadline {
            break;
        }
        let step = turn % (HOLDING_CYCLE.len() + 1);
        let Some(&index) = step.checked_sub(1).and_then(|i| HOLDING_CYCLE.get(i)) else {
            let reset = v1::ResetRequest {
                session_id: c.session_id.clone(),
                seed: Some(c.seed),
                request_id,
                ..Default::default()
            };
            match c.client.reset(reset).await {
                Ok(_) => turn += 1,
                Err(status) => {
                    tally.refused(format!("{:?}", status.code()), &progress);
                    tokio::time::sleep(Duration::from_millis(10)).await;
                }
            }
            continue;
        };
        if c.sequence {
            let request = v1::StepSequenceRequest {
                session_id: c.session_id.clone(),
                actions: HOLDING_CYCLE
                    .iter()
                    .map(|&i| v1::SequenceAction {
                        action: Some(v1::sequence_action::Action::Discrete(i)),
                    })
                    .collect(),
                request_id,
                ..Default::default()
            };
            let start = Instant::now();
            match c.client.step_sequence(request).await {
                Ok(r) => {
                    tally.latency(start.elapsed());
                    let r = r.into_inner();
                    for step in &r.steps {
                        tally.behavior(step, &progress);
                    }
                    if r.stopped.is_empty() {
                        turn += HOLDING_CYCLE.len();
                    } else {
                        tally.refused("stopped".to_string(), &progress);
                        turn = 0;
                    }
                }
                Err(status) => {
                    // The cycle starts again from its Reset.
                    tally.refused(format!("{:?}", status.code()), &progress);
                    turn = 0;
                    tokio::time::sleep(Duration::from_millis(10)).await;
                }
            }
            continue;
        }
        turn += 1;
        let request = v1::StepRequest {
            session_id: c.session_id.clone(),
            action: Some(Action::Discrete(index)),
            request_id,
            ..Default::default()
        };
        let start = Instant::now();
        match c.client.step(request).await {
            Ok(r) => {
                tally.latency(start.elapsed());
                tally.behavior(&r.into_inner(), &progress);
            }
            Err(status) => {
                tally.refused(format!("{:?}", status.code()), &progress);
                // Do not spin on a server that refuses everything.
                tokio::time::sleep(Duration::from_millis(10)).await;
            }
        }
    }
    (c, tally)
}

/// One run of `n` clients: sessions created, then the cycle for `seconds`.
struct Run {
    clients: Vec<Client>,
    tally: Tally,
    wall: Duration,
    rss_before: Option<u64>,
}

/// Creates the sessions of `n` clients (errors counted in the tally).
async fn open_clients(target: &Target, cli: &Cli, n: u32) -> (Vec<Client>, Tally) {
    let mut tally = Tally::default();
    let mut opening = JoinSet::new();
    for i in 0..n {
        opening.spawn(open_client(
            target.url.clone(),
            cli.object.clone(),
            cli.seed.wrapping_add(u64::from(i)),
            cli.sequence,
        ));
    }
    let mut clients = Vec::new();
    while let Some(opened) = opening.join_next().await {
        match opened {
            Ok(Ok(c)) => clients.push(c),
            Ok(Err(code)) => tally.error(code),
            Err(e) => tally.error(format!("task: {e}")),
        }
    }
    (clients, tally)
}

/// Starts the clients' cycles; they end at `deadline`.
fn start_clients(
    clients: Vec<Client>,
    deadline: Instant,
    progress: &Arc<Progress>,
) -> JoinSet<(Client, Tally)> {
    let mut running = JoinSet::new();
    for c in clients {
        running.spawn(run_client(c, deadline, Arc::clone(progress)));
    }
    running
}

async fn finish_clients(mut running: JoinSet<(Client, Tally)>, tally: &mut Tally) -> Vec<Client> {
    let mut clients = Vec::new();
    while let Some(done) = running.join_next().await {
        match done {
            Ok((c, t)) => {
                tally.add(t);
                clients.push(c);
            }
            Err(e) => tally.error(format!("task: {e}")),
        }
    }
    clients
}

async fn close_clients(clients: Vec<Client>) {
    let mut closing = JoinSet::new();
    for mut c in clients {
        closing.spawn(async move {
            let _ = c
                .client
                .close_session(v1::CloseSessionRequest {
                    session_id: c.session_id,
                })
                .await;
        });
    }
    while closing.join_next().await.is_some() {}
}

async fn run_load(target: &Target, cli: &Cli, n: u32) -> Run {
    let rss_before = target.rss_kb();
    let (clients, mut tally) = open_clients(target, cli, n).await;
    let start = Instant::now();
    let deadline = start + Duration::from_secs_f64(cli.seconds);
    let running = start_clients(clients, deadline, &Arc::new(Progress::default()));
    let clients = finish_clients(running, &mut tally).await;
    Run {
        clients,
        tally,
        wall: start.elapsed(),
        rss_before,
    }
}

/// The latency at quantile `q` (nearest rank), in milliseconds.
fn quantile_ms(sorted_us: &[u32], q: f64) -> String {
    if sorted_us.is_empty() {
        return "-".to_string();
    }
    let rank = ((sorted_us.len() as f64 * q).ceil() as usize).clamp(1, sorted_us.len());
    format!("{:.1}", f64::from(sorted_us[rank - 1]) / 1000.0)
}

fn errors_text(errors: &BTreeMap<String, u64>) -> String {
    let total: u64 = errors.values().sum();
    if total == 0 {
        return "0".to_string();
    }
    let by_code: Vec<String> = errors.iter().map(|(c, n)| format!("{c} {n}")).collect();
    format!("{total} ({})", by_code.join(", "))
}

fn cycle_text() -> String {
    let steps: Vec<String> = HOLDING_CYCLE
        .iter()
        .map(|&i| ACTIONS[i as usize].to_string())
        .collect();
    format!("Reset, {}", steps.join(" "))
}

async fn load(mut target: Target, cli: &Cli, counts: &[u32]) -> anyhow::Result<()> {
    println!(
        "{:>7} {:>11} {:>12} {:>6} {:>7} {:>7} {:>13} {:>13}  errors",
        "clients",
        "behaviors/s",
        "sim s/wall s",
        "held %",
        "p50 ms",
        "p99 ms",
        "RSS before MB",
        "RSS after MB"
    );
    for &n in counts {
        let mut run = run_load(&target, cli, n).await;
        let rss_after = target.rss_kb();
        close_clients(std::mem::take(&mut run.clients)).await;
        let wall = run.wall.as_secs_f64();
        run.tally.latencies_us.sort_unstable();
        println!(
            "{:>7} {:>11.1} {:>12.1} {:>6} {:>7} {:>7} {:>13} {:>13}  {}",
            n,
            run.tally.behaviors as f64 / wall,
            run.tally.sim_seconds / wall,
            run.tally.held_percent(),
            quantile_ms(&run.tally.latencies_us, 0.50),
            quantile_ms(&run.tally.latencies_us, 0.99),
            mb(run.rss_before),
            mb(rss_after),
            errors_text(&run.tally.errors),
        );
        target.check_alive()?;
    }
    Ok(())
}

async fn soak(mut target: Target, cli: &Cli, n: u32, minutes: f64) -> anyhow::Result<()> {
    let rss_empty = target.rss_kb();
    let (clients, mut tally) = open_clients(&target, cli, n).await;
    let opened = clients.len();
    let rss_start = target.rss_kb();
    println!(
        "soak: {n} clients ({opened} sessions open) for {minutes} min; RSS {} MB without sessions, {} MB with them",
        mb(rss_empty),
        mb(rss_start)
    );
    println!(
        "{:>8} {:>10} {:>11} {:>12} {:>7} {:>7}",
        "minutes", "behaviors", "behaviors/s", "sim s/wall s", "errors", "RSS MB"
    );
    let progress = Arc::new(Progress::default());
    let start = Instant::now();
    let deadline = start + Duration::from_secs_f64(minutes * 60.0);
    let running = start_clients(clients, deadline, &progress);
    let every = Duration::from_secs_f64(cli.every);
    let (mut last_at, mut last_behaviors, mut last_sim) = (start, 0u64, 0u64);
    let mut tick = start + every;
    while tick <= deadline {
        tokio::time::sleep_until(tick.into()).await;
        let now = Instant::now();
        let behaviors = progress.behaviors.load(Ordering::Relaxed);
        let sim = progress.sim_nanos.load(Ordering::Relaxed);
        let dt = now.duration_since(last_at).as_secs_f64();
        println!(
            "{:>8.2} {:>10} {:>11.1} {:>12.1} {:>7} {:>7}",
            now.duration_since(start).as_secs_f64() / 60.0,
            behaviors,
            (behaviors - last_behaviors) as f64 / dt,
            (sim - last_sim) as f64 / 1e9 / dt,
            progress.errors.load(Ordering::Relaxed),
            mb(target.rss_kb()),
        );
        (last_at, last_behaviors, last_sim) = (now, behaviors, sim);
        target.check_alive()?;
        tick += every;
    }
    let clients = finish_clients(running, &mut tally).await;
    let wall = start.elapsed().as_secs_f64();
    let rss_end = target.rss_kb();
    close_clients(clients).await;
    let rss_closed = target.rss_kb();
    tally.latencies_us.sort_unstable();
    println!(
        "soak done: {} behaviors in {:.1} min, {:.1} behaviors/s, {:.1} sim s/wall s ({}% held), p50 {} ms, p99 {} ms, errors {}",
        tally.behaviors,
        wall / 60.0,
        tally.behaviors as f64 / wall,
        tally.sim_seconds / wall,
        tally.held_percent(),
        quantile_ms(&tally.latencies_us, 0.50),
        quantile_ms(&tally.latencies_us, 0.99),
        errors_text(&tally.errors),
    );
    match (rss_start, rss_end) {
        (Some(a), Some(b)) => println!(
            "RSS {} MB -> {} MB: growth {:+.1} MB ({:+.1}%); {} MB after closing the sessions",
            mb(Some(a)),
            mb(Some(b)),
            (b as f64 - a as f64) / 1024.0,
            (b as f64 - a as f64) / a as f64 * 100.0,
            mb(rss_closed),
        ),
        _ => println!("RSS unknown: give --server-pid with --server"),
    }
    target.check_alive()
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let usage = |message: String| -> ! {
        Cli::command()
            .error(ErrorKind::ArgumentConflict, message)
            .exit()
    };
    let counts = match (&cli.clients, cli.soak) {
        (Some(c), Some(_)) if c.len() != 1 => usage(format!(
            "--soak runs one client count, but --clients gives {}: give e.g. --clients 4",
            c.len()
        )),
        (Some(c), _) => c.clone(),
        (None, Some(_)) => vec![DEFAULT_SOAK_CLIENTS],
        (None, None) => DEFAULT_CLIENTS.to_vec(),
    };
    if let Some(pid) = cli.server_pid
        && rss_kb(pid).is_none()
    {
        usage(format!(
            "--server-pid {pid}: cannot read VmRSS from /proc/{pid}/status (no such process?)"
        ));
    }
    let result = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("starting the runtime")
        .and_then(|runtime| runtime.block_on(run(&cli, &counts)));
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

async fn run(cli: &Cli, counts: &[u32]) -> anyhow::Result<()> {
    let max = counts.iter().copied().max().unwrap_or(1);
    let mut target = match &cli.server {
        Some(url) => Target {
            url: url.clone(),
            pid: cli.server_pid,
            child: None,
        },
        None => {
            let bin = match &cli.server_bin {
                Some(bin) => bin.clone(),
                None => default_server_bin()?,
            };
            start_server(bin, max)?
        }
    };
    let version = wait_ready(&mut target).await?;
    println!(
        "sim-server {version} at {} (pid {}); object {}; cycle: {}",
        target.url,
        target
            .pid
            .map_or_else(|| "unknown".to_string(), |p| p.to_string()),
        cli.object,
        cycle_text()
    );
    match cli.soak {
        Some(minutes) => soak(target, cli, counts[0], minutes).await,
        None => {
            println!("{} s per client count", cli.seconds);
            load(target, cli, counts).await
        }
    }
}
