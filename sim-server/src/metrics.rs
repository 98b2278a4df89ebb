//! What an operator of remote studies watches: Prometheus text metrics of
//! the server, served on `GET /metrics` of a separate HTTP/1 listener
//! (`sim-server --metrics ADDR`).
//!
//! | metric | kind | meaning |
//! |---|---|---|
//! | `sim_server_sessions_open` | gauge | sessions (worlds) held now |
//! | `sim_server_behaviors_total` | counter | behaviors run (Step, StepSequence; a retried request's kept answer runs none) |
//! | `sim_server_simulated_seconds_total` | counter | simulated seconds those behaviors and resets took |
//! | `sim_server_rpc_errors_total{method, code}` | counter | failed requests by method and gRPC status code (`method=""` for a refused token) |
//! | `sim_server_step_duration_seconds` | histogram | wall time of a Step, from the request to its answer |
//! | `sim_server_frame_budget_bytes_in_use` | gauge | bytes of the frame budget held (frames drawn, or kept for a retry) |
//! | `sim_server_frame_budget_bytes` | gauge | the whole frame budget |
//!
//! Rates (behaviors and simulated seconds per second) are the counters'
//! `rate()` in PromQL.

use std::convert::Infallible;
use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::AtomicU64;
use std::time::Duration;

use http_body_util::Full;
use hyper::body::Bytes;
use prometheus_client::encoding::EncodeLabelSet;
use prometheus_client::encoding::text::encode;
use prometheus_client::metrics::counter::Counter;
use prometheus_client::metrics::family::Family;
use prometheus_client::metrics::gauge::Gauge;
use prometheus_client::metrics::histogram::{Histogram, exponential_buckets};
use prometheus_client::registry::Registry;
use tokio::net::TcpListener;
use tonic::Status;

use crate::sessions::Sessions;

#[derive(Clone, Debug, Hash, PartialEq, Eq, EncodeLabelSet)]
struct ErrorLabels {
    method: String,
    code: String,
}

/// The server's counters, shared by the service, the token check and the
/// metrics listener.
pub struct Metrics {
    registry: Registry,
    sessions_open: Gauge,
    behaviors: Counter,
    simulated_seconds: Counter<f64, AtomicU64>,
    errors: Family<ErrorLabels, Counter>,
    step_duration: Histogram,
    frames_in_use: Gauge,
    frames_total: Gauge,
}

impl Default for Metrics {
    fn default() -> Self {
        let sessions_open = Gauge::default();
        let behaviors = Counter::default();
        let simulated_seconds = Counter::<f64, AtomicU64>::default();
        let errors = Family::<ErrorLabels, Counter>::default();
        // 1 ms to about 33 s.
        let step_duration = Histogram::new(exponential_buckets(0.001, 2.0, 16));
        let frames_in_use = Gauge::default();
        let frames_total = Gauge::default();
        let mut registry = Registry::with_prefix("sim_server");
        registry.register(
            "sessions_open",
            "Sessions (worlds) held now",
            sessions_open.clone(),
        );
        registry.register(
            "behaviors",
            "Behaviors run (Step and StepSequence)",
            behaviors.clone(),
        );
        registry.register(
            "simulated_seconds",
            "Simulated seconds run by behaviors and resets",
            simulated_seconds.clone(),
        );
        registry.register(
            "rpc_errors",
            "Failed requests by method and gRPC status code",
            errors.clone(),
        );
        registry.register(
            "step_duration_seconds",
            "Wall time of a Step from its request to its answer",
            step_duration.clone(),
        );
        registry.register(
            "frame_budget_bytes_in_use",
            "Bytes of the frame budget held by drawn or kept frames",
            frames_in_use.clone(),
        );
        registry.register(
            "frame_budget_bytes",
            "The server-wide frame budget",
            frames_total.clone(),
        );
        Metrics {
            registry,
            sessions_open,
            behaviors,
            simulated_seconds,
            errors,
            step_duration,
            frames_in_use,
            frames_total,
        }
    }
}

impl Metrics {
    /// `behaviors` behaviors ran, taking `simulated` seconds.
    pub fn ran(&self, behaviors: u64, simulated: f64) {
        self.behaviors.inc_by(behaviors);
        if simulated > 0.0 && simulated.is_finite() {
            self.simulated_seconds.inc_by(simulated);
        }
    }

    /// Behaviors run so far.
    pub fn behaviors_run(&self) -> u64 {
        self.behaviors.get()
    }

    /// Counts `result` under `method` when it failed; passes it on.
    pub fn observe<T>(&self, method: &str, result: Result<T, Status>) -> Result<T, Status> {
        if let Err(status) = &result {
            self.failed(method, status);
        }
        result
    }

    /// Counts one failed request.
    pub fn failed(&self, method: &str, status: &Status) {
        self.errors
            .get_or_create(&ErrorLabels {
                method: method.to_string(),
                code: format!("{:?}", status.code()),
            })
            .inc();
    }

    /// A Step answered after `took`.
    pub fn step_took(&self, took: Duration) {
        self.step_duration.observe(took.as_secs_f64());
    }

    /// The text exposition, with the gauges read now from `sessions` and
    /// `frames`.
    pub fn render(&self, sessions: &Sessions, frames: &dyn FrameUsage) -> String {
        self.sessions_open.set(sessions.len() as i64);
        let (in_use, total) = frames.usage();
        self.frames_in_use.set(in_use as i64);
        self.frames_total.set(total as i64);
        let mut out = String::new();
        // Writing to a String cannot fail.
        let _ = encode(&mut out, &self.registry);
        out
    }
}

/// What the server's frame budget holds, for its gauges.
pub trait FrameUsage: Send + Sync {
    /// Bytes in use (frames drawn, or kept for a retry), and bytes in all.
    fn usage(&self) -> (usize, usize);
}

/// Serves `GET /metrics` on `listener` (anything else: 404) until the task
/// is aborted.
pub(crate) async fn serve_metrics(
    listener: TcpListener,
    metrics: Arc<Metrics>,
    sessions: Arc<Sessions>,
    frames: Arc<dyn FrameUsage>,
) {
    loop {
        let Ok((stream, _)) = listener.accept().await else {
            // Out of descriptors, for example: wait, then accept again.
            tokio::time::sleep(Duration::from_millis(100)).await;
            continue;
        };
        let (metrics, sessions, frames) = (
            Arc::clone(&metrics),
            Arc::clone(&sessions),
            Arc::clone(&frames),
        );
        tokio::spawn(async move {
            let service = hyper::service::service_fn(move |req: hyper::Request<_>| {
                let response =
                    if req.method() == hyper::Method::GET && req.uri().path() == "/metrics" {
                        hyper::Response::builder()
                            .header(
                                hyper::header::CONTENT_TYPE,
                                "application/openmetrics-text; version=1.0.0; charset=utf-8",
                            )
                            .body(Full::new(Bytes::from(
                                metrics.render(&sessions, frames.as_ref()),
                            )))
                    } else {
                        hyper::Response::builder()
                            .status(hyper::StatusCode::NOT_FOUND)
                            .body(Full::new(Bytes::from_static(
                                b"the metrics are at /metrics\n",
                            )))
                    };
                // A response of fixed parts is always well formed.
                let response =
                    response.unwrap_or_else(|_| hyper::Response::new(Full::new(Bytes::new())));
                async move { Ok::<_, Infallible>(response) }
            });
            let io = hyper_util::rt::TokioIo::new(stream);
            let _ = tokio::time::timeout(
                Duration::from_secs(30),
                hyper::server::conn::http1::Builder::new().serve_connection(io, service),
            )
            .await;
        });
    }
}

/// Binds `addr` for the metrics listener.
pub(crate) async fn bind(addr: SocketAddr) -> anyhow::Result<TcpListener> {
    TcpListener::bind(addr)
        .await
        .map_err(|e| anyhow::anyhow!("--metrics {addr}: cannot listen there: {e}"))
}
