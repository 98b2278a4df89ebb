//! `sim-server`: serves the simulated world over gRPC, or checks that a
//! server is healthy. Parses, wires and serves; nothing else.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use anyhow::Context;
use clap::{Parser, Subcommand};
use sim_server::server::{ServerConfig, serve};

/// The binding-affordances simulation server.
#[derive(Parser, Debug)]
#[command(version, about)]
struct Cli {
    /// Address to listen on. Loopback by default; any other address exposes
    /// the server to the network (use --token, and TLS).
    #[arg(long, default_value = "127.0.0.1:50051")]
    listen: SocketAddr,
    /// Most sessions (worlds) held at once.
    #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    max_sessions: u32,
    /// Seconds after which an idle session is closed.
    #[arg(long, default_value_t = 600, value_parser = clap::value_parser!(u64).range(1..=31_536_000))]
    idle_timeout: u64,
    /// Require `authorization: Bearer <TOKEN>` on every simulator rpc
    /// (health and reflection stay open). Also read from SIM_SERVER_TOKEN.
    /// Printable ASCII without spaces.
    #[arg(long, env = "SIM_SERVER_TOKEN", hide_env_values = true,
          value_parser = parse_token)]
    token: Option<String>,
    /// PEM certificate chain for TLS (with --tls-key).
    #[arg(long, requires = "tls_key")]
    tls_cert: Option<PathBuf>,
    /// PEM private key for TLS (with --tls-cert).
    #[arg(long, requires = "tls_cert")]
    tls_key: Option<PathBuf>,
    /// Most client connections open at once. At the cap a newcomer takes
    /// the place of the oldest connection that has made no (authenticated)
    /// simulator call; if every one has, it is answered from a small
    /// reserve: health, and UNAVAILABLE for simulator calls.
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    max_connections: u32,
    /// Most client connections open at once from one IP address, under the
    /// same rules [default: --max-sessions].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    max_connections_per_peer: Option<u32>,
    /// With --token: seconds a connection may stay open without a simulator
    /// call that passed the token check (then it is closed). Also how long
    /// a connection answered from the reserve lives.
    #[arg(long, default_value_t = 5.0, value_parser = seconds)]
    auth_grace: f64,
    /// Seconds after which a connection from which no byte has come is
    /// closed (live clients answer the server's pings every 30 s).
    #[arg(long, default_value_t = 75.0, value_parser = seconds)]
    connection_silence: f64,
    /// Seconds that shutdown (SIGINT, SIGTERM) waits for open requests and
    /// connections before closing them.
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u64).range(0..=3600))]
    shutdown_timeout: u64,
    /// MiB of rendered frames that requests may hold at once, server-wide
    /// (a Step's frames, and a response kept for a retry).
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u32).range(1..=4095))]
    frame_budget_mib: u32,
    /// An objects file (TOML, docs/server.md): user-defined objects offered beside
    /// the seven. Repeatable. A file with an error stops the server (exit
    /// 2) before it serves.
    #[arg(long = "objects", value_name = "FILE")]
    objects: Vec<PathBuf>,
    /// Serve Prometheus text metrics on `GET /metrics` at this address
    /// (HTTP/1, no TLS, no token: keep it on a network only operators
    /// reach): sessions open, behaviors and simulated seconds run, errors
    /// by status code, Step latency, the frame budget in use.
    #[arg(long, value_name = "ADDR")]
    metrics: Option<SocketAddr>,
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Exit 0 when the server at --server answers its health check as
    /// serving (for container health checks), 1 when it does not, 2 for a
    /// mistake in the arguments.
    Health {
        /// The server's URL (https:// for a server with TLS; give --ca-cert).
        /// Also read from SIM_SERVER_HEALTH_URL (a container's health check
        /// of a server with TLS sets it).
        #[arg(long, env = "SIM_SERVER_HEALTH_URL", default_value = "http://127.0.0.1:50051", value_parser = affordance_proto::connect::parse_server_url)]
        server: String,
        /// PEM certificate of the CA that signed the server's certificate
        /// (for https://; the server's own certificate when self-signed).
        /// Also read from SIM_SERVER_HEALTH_CA_CERT.
        #[arg(long, env = "SIM_SERVER_HEALTH_CA_CERT")]
        ca_cert: Option<PathBuf>,
        /// Seconds to wait for an answer.
        #[arg(long, default_value_t = 3)]
        timeout: u64,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if cli.command.is_none() {
        with_malloc_settings();
    }
    sim_server::server::init_logs("info");
    let runtime = match tokio::runtime::Runtime::new() {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("error: cannot start the runtime: {e}");
            return ExitCode::FAILURE;
        }
    };
    let result = match cli.command {
        Some(Command::Health {
            ref server,
            ref ca_cert,
            timeout,
        }) => match health_endpoint(server, ca_cert.as_deref()) {
            // Connecting may take the whole --timeout, not the clients' 5 s.
            Ok(endpoint) => runtime.block_on(health(
                server.clone(),
                endpoint.connect_timeout(Duration::from_secs(timeout)),
                Duration::from_secs(timeout),
            )),
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
        },
        None => {
            // Before serving: a bad file must not leave half a catalogue up.
            let catalogue = match affordance_world::load_objects_files(&cli.objects) {
                Ok(c) => c,
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::from(2);
                }
            };
            runtime.block_on(run(cli, catalogue))
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

async fn run(cli: Cli, catalogue: affordance_world::Catalogue) -> anyhow::Result<()> {
    let tls = match (&cli.tls_cert, &cli.tls_key) {
        (Some(cert), Some(key)) => Some((
            std::fs::read(cert)
                .with_context(|| format!("reading --tls-cert {}", cert.display()))?,
            std::fs::read(key).with_context(|| format!("reading --tls-key {}", key.display()))?,
        )),
        _ => None,
    };
    let config = ServerConfig {
        max_sessions: cli.max_sessions as usize,
        idle_timeout: Duration::from_secs(cli.idle_timeout),
        token: cli.token,
        tls,
        max_connections: cli.max_connections as usize,
        max_connections_per_peer: cli.max_connections_per_peer.unwrap_or(cli.max_sessions) as usize,
        auth_grace: Duration::from_secs_f64(cli.auth_grace),
        connection_silence: Duration::from_secs_f64(cli.connection_silence),
        shutdown_timeout: Duration::from_secs(cli.shutdown_timeout),
        frame_budget_mib: cli.frame_budget_mib as usize,
        catalogue,
        metrics: cli.metrics,
        // Hidden, for crash tests of clients.
        exit_after_behaviors: std::env::var("SIM_SERVER_EXIT_AFTER_BEHAVIORS")
            .ok()
            .and_then(|v| v.parse().ok()),
        ..Default::default()
    };
    descriptors_for(&config);
    let listener = tokio::net::TcpListener::bind(cli.listen)
        .await
        .with_context(|| format!("listening on {}", cli.listen))?;
    let addr = listener.local_addr()?;
    if !addr.ip().is_loopback() {
        tracing::warn!(%addr, token = config.token.is_some(), tls = config.tls.is_some(),
            "listening beyond loopback: the server is reachable from the network");
    }
    let user_objects = config.catalogue.objects().len() - affordance_world::ObjectKind::ALL.len();
    tracing::info!(%addr, max_sessions = config.max_sessions, idle_timeout_s = cli.idle_timeout, user_objects,
        token = config.token.is_some(), tls = config.tls.is_some(), "sim-server serving");
    serve(listener, config, shutdown_signal()).await?;
    tracing::info!("sim-server stopped");
    Ok(())
}

/// glibc's malloc settings for frames, set by starting the server again
/// with them (glibc reads `GLIBC_TUNABLES` at start only), unless
/// `GLIBC_TUNABLES` is set already (the user's own settings are kept as
/// they are).
///
/// By default glibc raises its mmap threshold to the size of the largest
/// block freed (up to 32 MiB), so after one big frame Step the next frames
/// come from the session threads' heap arenas and stay resident once freed:
/// 544 MB resident after `tests/examples/frame_memory.rs`'s nine 2048²
/// frame Steps, against 159 MB (the two responses still kept) with the
/// threshold fixed at glibc's starting 128 KiB, which keeps each frame in a
/// mapping of its own, given back when it is freed.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn with_malloc_settings() {
    use std::os::unix::process::CommandExt;
    const TUNABLES: &str = "glibc.malloc.mmap_threshold=131072";
    // Our own mark, so that the second start never starts a third, whatever
    // glibc does with GLIBC_TUNABLES (it keeps it, and ignores it, for a
    // binary with file capabilities).
    const STARTED_AGAIN: &str = "SIM_SERVER_MALLOC_SETTINGS";
    if std::env::var_os("GLIBC_TUNABLES").is_some() || std::env::var_os(STARTED_AGAIN).is_some() {
        return;
    }
    let mut args = std::env::args_os();
    let arg0 = args.next().unwrap_or_else(|| "sim-server".into());
    // This very file, even if the path it was started from has changed.
    let e = std::process::Command::new("/proc/self/exe")
        .arg0(arg0)
        .args(args)
        .env("GLIBC_TUNABLES", TUNABLES)
        .env(STARTED_AGAIN, "1")
        .exec();
    // Only reached when the start failed: serve with the defaults.
    eprintln!(
        "warning: could not start again with {TUNABLES} ({e}); frames' memory may stay resident"
    );
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn with_malloc_settings() {}

/// A number of seconds in 0.1..=86400.
fn seconds(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .parse()
        .map_err(|_| format!("{s:?} is not a number of seconds"))?;
    if (0.1..=86_400.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{s} s is outside 0.1..=86400"))
    }
}

/// Raises the soft limit on open files to the hard one, and warns when the
/// connection caps cannot fit under it (each connection is a descriptor;
/// the server itself needs a few dozen).
fn descriptors_for(config: &ServerConfig) {
    let limit = match rlimit::increase_nofile_limit(u64::MAX) {
        Ok(limit) => limit,
        Err(e) => {
            tracing::warn!(error = %e, "could not raise the limit on open files");
            return;
        }
    };
    let need = (config.max_connections + sim_server::connections::HEALTH_RESERVE + 64) as u64;
    if limit < need {
        tracing::warn!(
            open_files = limit,
            need,
            max_connections = config.max_connections,
            "the limit on open files is below what --max-connections needs: lower --max-connections, or raise the hard limit (ulimit -Hn)"
        );
    } else {
        tracing::debug!(open_files = limit, "limit on open files");
    }
}

/// A `--token` as [`affordance_proto::connect::check_token`] accepts it.
fn parse_token(s: &str) -> Result<String, String> {
    affordance_proto::connect::check_token(s, "--token").map(|()| s.to_string())
}

/// Completes on SIGINT or SIGTERM.
async fn shutdown_signal() {
    let interrupt = tokio::signal::ctrl_c();
    #[cfg(unix)]
    {
        let mut term =
            match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
                Ok(s) => s,
                Err(_) => {
                    let _ = interrupt.await;
                    return;
                }
            };
        tokio::select! {
            _ = interrupt => {},
            _ = term.recv() => {},
        }
    }
    #[cfg(not(unix))]
    {
        let _ = interrupt.await;
    }
    tracing::info!("shutting down: finishing in-flight requests");
}

/// The health check's endpoint for `server`, with TLS when it is https://;
/// an error is a mistake in the arguments.
fn health_endpoint(
    server: &str,
    ca_cert: Option<&Path>,
) -> Result<tonic::transport::Endpoint, String> {
    let ca_cert = match ca_cert {
        Some(path) => Some(
            std::fs::read(path)
                .map_err(|e| format!("reading the CA certificate {}: {e}", path.display()))?,
        ),
        None => None,
    };
    affordance_proto::connect::Target {
        url: server.to_string(),
        token: None,
        ca_cert,
        ca_option: "--ca-cert",
    }
    .endpoint()
    .map_err(|e| e.to_string())
}

async fn health(
    server: String,
    endpoint: tonic::transport::Endpoint,
    timeout: Duration,
) -> anyhow::Result<()> {
    use tonic_health::pb::health_check_response::ServingStatus;
    use tonic_health::pb::{HealthCheckRequest, health_client::HealthClient};
    let check = async {
        let tls = |e: &(dyn std::error::Error + 'static)| {
            affordance_proto::connect::tls_failure(e, "--ca-cert")
                .map(|advice| anyhow::anyhow!("TLS with {server} failed: {advice}"))
        };
        let channel = match endpoint.connect().await {
            Ok(c) => c,
            Err(e) => {
                return Err(tls(&e).unwrap_or_else(|| {
                    anyhow::Error::new(e).context(format!("cannot connect to {server}"))
                }));
            }
        };
        let status = HealthClient::new(channel)
            .check(HealthCheckRequest {
                service: String::new(),
            })
            .await
            .map_err(|s| {
                tls(&s).unwrap_or_else(|| anyhow::Error::new(s).context("the health check failed"))
            })?
            .into_inner()
            .status();
        anyhow::ensure!(
            status == ServingStatus::Serving,
            "the server reports {status:?}"
        );
        println!("{server}: SERVING");
        Ok(())
    };
    tokio::time::timeout(timeout, check)
        .await
        .map_err(|_| anyhow::anyhow!("no answer from {server} within {timeout:?}"))?
}
