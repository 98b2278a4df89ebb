//! `Client`: one connection to a simulation server (or to one embedded in
//! the process), blocking, for Python. Every rpc runs on the client's own
//! current-thread runtime with the GIL released; every Step is judged with
//! the babbler's perception.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use affordance_proto::connect::ConnectError;
use affordance_proto::v1;
use affordance_world::{ACTIONS, Behavior, parse_sequence};
use babbler::client::{Client as Rpc, GrpcEnv, Target, proto_action};
use babbler::perception::{DEFAULT_I2_THRESHOLD, Detect, Judgement, Layout, Perception};
use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray3};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};
use sim_server::server::Loopback;
use tokio::runtime::Runtime;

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

pub(crate) fn observation_parts(
    o: Option<v1::Observation>,
) -> Result<(Vec<f32>, u32, f64), Failure> {
    let o = o.ok_or_else(|| Failure::new(Cause::Other, "the server sent no observation"))?;
    Ok((o.values, o.corner_count, o.sim_time))
}

pub(crate) fn placement(p: Option<(f64, f64, f64)>) -> Result<Option<v1::Placement>, Failure> {
    match p {
        None => Ok(None),
        Some((x, y, yaw)) if x.is_finite() && y.is_finite() && yaw.is_finite() => {
            Ok(Some(v1::Placement { x, y, yaw }))
        }
        Some(p) => Err(Failure::invalid(format!(
            "placement {p:?}: x, y (m) and yaw (rad) must be finite numbers"
        ))),
    }
}

/// The detection rule and the I2 threshold of a client (docs/babbler.md).
pub(crate) fn detection(detect: &str, i2_threshold: f64) -> Result<(Detect, f64), Failure> {
    let rule = detect.parse::<Detect>().map_err(|_| {
        Failure::invalid(format!(
            "detect={detect:?}: choose \"paper\" (the object moved and I1 < ε in a frame that moved at it) or \"follow\" (also I2 < i2_threshold in that frame)"
        ))
    })?;
    let i2_threshold = babbler::perception::check_i2_threshold(i2_threshold)
        .map_err(|e| Failure::invalid(format!("i2_threshold={e}")))?;
    Ok((rule, i2_threshold))
}

/// The behavior to run: a discrete action index or a behavior's text
/// (`"rotate-arm(+12.5)"`, `"b0(+12.5)"`), exactly one of them.
pub(crate) fn chosen_behavior(
    action: Option<i64>,
    behavior: Option<&str>,
) -> Result<Behavior, Failure> {
    match (action, behavior) {
        (Some(i), None) => u32::try_from(i)
            .ok()
            .and_then(|i| Behavior::from_action(i).ok())
            .ok_or_else(|| {
                Failure::invalid(format!(
                    "action {i} is not a discrete action: valid actions are 0..={}",
                    ACTIONS.len() - 1
                ))
            }),
        (None, Some(text)) => {
            let seq = parse_sequence(text).map_err(|e| Failure::invalid(e.to_string()))?;
            match seq.as_slice() {
                [b] => Ok(*b),
                _ => Err(Failure::invalid(format!(
                    "behavior {text:?}: give exactly one behavior, such as \"rotate-arm(+20)\""
                ))),
            }
        }
        _ => Err(Failure::invalid(
            "give exactly one of action= (0..=13) and behavior= (text such as \"rotate-arm(+20)\")",
        )),
    }
}

/// A server's specification (`GetSpec`) as plain Python values.
pub(crate) fn spec_dict<'py>(py: Python<'py>, s: &v1::Spec) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("version", &s.version)?;
    let actions = PyList::empty(py);
    for a in &s.actions {
        let x = PyDict::new(py);
        x.set_item("index", a.index)?;
        x.set_item("text", &a.text)?;
        actions.append(x)?;
    }
    d.set_item("actions", actions)?;
    let behaviors = PyList::empty(py);
    for b in &s.behaviors {
        let x = PyDict::new(py);
        x.set_item("name", &b.name)?;
        x.set_item("short_id", &b.short_id)?;
        x.set_item("unit", &b.unit)?;
        x.set_item("min", b.min)?;
        x.set_item("max", b.max)?;
        x.set_item("summary", &b.summary)?;
        x.set_item("time_limit_steps", b.time_limit_steps)?;
        behaviors.append(x)?;
    }
    d.set_item("behaviors", behaviors)?;
    let objects = PyList::empty(py);
    for o in &s.objects {
        let x = PyDict::new(py);
        x.set_item("name", &o.name)?;
        x.set_item("color", o.color.clone())?;
        x.set_item("corner_count", o.corner_count)?;
        let boxes = PyList::empty(py);
        for b in &o.boxes {
            let bx = PyDict::new(py);
            bx.set_item("size_cm", b.size_cm.clone())?;
            bx.set_item("at_cm", b.at_cm.clone())?;
            boxes.append(bx)?;
        }
        x.set_item("boxes", boxes)?;
        x.set_item("user_defined", o.user_defined)?;
        x.set_item("density", o.density)?;
        x.set_item("friction", o.friction)?;
        x.set_item("material", &o.material)?;
        objects.append(x)?;
    }
    d.set_item("objects", objects)?;
    let layout = PyList::empty(py);
    for b in &s.layout {
        let x = PyDict::new(py);
        x.set_item("name", &b.name)?;
        x.set_item("offset", b.offset)?;
        x.set_item("length", b.length)?;
        x.set_item("unit", &b.unit)?;
        layout.append(x)?;
    }
    d.set_item("layout", layout)?;
    d.set_item("low", PyArray1::from_vec(py, s.low.clone()))?;
    d.set_item("high", PyArray1::from_vec(py, s.high.clone()))?;
    d.set_item("marker_names", s.marker_names.clone())?;
    d.set_item("tactile_names", s.tactile_names.clone())?;
    let frames = PyList::empty(py);
    for f in &s.frames {
        let x = PyDict::new(py);
        x.set_item("name", &f.name)?;
        x.set_item("markers", f.markers.clone())?;
        frames.append(x)?;
    }
    d.set_item("frames", frames)?;
    d.set_item("dt", s.dt)?;
    d.set_item("camera_position", s.camera_position.clone())?;
    d.set_item("default_sample_every", s.default_sample_every)?;
    // The solver the server's worlds run (None from a server that does
    // not publish it).
    let solver = match &s.solver {
        Some(v) => {
            let x = PyDict::new(py);
            x.set_item("engine", &v.engine)?;
            x.set_item("iterations", v.iterations)?;
            x.set_item("stabilization_iterations", v.stabilization_iterations)?;
            x.set_item("contact_frequency_hz", v.contact_frequency_hz)?;
            x.set_item("table_contact_frequency_hz", v.table_contact_frequency_hz)?;
            x.set_item("contact_damping_ratio", v.contact_damping_ratio)?;
            x.set_item("allowed_error_m", v.allowed_error_m)?;
            x.set_item("prediction_distance_m", v.prediction_distance_m)?;
            x.set_item("contact_recycling", v.contact_recycling)?;
            Some(x)
        }
        None => None,
    };
    d.set_item("solver", solver)?;
    // The arm model, the behaviors' motions and the hand's geometry
    // (None from a server that does not publish them).
    let arm = match &s.arm {
        Some(a) => {
            let x = PyDict::new(py);
            x.set_item("model", &a.model)?;
            x.set_item("servo_frequency_rad_s", a.servo_frequency_rad_s)?;
            x.set_item("press_bound_n", a.press_bound_n)?;
            x.set_item("press_filter_s", a.press_filter_s)?;
            x.set_item("table_stiffness_n_per_m", a.table_stiffness_n_per_m)?;
            x.set_item("grip_force_n", a.grip_force_n)?;
            x.set_item("finger_max_force_n", a.finger_max_force_n)?;
            x.set_item("finger_speed_m_s", a.finger_speed_m_s)?;
            x.set_item("settle_steps", a.settle_steps)?;
            x.set_item("settle_tolerance_rad", a.settle_tolerance_rad)?;
            x.set_item("back_off_m", a.back_off_m)?;
            x.set_item("contact_settle_steps", a.contact_settle_steps)?;
            x.set_item("slow_zone_m", a.slow_zone_m)?;
            x.set_item("approach_clearance_m", a.approach_clearance_m)?;
            x.set_item("touch_force_n", a.touch_force_n)?;
            x.set_item("lower_hold_n", a.lower_hold_n)?;
            x.set_item("rest_reach_m", a.rest_reach_m)?;
            Some(x)
        }
        None => None,
    };
    d.set_item("arm", arm)?;
    let profiles = PyList::empty(py);
    for m in &s.motion_profiles {
        let x = PyDict::new(py);
        x.set_item("name", &m.name)?;
        x.set_item("summary", &m.summary)?;
        x.set_item("peak_speed", m.peak_speed)?;
        x.set_item("unit", &m.unit)?;
        x.set_item("shape", &m.shape)?;
        profiles.append(x)?;
    }
    d.set_item("motion_profiles", profiles)?;
    let hand = match &s.hand {
        Some(h) => {
            let x = PyDict::new(py);
            x.set_item("finger_length_m", h.finger_length_m)?;
            x.set_item("finger_thickness_m", h.finger_thickness_m)?;
            x.set_item("finger_width_m", h.finger_width_m)?;
            x.set_item("min_opening_m", h.min_opening_m)?;
            x.set_item("max_opening_m", h.max_opening_m)?;
            x.set_item("start_opening_m", h.start_opening_m)?;
            x.set_item("palm_offset_m", h.palm_offset_m)?;
            x.set_item("grip_offset_m", h.grip_offset_m)?;
            Some(x)
        }
        None => None,
    };
    d.set_item("hand", hand)?;
    let pair = |p: &v1::MaterialPair| -> PyResult<Bound<'py, PyDict>> {
        let x = PyDict::new(py);
        x.set_item("material", &p.material)?;
        x.set_item("surface", &p.surface)?;
        x.set_item("coefficient", p.coefficient)?;
        x.set_item("range", (p.range_low, p.range_high))?;
        x.set_item("source", &p.source)?;
        Ok(x)
    };
    let materials = PyList::empty(py);
    for p in &s.materials {
        materials.append(pair(p)?)?;
    }
    d.set_item("materials", materials)?;
    d.set_item("friction_rule", &s.friction_rule)?;
    d.set_item("max_snapshot_bytes", s.max_snapshot_bytes)?;
    d.set_item("snapshot_format", &s.snapshot_format)?;
    d.set_item(
        "hand_on_table",
        s.hand_on_table.as_ref().map(pair).transpose()?,
    )?;
    Ok(d)
}

/// A Step's answer judged by perception, held without the GIL until it is
/// turned into the dict Python sees ([`Judged::into_dict`]).
pub(crate) struct Judged {
    values: Vec<f32>,
    count: u32,
    time: f64,
    outcome: &'static str,
    out_of_reach: bool,
    steps: u32,
    behavior: String,
    judgement: Judgement,
    true_state: Option<v1::TrueState>,
    /// Rows, their width and the flat samples, when asked for.
    trajectory: Option<(usize, usize, Vec<f32>)>,
}

impl Judged {
    /// Judges Step response `r` of behavior `b`; `width` is the
    /// observation's length.
    pub(crate) fn new(
        r: v1::StepResponse,
        b: Behavior,
        perception: &Perception,
        width: usize,
        include_trajectory: bool,
    ) -> Result<Self, Failure> {
        let (values, count, time) = observation_parts(r.observation)?;
        let judgement = {
            let samples: Vec<&[f32]> = r.trajectory.iter().map(|o| o.values.as_slice()).collect();
            perception.judge(&samples, count as usize)
        };
        let trajectory = if include_trajectory {
            let rows = r.trajectory.len();
            let flat: Vec<f32> = r.trajectory.into_iter().flat_map(|o| o.values).collect();
            if flat.len() != rows * width {
                return Err(Failure::new(
                    Cause::Other,
                    "the server sent a ragged trajectory",
                ));
            }
            Some((rows, width, flat))
        } else {
            None
        };
        Ok(Judged {
            values,
            count,
            time,
            outcome: babbler::client::outcome_of(r.outcome).map_or("unspecified", |o| o.name()),
            out_of_reach: r.object_out_of_reach,
            steps: r.steps,
            behavior: b.to_string(),
            judgement,
            true_state: r.true_state,
            trajectory,
        })
    }

    /// The dict `Client.step` returns.
    pub(crate) fn into_dict<'py>(
        self,
        py: Python<'py>,
        perception: &Perception,
    ) -> PyResult<Bound<'py, PyDict>> {
        let judgement = &self.judgement;
        let d = PyDict::new(py);
        d.set_item("observation", PyArray1::from_vec(py, self.values))?;
        d.set_item("corner_count", self.count)?;
        d.set_item("sim_time", self.time)?;
        d.set_item("outcome", self.outcome)?;
        d.set_item("object_out_of_reach", self.out_of_reach)?;
        d.set_item("steps", self.steps)?;
        d.set_item("behavior", self.behavior)?;
        let inv = PyDict::new(py);
        let i2 = PyDict::new(py);
        let frame_moved = PyDict::new(py);
        for (j, (name, _)) in perception.layout.frames.iter().enumerate() {
            inv.set_item(name, judgement.invariants[j] * 100.0)?;
            i2.set_item(name, judgement.i2[j])?;
            frame_moved.set_item(name, judgement.frame_moved[j])?;
        }
        d.set_item("invariant_cm", inv)?;
        d.set_item("i2", i2)?;
        d.set_item("frame_moved", frame_moved)?;
        d.set_item("moved", judgement.moved)?;
        d.set_item("bound", judgement.bound())?;
        if let Some(t) = &self.true_state {
            let x = PyDict::new(py);
            x.set_item("object_position", t.object_position.clone())?;
            x.set_item("object_rotation", t.object_rotation.clone())?;
            x.set_item("joints", t.joints.clone())?;
            x.set_item("fingers", t.fingers.clone())?;
            x.set_item("grip_point", t.grip_point.clone())?;
            d.set_item("true_state", x)?;
        }
        if let Some((rows, width, flat)) = self.trajectory {
            let array = Array2::from_shape_vec((rows, width), flat)
                .map_err(|e| Failure::new(Cause::Other, format!("a malformed trajectory: {e}")))?;
            d.set_item("trajectory", array.into_pyarray(py))?;
        }
        Ok(d)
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

/// Benchmark aid: runs `actions` through the Rust client (the babbler's
/// `GrpcEnv`) on a session with `object` and `seed`, and returns the wall
/// seconds of each Step. With `address` None it serves as the babbler does
/// with no `--server`: a server on a runtime of its own in this process. The
/// GIL is released throughout.
#[pyfunction]
#[pyo3(signature = (address, object, seed, actions))]
pub fn bench_rust_steps(
    py: Python<'_>,
    address: Option<String>,
    object: String,
    seed: u64,
    actions: Vec<u32>,
) -> PyResult<Vec<f64>> {
    let behaviors = actions
        .iter()
        .map(|&i| Behavior::from_action(i).map_err(|e| Failure::invalid(e.to_string())))
        .collect::<Result<Vec<_>, _>>()?;
    let result: Result<Vec<f64>, Failure> = py.detach(|| {
        let server_rt = tokio::runtime::Runtime::new()
            .map_err(|e| Failure::new(Cause::Other, format!("cannot start a runtime: {e}")))?;
        let (url, _server) = match address {
            Some(a) => (a, None),
            None => {
                let (url, server) = embedded_server(&server_rt, Default::default())?;
                (url, Some(server))
            }
        };
        let conn = Target {
            url,
            token: None,
            ca_cert: None,
            ca_option: "ca_cert",
        };
        let mut env = GrpcEnv::new(&conn, &object, seed, 0, Box::new(|_| {}))
            .map_err(|e| Failure::new(Cause::Connection, e.to_string()))?;
        let mut times = Vec::with_capacity(behaviors.len());
        for b in behaviors {
            let t = Instant::now();
            env.step_raw(b)
                .map_err(|e| Failure::new(Cause::Other, e.to_string()))?;
            times.push(t.elapsed().as_secs_f64());
        }
        env.close();
        Ok(times)
    });
    Ok(result?)
}

/// Runs `f` on a babbler environment: a session of `object` from `seed` on
/// the server at `address`, or on one embedded in this process (offering
/// the objects files `objects`), with perception by `detect` and the
/// layout's frame names. The GIL is released throughout.
#[allow(clippy::too_many_arguments)]
fn on_session<T: Send>(
    py: Python<'_>,
    address: Option<String>,
    token: Option<String>,
    ca_cert: Option<Vec<u8>>,
    objects: Option<Vec<std::path::PathBuf>>,
    object: &str,
    seed: u64,
    (detect, i2_threshold): (Detect, f64),
    f: impl FnOnce(&mut GrpcEnv, &Perception, &[String]) -> Result<T, Failure> + Send,
) -> Result<T, Failure> {
    if address.is_none() && (token.is_some() || ca_cert.is_some()) {
        return Err(Failure::invalid(
            "token and ca_cert are for a remote server: give its address too",
        ));
    }
    if address.is_some() && objects.as_ref().is_some_and(|o| !o.is_empty()) {
        return Err(Failure::invalid(
            "objects is for the embedded server: load the file on the server at address (sim-server --objects FILE)",
        ));
    }
    py.detach(|| {
        let server_rt = tokio::runtime::Runtime::new()
            .map_err(|e| Failure::new(Cause::Other, format!("cannot start a runtime: {e}")))?;
        let (url, _server) = match address {
            Some(a) => (a, None),
            None => {
                let catalogue = affordance_world::load_objects_files(&objects.unwrap_or_default())
                    .map_err(|e| Failure::invalid(e.to_string()))?;
                let (url, server) = embedded_server(&server_rt, catalogue)?;
                (url, Some(server))
            }
        };
        let conn = Target {
            url,
            token,
            ca_cert,
            ca_option: "ca_cert",
        };
        let spec = babbler::client::fetch_spec(&conn)
            .map_err(|e| Failure::new(Cause::Connection, e.to_string()))?;
        let layout = Layout::from_spec(&spec).map_err(|e| Failure::new(Cause::Other, e))?;
        let frames: Vec<String> = layout.frames.iter().map(|(n, _)| n.clone()).collect();
        let perception = Perception {
            detect,
            i2_threshold,
            ..Perception::new(layout)
        };
        let mut env =
            GrpcEnv::new(&conn, object, seed, 0, Box::new(|_| {})).map_err(env_failure)?;
        let out = f(&mut env, &perception, &frames);
        env.close();
        out
    })
}

fn env_failure(e: babbler::learner::EnvError) -> Failure {
    use babbler::learner::EnvError;
    match e {
        EnvError::InvalidArgument(m) => Failure::invalid(m),
        EnvError::Unauthenticated(m) => Failure::new(Cause::Authentication, m),
        EnvError::Certificate(m) => Failure::new(Cause::Certificate, m),
        EnvError::Unavailable(m) => Failure::new(Cause::Connection, m),
        e => Failure::new(Cause::Other, e.to_string()),
    }
}

/// Scores an agent's recording (JSON, `babbler::benchmark::Recording`) by
/// the benchmark's protocol with `evaluation_seed`, on the server at
/// `address` or on one embedded in this process; returns the score as JSON.
/// The replays are judged by the recording's detection rule and I2
/// threshold.
#[pyfunction]
#[pyo3(signature = (recording, evaluation_seed, address = None, token = None, ca_cert = None, objects = None))]
#[allow(clippy::too_many_arguments)]
pub fn score_recording(
    py: Python<'_>,
    recording: &str,
    evaluation_seed: u64,
    address: Option<String>,
    token: Option<String>,
    ca_cert: Option<Vec<u8>>,
    objects: Option<Vec<std::path::PathBuf>>,
) -> PyResult<String> {
    use babbler::benchmark::{Protocol, Recording, ScoreError, score};
    let rec: Recording = serde_json::from_str(recording)
        .map_err(|e| Failure::invalid(format!("recording: not a benchmark recording: {e}")))?;
    let rule = detection(&rec.detect, rec.i2_threshold)
        .map_err(|f| Failure::invalid(format!("recording: {}", f.message)))?;
    let object = rec.object.clone();
    let json = on_session(
        py,
        address,
        token,
        ca_cert,
        objects,
        &object,
        evaluation_seed,
        rule,
        |env, perception, frames| {
            let s = score(
                env,
                perception,
                frames,
                &rec,
                &Protocol::new(evaluation_seed),
            )
            .map_err(|e| match e {
                ScoreError::Invalid(m) => Failure::invalid(format!("recording: {m}")),
                ScoreError::Env(e) => env_failure(e),
            })?;
            serde_json::to_string(&s).map_err(|e| Failure::new(Cause::Other, e.to_string()))
        },
    )?;
    Ok(json)
}

/// Runs the babbler on `object` with `seed`, `strategy` and a budget of
/// `budget_sim_seconds`, and returns what it ran as a benchmark recording
/// (JSON), so that it is scored as any agent is.
#[pyfunction]
#[pyo3(signature = (object, seed, budget_sim_seconds = 1800.0, strategy = "random", detect = "paper", i2_threshold = DEFAULT_I2_THRESHOLD, address = None, token = None, ca_cert = None, objects = None))]
#[allow(clippy::too_many_arguments)]
pub fn record_babbler(
    py: Python<'_>,
    object: String,
    seed: u64,
    budget_sim_seconds: f64,
    strategy: &str,
    detect: &str,
    i2_threshold: f64,
    address: Option<String>,
    token: Option<String>,
    ca_cert: Option<Vec<u8>>,
    objects: Option<Vec<std::path::PathBuf>>,
) -> PyResult<String> {
    let strategy: babbler::learner::Strategy = strategy
        .parse()
        .map_err(|e: String| Failure::invalid(format!("strategy={e}")))?;
    if !(budget_sim_seconds.is_finite() && budget_sim_seconds > 0.0) {
        return Err(Failure::invalid(format!(
            "budget_sim_seconds={budget_sim_seconds}: give a positive number of simulated seconds"
        ))
        .into());
    }
    let rule = detection(detect, i2_threshold)?;
    let config = babbler::learner::LearnerConfig {
        seed,
        budget: budget_sim_seconds,
        max_len: babbler::benchmark::DEFAULT_MAX_LEN,
        retests: babbler::benchmark::DEFAULT_RETESTS,
        excursion: babbler::learner::DEFAULT_EXCURSION,
        strategy,
        parameters: Default::default(),
    };
    let json = on_session(
        py,
        address,
        token,
        ca_cert,
        objects,
        &object,
        seed,
        rule,
        |env, perception, frames| {
            let r = babbler::benchmark::record_babbler(env, perception, frames, &object, config)
                .map_err(env_failure)?;
            serde_json::to_string(&r).map_err(|e| Failure::new(Cause::Other, e.to_string()))
        },
    )?;
    Ok(json)
}

/// The Wilson 95 % interval of `k` successes in `n` trials (the babbler's
/// findings use the same), `(0, 1)` for no trials.
#[pyfunction]
pub fn wilson_interval(k: usize, n: usize) -> PyResult<(f64, f64)> {
    if k > n {
        return Err(
            Failure::invalid(format!("wilson_interval: {k} successes in {n} trials")).into(),
        );
    }
    let [lo, hi] = babbler::findings::wilson_interval(k, n);
    Ok((lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;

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
