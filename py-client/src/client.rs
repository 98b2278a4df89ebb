//! `Client`: one connection to a simulation server (or to one embedded in
//! the process), blocking, for Python. Every rpc runs on the client's own
//! current-thread runtime with the GIL released; every Step is judged with
//! the babbler's perception.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Duration;

use affordance_proto::connect::ConnectError;
use affordance_proto::v1;
use babbler::client::{Client as Rpc, Target, proto_action};
use babbler::perception::{DEFAULT_I2_THRESHOLD, Layout, Perception};
use numpy::ndarray::Array3;
use numpy::{IntoPyArray, PyArray1, PyArray3};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use sim_server::server::Loopback;
use tokio::runtime::Runtime;

pub(crate) use crate::convert::*;
use crate::errors::{Cause, Failure};

pub(crate) fn runtime() -> Result<Runtime, Failure> {
    // Current-thread: the channel (and an embedded server) run on the thread
    // that waits for the answer, which is several times faster than handing
    // each call to worker threads. Created per client, never before a fork.
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| Failure::new(Cause::Other, format!("cannot start a runtime: {e}")))
}

/// Starts a server on a free loopback port of `rt`. Only this process
/// talks to it, and a notebook may sit idle for hours (the runtime, and so
/// the client's answers to pings, with it): its sessions never expire and
/// its connection is never closed for silence.
pub(crate) fn embedded_server(
    rt: &Runtime,
    catalogue: affordance_world::Catalogue,
) -> Result<(String, Loopback), Failure> {
    let config = sim_server::server::ServerConfig {
        idle_timeout: Duration::MAX,
        connection_silence: Duration::MAX,
        catalogue,
        ..Default::default()
    };
    let server = Loopback::start_on(rt, config).map_err(|e| {
        Failure::new(
            Cause::Connection,
            format!("cannot start the embedded server on a loopback port: {e}"),
        )
    })?;
    Ok((server.url(), server))
}

/// Longest wait for one rpc: far beyond the longest behavior (12 simulated
/// seconds, well under a second of wall time), so only a hung server or
/// network reaches it.
pub(crate) const CALL_TIMEOUT: Duration = Duration::from_secs(300);

/// Waits before the retries of a call whose server is down or restarting,
/// or whose connection was cut (a retry carries the same request id, so
/// nothing runs twice).
pub(crate) const RETRY_WAITS: [Duration; 4] = [
    Duration::from_millis(200),
    Duration::from_millis(400),
    Duration::from_millis(800),
    Duration::from_millis(1600),
];

/// Runs rpc `f` on `rpc`, tried again (the same request) while the server
/// is down, restarting or cut off, a few times over about 3 s.
pub(crate) async fn with_retries<T, F, Fut>(
    rpc: Rpc,
    f: F,
) -> Result<tonic::Response<T>, tonic::Status>
where
    F: Fn(Rpc) -> Fut,
    Fut: Future<Output = Result<tonic::Response<T>, tonic::Status>>,
{
    let mut waits = RETRY_WAITS.iter();
    loop {
        match f(rpc.clone()).await {
            Err(s) if babbler::client::transient(&s) => match waits.next() {
                Some(&w) => tokio::time::sleep(w).await,
                None => return Err(s),
            },
            r => return r,
        }
    }
}

/// A connection to a server (or to one started embedded on `rt`) and its
/// specification.
pub(crate) struct Connection {
    pub url: String,
    pub server: Option<Loopback>,
    pub embedded: bool,
    pub rpc: Rpc,
    pub spec: v1::Spec,
}

impl Connection {
    /// Connects to `address`, or starts a server embedded on `rt` (offering
    /// the objects files `objects`) when it is None, and reads its spec.
    pub(crate) fn open(
        py: Python<'_>,
        rt: &Runtime,
        address: Option<String>,
        token: Option<String>,
        ca_cert: Option<Vec<u8>>,
        objects: Vec<std::path::PathBuf>,
    ) -> Result<Self, Failure> {
        let (url, stop, embedded) = match address {
            Some(a) => {
                affordance_proto::connect::parse_server_url(&a)
                    .map_err(|e| Failure::invalid(format!("address: {e}")))?;
                if !objects.is_empty() {
                    return Err(Failure::invalid(
                        "objects is for the embedded server: load the file on the server at address (sim-server --objects FILE)",
                    ));
                }
                (a, None, false)
            }
            None => {
                if ca_cert.is_some() || token.is_some() {
                    return Err(Failure::invalid(
                        "token and ca_cert are for a remote server: give its address too",
                    ));
                }
                // Each object is placed and settled once: without the GIL.
                let catalogue = py
                    .detach(|| affordance_world::load_objects_files(&objects))
                    .map_err(|e| Failure::invalid(e.to_string()))?;
                let (url, server) = embedded_server(rt, catalogue)?;
                (url, Some(server), true)
            }
        };
        let conn = Target {
            url: url.clone(),
            token,
            ca_cert,
            ca_option: "ca_cert",
        };
        let rpc = {
            let _inside = rt.enter();
            // A setting that cannot be used (the URL, the token, a CA
            // certificate that does not parse) is the caller's argument.
            conn.client("token").map_err(|e| match e {
                ConnectError::InvalidArgument(m) => Failure::invalid(m),
                ConnectError::Certificate(m) => Failure::invalid(format!("ca_cert: {m}")),
            })?
        };
        let spec = {
            let mut c = rpc.clone();
            py.detach(|| {
                rt.block_on(async {
                    tokio::time::timeout(Duration::from_secs(10), c.get_spec(v1::GetSpecRequest {}))
                        .await
                })
            })
            .map_err(|_| {
                Failure::new(
                    Cause::Connection,
                    format!(
                        "GetSpec: no answer from {url} within 10 s; is sim-server running there?"
                    ),
                )
            })?
            .map_err(|s| Failure::from_status("GetSpec", &url, &s))?
            .into_inner()
        };
        Ok(Connection {
            url,
            server: stop,
            embedded,
            rpc,
            spec,
        })
    }
}

/// Stops the embedded server in `server`, if there is one and this is the
/// process that started it, waiting up to 5 s on `rt` (the runtime it runs
/// on: its tasks run only while a current-thread runtime is driven).
pub(crate) fn stop_embedded(
    py: Python<'_>,
    rt: &Runtime,
    server: &Mutex<Option<Loopback>>,
    pid: u32,
) {
    let server = server.lock().ok().and_then(|mut s| s.take());
    if let Some(server) = server
        && std::process::id() == pid
    {
        py.detach(|| {
            rt.block_on(async {
                tokio::time::timeout(Duration::from_secs(5), server.shutdown()).await
            })
        })
        .ok();
    }
}

/// A blocking client of one simulation server.
///
/// Field order matters for drop: the channel goes before the server it talks
/// to, and both before the runtime they run on.
#[pyclass(frozen, module = "binding_affordances._core")]
pub struct Client {
    rpc: Rpc,
    server: Mutex<Option<Loopback>>,
    closed: AtomicBool,
    /// The process that made the client: its runtime, channel and server
    /// threads do not exist in a child forked from it.
    pid: u32,
    url: String,
    embedded: bool,
    spec: v1::Spec,
    perception: Perception,
    rt: Runtime,
    /// The last Step's request id: each Step gets the next one, so that a
    /// retry of it by the same id runs nothing twice.
    steps: AtomicU64,
}

impl Client {
    /// Runs rpc `what`, tried again (the same request) while the server
    /// is down, restarting or cut off, a few times over about 3 s.
    fn call<T, F, Fut>(&self, py: Python<'_>, what: &str, f: F) -> Result<T, Failure>
    where
        T: Send,
        F: Fn(Rpc) -> Fut + Send + Sync,
        Fut: Future<Output = Result<tonic::Response<T>, tonic::Status>> + Send,
    {
        if self.closed.load(Ordering::Acquire) {
            return Err(Failure::invalid(format!(
                "{what}: the client is closed; make a new one"
            )));
        }
        if std::process::id() != self.pid {
            return Err(Failure::new(
                Cause::Other,
                format!(
                    "{what}: this client was made in process {} and cannot be used in a process forked from it; make the env in the worker (gymnasium's vector envs do)",
                    self.pid
                ),
            ));
        }
        let attempts = with_retries(self.rpc.clone(), f);
        // The timer is made inside the runtime: it needs its context.
        match py.detach(|| {
            self.rt
                .block_on(async move { tokio::time::timeout(CALL_TIMEOUT, attempts).await })
        }) {
            Ok(r) => r
                .map(tonic::Response::into_inner)
                .map_err(|s| Failure::from_status(what, &self.url, &s)),
            Err(_) => Err(Failure::new(
                Cause::Connection,
                format!(
                    "{what}: no answer from {} within {} s",
                    self.url,
                    CALL_TIMEOUT.as_secs()
                ),
            )),
        }
    }
}

#[pymethods]
impl Client {
    /// Connects to the server at `address`, or starts one embedded in this
    /// process when `address` is None, and reads its specification. Every
    /// Step is judged by the detection rule `detect` (`"paper"` or
    /// `"follow"`) with `i2_threshold` for the rule `follow`. An embedded
    /// server also offers the user objects of the objects files `objects`.
    #[new]
    #[pyo3(signature = (
        address = None,
        token = None,
        ca_cert = None,
        detect = "paper",
        i2_threshold = DEFAULT_I2_THRESHOLD,
        objects = None,
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        address: Option<String>,
        token: Option<String>,
        ca_cert: Option<Vec<u8>>,
        detect: &str,
        i2_threshold: f64,
        objects: Option<Vec<std::path::PathBuf>>,
    ) -> PyResult<Self> {
        let (detect, i2_threshold) = detection(detect, i2_threshold)?;
        let rt = runtime()?;
        let Connection {
            url,
            server: stop,
            embedded,
            rpc,
            spec,
        } = Connection::open(
            py,
            &rt,
            address,
            token,
            ca_cert,
            objects.unwrap_or_default(),
        )?;
        let layout = Layout::from_spec(&spec).map_err(|e| Failure::new(Cause::Other, e))?;
        let perception = Perception {
            detect,
            i2_threshold,
            ..Perception::new(layout)
        };
        Ok(Client {
            rpc,
            server: Mutex::new(stop),
            closed: AtomicBool::new(false),
            pid: std::process::id(),
            url,
            embedded,
            spec,
            perception,
            rt,
            // From a random start: clients that share a session (by its
            // id) do not number their requests alike.
            steps: AtomicU64::new(
                babbler::client::creation_id()
                    .map_err(|e| Failure::new(Cause::Other, e.to_string()))?
                    >> 1,
            ),
        })
    }

    /// The server's URL (for an embedded server, its loopback address).
    #[getter]
    fn address(&self) -> &str {
        &self.url
    }

    /// Whether the server runs inside this process.
    #[getter]
    fn embedded(&self) -> bool {
        self.embedded
    }

    /// The detection rule every Step is judged by: `"paper"` or `"follow"`.
    #[getter]
    fn detect(&self) -> &'static str {
        self.perception.detect.name()
    }

    /// Γ2 = 1 when I2 is below this (the rule `follow`).
    #[getter]
    fn i2_threshold(&self) -> f64 {
        self.perception.i2_threshold
    }

    /// The server's specification (`GetSpec`) as plain Python values.
    fn spec<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        spec_dict(py, &self.spec)
    }

    /// Opens a session (a world with `object`); returns
    /// `(session_id, observation, corner_count, sim_time)`.
    #[pyo3(signature = (object, seed = 0, sample_every = 0, placement = None))]
    fn create_session<'py>(
        &self,
        py: Python<'py>,
        object: String,
        seed: u64,
        sample_every: u32,
        placement: Option<(f64, f64, f64)>,
    ) -> PyResult<(String, Bound<'py, PyArray1<f32>>, u32, f64)> {
        let req = v1::CreateSessionRequest {
            object,
            seed,
            sample_every,
            placement: self::placement(placement)?,
            // A retry after a lost response gets the same session.
            request_id: babbler::client::creation_id()
                .map_err(|e| Failure::new(Cause::Other, e.to_string()))?,
        };
        let r = self.call(py, "CreateSession", |mut c| {
            let req = req.clone();
            async move { c.create_session(req).await }
        })?;
        let (values, count, time) = observation_parts(r.observation)?;
        Ok((r.session_id, PyArray1::from_vec(py, values), count, time))
    }

    /// Places the object again (a new world state, the robot at its start);
    /// returns `(observation, corner_count, sim_time)`.
    #[pyo3(signature = (session_id, seed = None, object = None, placement = None))]
    fn reset<'py>(
        &self,
        py: Python<'py>,
        session_id: String,
        seed: Option<u64>,
        object: Option<String>,
        placement: Option<(f64, f64, f64)>,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, u32, f64)> {
        let req = v1::ResetRequest {
            session_id,
            seed,
            object: object.unwrap_or_default(),
            placement: self::placement(placement)?,
            // Numbered with the Steps: a retry places nothing twice.
            request_id: self.steps.fetch_add(1, Ordering::Relaxed) + 1,
        };
        let r = self.call(py, "Reset", |mut c| {
            let req = req.clone();
            async move { c.reset(req).await }
        })?;
        let (values, count, time) = observation_parts(r.observation)?;
        Ok((PyArray1::from_vec(py, values), count, time))
    }

    /// The session's whole world as bytes (docs/protocol.md's Snapshot): give it
    /// to `restore` on a session of the same object to go on from here.
    fn snapshot<'py>(&self, py: Python<'py>, session_id: String) -> PyResult<Bound<'py, PyBytes>> {
        let req = v1::SnapshotRequest { session_id };
        let r = self.call(py, "Snapshot", |mut c| {
            let req = req.clone();
            async move { c.snapshot(req).await }
        })?;
        Ok(PyBytes::new(py, &r.state))
    }

    /// Makes the session's world the one `state` was taken of (Restore);
    /// returns its observation, corner count and sim time, as `reset` does.
    fn restore<'py>(
        &self,
        py: Python<'py>,
        session_id: String,
        state: &[u8],
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, u32, f64)> {
        let req = v1::RestoreRequest {
            session_id,
            state: state.to_vec(),
        };
        let r = self.call(py, "Restore", |mut c| {
            let req = req.clone();
            async move { c.restore(req).await }
        })?;
        let (values, count, time) = observation_parts(r.observation)?;
        Ok((PyArray1::from_vec(py, values), count, time))
    }

    /// Runs one behavior, a discrete `action` or a `behavior` given as text,
    /// and judges it. Returns a dict: observation, corner_count, sim_time,
    /// outcome, object_out_of_reach, steps, behavior (canonical text),
    /// invariant_cm (I1 per frame, cm), i2 (per frame, None where
    /// undefined), frame_moved (per frame), moved, bound (by the client's
    /// detection rule), true_state, and trajectory (samples × 149) when
    /// asked for.
    #[pyo3(signature = (session_id, action = None, behavior = None, include_trajectory = false))]
    fn step<'py>(
        &self,
        py: Python<'py>,
        session_id: String,
        action: Option<i64>,
        behavior: Option<&str>,
        include_trajectory: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let b = chosen_behavior(action, behavior)?;
        let req = v1::StepRequest {
            session_id,
            action: Some(proto_action(b)),
            // Perception needs the samples, whether or not Python sees them.
            include_trajectory: true,
            frames: None,
            request_id: self.steps.fetch_add(1, Ordering::Relaxed) + 1,
        };
        let r = self.call(py, "Step", |mut c| {
            let req = req.clone();
            async move { c.step(req).await }
        })?;
        let judged = Judged::new(
            r,
            b,
            &self.perception,
            self.spec.low.len(),
            include_trajectory,
        )?;
        judged.into_dict(py, &self.perception)
    }

    /// Draws the session's world now from `camera` (`"overhead"` or
    /// `"oblique"`): an `height × width × 3` uint8 array.
    #[pyo3(signature = (session_id, camera = "overhead", width = 320, height = 240))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        session_id: String,
        camera: &str,
        width: u32,
        height: u32,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let req = v1::RenderRequest {
            session_id,
            settings: Some(v1::RenderSettings {
                camera: camera.to_string(),
                width,
                height,
                format: v1::ImageFormat::Rgb as i32,
            }),
        };
        let r = self.call(py, "Render", |mut c| {
            let req = req.clone();
            async move { c.render(req).await }
        })?;
        let image = r
            .image
            .ok_or_else(|| Failure::new(Cause::Other, "Render: the server sent no image"))?;
        let array = Array3::from_shape_vec(
            (image.height as usize, image.width as usize, 3),
            image.data.to_vec(),
        )
        .map_err(|e| Failure::new(Cause::Other, format!("Render: a malformed image: {e}")))?;
        Ok(array.into_pyarray(py))
    }

    /// Closes a session (its world is freed).
    fn close_session(&self, py: Python<'_>, session_id: String) -> PyResult<()> {
        let req = v1::CloseSessionRequest { session_id };
        self.call(py, "CloseSession", |mut c| {
            let req = req.clone();
            async move { c.close_session(req).await }
        })?;
        Ok(())
    }

    /// Stops an embedded server (its sessions end). Calls after this fail.
    fn close(&self, py: Python<'_>) {
        self.closed.store(true, Ordering::Release);
        stop_embedded(py, &self.rt, &self.server, self.pid);
    }

    fn __repr__(&self) -> String {
        format!(
            "Client(address={:?}, embedded={}, detect={:?}, i2_threshold={})",
            self.url,
            self.embedded,
            self.perception.detect.name(),
            self.perception.i2_threshold
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use babbler::perception::Detect;

    #[test]
    fn behaviors_are_chosen_by_index_or_text() {
        assert_eq!(
            chosen_behavior(Some(8), None).unwrap().to_string(),
            "touch-object(0)"
        );
        assert_eq!(
            chosen_behavior(None, Some("b0(+12.5)"))
                .unwrap()
                .to_string(),
            "rotate-arm(+12.5)"
        );
        for (a, b) in [
            (Some(14), None),
            (Some(-1), None),
            (None, None),
            (Some(1), Some("h0")),
            (None, Some("h0 b7")),
            (None, Some("rotate-arm(+400)")),
            (None, Some("wave")),
        ] {
            let f = chosen_behavior(a, b).unwrap_err();
            assert_eq!(f.cause, Cause::InvalidArgument, "{a:?} {b:?}");
        }
    }

    #[test]
    fn detection_rules_and_thresholds_are_checked() {
        assert_eq!(detection("paper", 0.5).unwrap(), (Detect::Paper, 0.5));
        assert_eq!(detection("follow", 0.25).unwrap(), (Detect::Follow, 0.25));
        let f = detection("Follow", 0.5).unwrap_err();
        assert_eq!(f.cause, Cause::InvalidArgument);
        assert!(
            f.message.contains("detect=")
                && f.message.contains("\"paper\"")
                && f.message.contains("\"follow\""),
            "{}",
            f.message
        );
        for bad in [0.0, -0.1, f64::NAN, f64::INFINITY] {
            let f = detection("paper", bad).unwrap_err();
            assert_eq!(f.cause, Cause::InvalidArgument, "{bad}");
            assert!(f.message.contains("i2_threshold="), "{}", f.message);
        }
    }

    #[test]
    fn placements_must_be_finite() {
        assert!(placement(Some((0.3, 0.0, 1.0))).unwrap().is_some());
        assert!(placement(Some((f64::NAN, 0.0, 1.0))).is_err());
        assert!(placement(None).unwrap().is_none());
    }
}
