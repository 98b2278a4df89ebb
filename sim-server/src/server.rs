//! Serving the simulator over gRPC: the service with its token check and
//! request bound, health and reflection (open without a token), optional
//! TLS, idle-session expiry, and bounds on everything a client can hold:
//! connections (caps, TCP and HTTP/2 keepalive, timeouts: see
//! [`crate::connections`]),
//! streams per connection, frame bytes, and a deadline on graceful
//! shutdown. The binary, the tests and embedding clients all serve through
//! [`serve`].

use std::future::Future;
use std::io;
use std::sync::Arc;
use std::time::Duration;

use affordance_proto::v1::simulator_server::SimulatorServer;
use tokio::net::TcpListener;
use tonic::service::interceptor::InterceptedService;
use tonic::transport::{Identity, Server, ServerTlsConfig};
use tonic::{Request, Status};

use affordance_world::Catalogue;

use crate::connections::{Admitted, Conn, Limits, Registry};
use crate::metrics::Metrics;
use crate::service::{DEFAULT_FRAME_BUDGET_MIB, SimulatorService};
use crate::sessions::Sessions;

/// Largest request a client may send (bytes): the largest real request is a
/// few hundred bytes.
pub const MAX_REQUEST_BYTES: usize = 64 * 1024;

/// How a server runs.
#[derive(Clone, Debug)]
pub struct ServerConfig {
    /// Most sessions held at once.
    pub max_sessions: usize,
    /// Sessions idle for longer are closed.
    pub idle_timeout: Duration,
    /// With a token, every simulator rpc needs `authorization: Bearer <token>`.
    pub token: Option<String>,
    /// PEM certificate chain and private key, for TLS.
    pub tls: Option<(Vec<u8>, Vec<u8>)>,
    /// Most client connections open at once (beyond it, see
    /// [`crate::connections`]).
    pub max_connections: usize,
    /// Most client connections open at once from one IP address.
    pub max_connections_per_peer: usize,
    /// With a token, a connection on which no simulator rpc has passed the
    /// token check this long after it opened is closed.
    pub auth_grace: Duration,
    /// A connection that has not begun HTTP/2 (or TLS) this long after it
    /// opened is closed.
    pub handshake_timeout: Duration,
    /// How long graceful shutdown waits for open requests and connections
    /// before it closes them.
    pub shutdown_timeout: Duration,
    /// MiB of frames that requests may hold at once, server-wide.
    pub frame_budget_mib: usize,
    /// A connection from which no byte has come for this long is closed.
    pub connection_silence: Duration,
    /// The objects sessions may hold: the seven, and user objects.
    pub catalogue: Catalogue,
    /// Where to serve Prometheus metrics (`GET /metrics`, HTTP/1), if
    /// anywhere.
    pub metrics: Option<std::net::SocketAddr>,
    /// For tests of clients that survive a server crash: the process exits
    /// at once (code 86, no shutdown) after the Step that brings the
    /// behaviors run (StepSequence's included) to this many.
    pub exit_after_behaviors: Option<u64>,
}

impl Default for ServerConfig {
    fn default() -> Self {
        ServerConfig {
            max_sessions: 64,
            idle_timeout: Duration::from_secs(600),
            token: None,
            tls: None,
            max_connections: DEFAULT_MAX_CONNECTIONS,
            max_connections_per_peer: 64,
            auth_grace: AUTH_GRACE,
            handshake_timeout: HANDSHAKE_TIMEOUT,
            shutdown_timeout: Duration::from_secs(10),
            frame_budget_mib: DEFAULT_FRAME_BUDGET_MIB,
            connection_silence: CONNECTION_SILENCE,
            catalogue: Catalogue::paper(),
            metrics: None,
            exit_after_behaviors: None,
        }
    }
}

/// Default cap on open client connections.
pub const DEFAULT_MAX_CONNECTIONS: usize = 256;

/// Most concurrent streams (calls) on one HTTP/2 connection.
pub const MAX_STREAMS_PER_CONNECTION: u32 = 32;

/// HTTP/2 pings every this long; a client that does not answer one within
/// [`KEEPALIVE_TIMEOUT`] is disconnected.
pub const KEEPALIVE_INTERVAL: Duration = Duration::from_secs(30);

/// See [`KEEPALIVE_INTERVAL`].
pub const KEEPALIVE_TIMEOUT: Duration = Duration::from_secs(20);

/// By default, a connection from which no byte has come for this long is
/// closed: a live client answers the pings of [`KEEPALIVE_INTERVAL`], so
/// only one that never spoke HTTP/2, or went silent, reaches it.
pub const CONNECTION_SILENCE: Duration = Duration::from_secs(75);

/// By default, how long a connection may stay without an authenticated
/// call on a server with a token.
pub const AUTH_GRACE: Duration = Duration::from_secs(5);

/// By default, how long a connection may take to begin HTTP/2 (or TLS).
pub const HANDSHAKE_TIMEOUT: Duration = Duration::from_secs(5);

/// Pause after an accept error that is the server's own (out of file
/// descriptors, memory), instead of retrying at once.
pub const ACCEPT_BACKOFF: Duration = Duration::from_millis(200);

/// Checks every simulator request: its connection's place (one in the
/// reserve is refused), then its bearer token; a request that passes
/// proves its connection.
#[derive(Clone)]
pub struct TokenCheck {
    expected: Option<Arc<str>>,
    metrics: Arc<Metrics>,
    connections: Arc<Registry>,
}

impl TokenCheck {
    fn refusal(&self, request: &Request<()>) -> Option<Status> {
        let expected = self.expected.as_ref()?;
        // The scheme is case-insensitive (RFC 9110 §11.1).
        let header = request
            .metadata()
            .get("authorization")
            .and_then(|v| v.to_str().ok())
            .map(str::trim);
        let Some(header) = header else {
            return Some(Status::unauthenticated(
                "this server needs a token: send `authorization: Bearer <token>` metadata",
            ));
        };
        let (scheme, token) = header.split_once(' ').unwrap_or((header, ""));
        if !scheme.eq_ignore_ascii_case("bearer") {
            // Not echoed: a bare token would land in the client's logs.
            return Some(Status::unauthenticated(
                "the authorization header is not of the Bearer scheme (another scheme, or a bare token): send `authorization: Bearer <token>`",
            ));
        }
        if same_secret(token.trim_start().as_bytes(), expected.as_bytes()) {
            return None;
        }
        Some(Status::unauthenticated(
            "the bearer token is wrong: send the server's --token as `authorization: Bearer <token>`",
        ))
    }
}

impl tonic::service::Interceptor for TokenCheck {
    fn call(&mut self, request: Request<()>) -> Result<Request<()>, Status> {
        let refused = self.refusal(&request);
        let refused = match self
            .connections
            .rpc(request.remote_addr(), refused.is_none())
        {
            Admitted::Reserve(cap) => Some(Status::unavailable(cap.refusal())),
            Admitted::Yes => refused,
        };
        match refused {
            None => Ok(request),
            Some(refused) => {
                // The interceptor does not see which method was asked for.
                self.metrics.failed("", &refused);
                Err(refused)
            }
        }
    }
}

/// Whether `given` is the secret `expected`, in time that depends on the
/// secret's length only: neither the bytes nor the length of a wrong guess
/// show in how long the answer takes.
fn same_secret(given: &[u8], expected: &[u8]) -> bool {
    use subtle::ConstantTimeEq;
    // As many byte comparisons as the secret has bytes, whatever is given.
    let mut same = (given.len() as u64).ct_eq(&(expected.len() as u64));
    for (i, e) in expected.iter().enumerate() {
        same &= given.get(i).copied().unwrap_or(0).ct_eq(e);
    }
    same.into()
}

/// Whether an accept error is the server's own condition (out of file
/// descriptors or memory), which retrying at once cannot cure, rather than
/// one connection's (reset before it was accepted).
fn server_side(e: &io::Error) -> bool {
    !matches!(
        e.kind(),
        io::ErrorKind::ConnectionAborted
            | io::ErrorKind::ConnectionReset
            | io::ErrorKind::ConnectionRefused
            | io::ErrorKind::Interrupted
            | io::ErrorKind::WouldBlock
    )
}

/// Accepts connections into `connections` (by its rules, so clients past
/// a cap are answered at once rather than left waiting) until `stop` fires
/// (then the listening socket closes at once, so that new clients are
/// refused), handing them to `out`.
async fn accept_loop(
    listener: TcpListener,
    connections: Arc<Registry>,
    out: tokio::sync::mpsc::Sender<io::Result<Conn>>,
    stop: Arc<tokio::sync::Notify>,
) {
    let mut warned = false;
    loop {
        let accepted = tokio::select! {
            () = stop.notified() => return,
            a = listener.accept() => a.map(|(tcp, peer)| connections.admit(tcp, peer)),
        };
        match accepted {
            Ok(conn) => {
                warned = false;
                if out.send(Ok(conn)).await.is_err() {
                    return;
                }
            }
            Err(e) if server_side(&e) => {
                if !warned {
                    tracing::warn!(error = %e, backoff_ms = ACCEPT_BACKOFF.as_millis() as u64,
                        "cannot accept connections; waiting before trying again");
                    warned = true;
                }
                tokio::time::sleep(ACCEPT_BACKOFF).await;
            }
            Err(e) => tracing::debug!(error = %e, "a connection failed before it was accepted"),
        }
    }
}

/// Closes sessions idle for longer than `timeout`, for ever.
async fn expire_idle(sessions: Arc<Sessions>, timeout: Duration) {
    let mut tick = tokio::time::interval(
        (timeout / 4).clamp(Duration::from_millis(10), Duration::from_secs(5)),
    );
    loop {
        tick.tick().await;
        let n = sessions.expire(timeout);
        if n > 0 {
            tracing::info!(expired = n, "closed idle sessions");
        }
    }
}

/// Gives kept responses' frames back to `budget` after the retry window,
/// for ever.
async fn release_kept_frames(budget: crate::service::FrameBudget) {
    let window = crate::service::RETRY_WINDOW;
    let mut tick = tokio::time::interval(window / 12);
    loop {
        tick.tick().await;
        let n = budget.release_older_than(window);
        if n > 0 {
            tracing::debug!(released = n, "let go kept responses' frames");
        }
    }
}

/// Reflection over the simulator's and health's descriptors.
fn reflection() -> tonic_reflection::server::Builder<'static> {
    tonic_reflection::server::Builder::configure()
        .register_encoded_file_descriptor_set(affordance_proto::FILE_DESCRIPTOR_SET)
        .register_encoded_file_descriptor_set(tonic_health::pb::FILE_DESCRIPTOR_SET)
}

/// Serves on `listener` until `shutdown` completes, then drains in-flight
/// requests and returns.
pub async fn serve(
    listener: TcpListener,
    config: ServerConfig,
    shutdown: impl Future<Output = ()> + Send,
) -> anyhow::Result<()> {
    if let Some(t) = &config.token {
        affordance_proto::connect::check_token(t, "--token").map_err(anyhow::Error::msg)?;
    }
    let sessions = Arc::new(Sessions::new(config.max_sessions));

    let reaper = tokio::spawn(expire_idle(Arc::clone(&sessions), config.idle_timeout));

    let metrics = Arc::new(Metrics::default());
    let service =
        SimulatorService::with_frame_budget(Arc::clone(&sessions), config.frame_budget_mib)
            .with_catalogue(config.catalogue.clone())
            .with_metrics(Arc::clone(&metrics))
            .with_exit_after(config.exit_after_behaviors);
    let releaser = tokio::spawn(release_kept_frames(service.frame_budget()));
    let metrics_task = match config.metrics {
        Some(addr) => {
            let listener = crate::metrics::bind(addr).await?;
            tracing::info!(addr = %listener.local_addr()?, "metrics at /metrics");
            Some(tokio::spawn(crate::metrics::serve_metrics(
                listener,
                Arc::clone(&metrics),
                Arc::clone(&sessions),
                Arc::new(service.frame_budget()),
            )))
        }
        None => None,
    };
    let simulator = SimulatorServer::new(service).max_decoding_message_size(MAX_REQUEST_BYTES);
    let connections = Registry::new(Limits {
        max: config.max_connections,
        per_peer: config.max_connections_per_peer,
        token: config.token.is_some(),
        auth_grace: config.auth_grace,
        handshake: config.handshake_timeout,
        silence: config.connection_silence,
    });
    let check = TokenCheck {
        expected: config.token.as_deref().map(Arc::from),
        metrics: Arc::clone(&metrics),
        connections: Arc::clone(&connections),
    };
    let (health, health_service) = tonic_health::server::health_reporter();
    health
        .set_serving::<SimulatorServer<SimulatorService>>()
        .await;
    // Both reflection versions: grpcio's Python client still asks v1alpha.
    let reflection_v1 = reflection().build_v1()?;
    let reflection_v1alpha = reflection().build_v1alpha()?;

    let mut builder = Server::builder()
        .max_concurrent_streams(MAX_STREAMS_PER_CONNECTION)
        .http2_keepalive_interval(Some(KEEPALIVE_INTERVAL))
        .http2_keepalive_timeout(Some(KEEPALIVE_TIMEOUT));
    if let Some((cert, key)) = &config.tls {
        builder =
            builder.tls_config(ServerTlsConfig::new().identity(Identity::from_pem(cert, key)))?;
    }
    // Connections come from an accept loop of ours: capped, with nodelay
    // and keepalive (the builder's settings do not reach an own stream).
    let (tx, rx) = tokio::sync::mpsc::channel(1);
    let stop = Arc::new(tokio::sync::Notify::new());
    let acceptor = tokio::spawn(accept_loop(listener, connections, tx, Arc::clone(&stop)));
    let incoming = tokio_stream::wrappers::ReceiverStream::new(rx);
    let (fired_tx, fired_rx) = tokio::sync::oneshot::channel::<()>();
    let signal = async move {
        shutdown.await;
        stop.notify_one();
        let _ = fired_tx.send(());
    };
    let serving = builder
        .add_service(InterceptedService::new(simulator, check))
        .add_service(health_service)
        .add_service(reflection_v1)
        .add_service(reflection_v1alpha)
        .serve_with_incoming_shutdown(incoming, signal);
    // Graceful shutdown waits for open requests and connections, but not
    // for ever: a silent connection would hold it open.
    let grace = config.shutdown_timeout;
    let deadline = async move {
        if fired_rx.await.is_ok() {
            tokio::time::sleep(grace).await;
        } else {
            std::future::pending::<()>().await;
        }
    };
    let result = tokio::select! {
        r = serving => r.map_err(anyhow::Error::from),
        () = deadline => {
            tracing::warn!(after_s = grace.as_secs_f64(),
                "shutdown: requests or connections still open after the deadline; closing them");
            Ok(())
        }
    };
    reaper.abort();
    releaser.abort();
    acceptor.abort();
    if let Some(t) = metrics_task {
        t.abort();
    }
    result
}

/// A server in this process on a free loopback port, on the runtime it was
/// started on: the embedded server of the babbler and of the Python client,
/// and the tests' and benches' server. Stops when dropped.
pub struct Loopback {
    addr: std::net::SocketAddr,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    task: Option<tokio::task::JoinHandle<anyhow::Result<()>>>,
}

impl Loopback {
    /// Binds a free loopback port and serves on it with `config`, on the
    /// current runtime. A server that stops by itself says why on stderr.
    pub async fn start(config: ServerConfig) -> io::Result<Self> {
        let listener = TcpListener::bind((std::net::Ipv4Addr::LOCALHOST, 0)).await?;
        let addr = listener.local_addr()?;
        let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
        let task = tokio::spawn(async move {
            let result = serve(listener, config, async {
                let _ = stopped.await;
            })
            .await;
            if let Err(e) = &result {
                eprintln!("error: the server on {addr} stopped: {e:#}");
            }
            result
        });
        Ok(Loopback {
            addr,
            stop: Some(stop),
            task: Some(task),
        })
    }

    /// [`start`](Self::start) on `runtime`, from outside it (a runtime,
    /// not a handle: on a current-thread runtime only `Runtime::block_on`
    /// drives its I/O and timers).
    pub fn start_on(runtime: &tokio::runtime::Runtime, config: ServerConfig) -> io::Result<Self> {
        runtime.block_on(Self::start(config))
    }

    /// Where it listens.
    pub fn addr(&self) -> std::net::SocketAddr {
        self.addr
    }

    /// Its URL, `http://127.0.0.1:port`.
    pub fn url(&self) -> String {
        format!("http://{}", self.addr)
    }

    /// Stops it: drains in-flight requests (within the configured
    /// shutdown timeout) and returns how serving ended.
    pub async fn shutdown(mut self) -> anyhow::Result<()> {
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(());
        }
        match self.task.take() {
            Some(task) => task.await?,
            None => Ok(()),
        }
    }
}

impl Drop for Loopback {
    fn drop(&mut self) {
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(());
        }
    }
}

/// Logs to stderr for the commands (`sim-server`, `babbler`), filtered by
/// `RUST_LOG` or else `default` (such as `info`), and coloured only on a
/// terminal and when `NO_COLOR` is not set (so a log redirected to a file
/// stays plain).
#[cfg(feature = "cli")]
pub fn init_logs(default: &str) {
    let colour = std::io::IsTerminal::is_terminal(&std::io::stderr())
        && std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty());
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_ansi(colour)
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(default)),
        )
        .init();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_are_compared_whole() {
        assert!(same_secret(b"s3cret", b"s3cret"));
        for wrong in [&b""[..], b"s3cre", b"s3cret!", b"S3cret", b"x3cret"] {
            assert!(!same_secret(wrong, b"s3cret"), "{wrong:?}");
        }
    }
}
