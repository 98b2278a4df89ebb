//! `VectorClient`: the native half of `binding_affordances.VectorEnv`. N
//! sessions on one or more servers, their Steps sent at once and answered
//! as each finishes: every request runs as a task on the client's own
//! runtime (one worker thread, so answers arrive while Python holds the
//! GIL), each session's behavior runs on its server's world thread, and
//! Python waits for answers with the GIL released. Lock-step stepping is a
//! `send` of every env followed by a `recv` of as many.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, mpsc};
use std::time::Duration;

use affordance_proto::v1;
use babbler::client::{Client as Rpc, proto_action};
use babbler::perception::{DEFAULT_I2_THRESHOLD, Layout, Perception};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use sim_server::server::Loopback;
use tokio::runtime::Runtime;

use crate::client::{
    CALL_TIMEOUT, Connection, Judged, chosen_behavior, detection, observation_parts, placement,
    spec_dict, stop_embedded, with_retries,
};
use crate::errors::{Cause, Failure};

/// What one env's Step came to: its env index and the judged answer.
type Done = (usize, Result<Judged, Failure>);

/// A client of N sessions, stepped concurrently.
///
/// Field order matters for drop: the channels go before the servers they
/// talk to, and both before the runtime they run on.
#[pyclass(frozen, module = "binding_affordances._core")]
pub struct VectorClient {
    /// One channel per server; env `i` is on `rpcs[i % rpcs.len()]`.
    rpcs: Vec<Rpc>,
    urls: Vec<String>,
    server: Mutex<Option<Loopback>>,
    closed: AtomicBool,
    pid: u32,
    embedded: bool,
    spec: v1::Spec,
    perception: Arc<Perception>,
    /// Answers of sent Steps, as they finish.
    done_tx: mpsc::Sender<Done>,
    done_rx: Mutex<mpsc::Receiver<Done>>,
    /// Answers received but not yet handed out (a wait that timed out
    /// keeps those that came).
    held: Mutex<VecDeque<Done>>,
    /// Steps sent and not yet handed out.
    pending: AtomicUsize,
    /// Which envs have a Step in flight.
    busy: Mutex<Vec<bool>>,
    requests: AtomicU64,
    rt: Runtime,
}

impl VectorClient {
    fn check_usable(&self, what: &str) -> Result<(), Failure> {
        if self.closed.load(Ordering::Acquire) {
            return Err(Failure::invalid(format!(
                "{what}: the vector client is closed; make a new one"
            )));
        }
        if std::process::id() != self.pid {
            return Err(Failure::new(
                Cause::Other,
                format!(
                    "{what}: this client was made in process {} and cannot be used in a process forked from it",
                    self.pid
                ),
            ));
        }
        Ok(())
    }

    fn rpc(&self, env: usize) -> (Rpc, &str) {
        let i = env % self.rpcs.len();
        (self.rpcs[i].clone(), &self.urls[i])
    }

    fn next_request(&self) -> u64 {
        self.requests.fetch_add(1, Ordering::Relaxed) + 1
    }

    /// One call each: `what` on env `env_ids[k]` with `requests[k]`, made
    /// by `f` (with retries, as [`call`]); the jobs, to be run by [`all`].
    fn calls<Req, T, F, Fut>(
        &self,
        env_ids: &[usize],
        requests: Vec<Req>,
        what: &'static str,
        f: F,
    ) -> Vec<impl Future<Output = Result<T, Failure>> + Send + 'static>
    where
        Req: Clone + Send + Sync + 'static,
        T: Send + 'static,
        F: Fn(Rpc, Req) -> Fut + Copy + Send + Sync + 'static,
        Fut: Future<Output = Result<tonic::Response<T>, tonic::Status>> + Send,
    {
        env_ids
            .iter()
            .zip(requests)
            .map(|(&env, req)| {
                let (rpc, url) = self.rpc(env);
                let url = url.to_string();
                async move { call(rpc, what, &url, |c| f(c, req.clone())).await }
            })
            .collect()
    }
}

/// Runs `f` on `rpc` with retries, under [`CALL_TIMEOUT`], naming `what`
/// and `url` in a failure.
async fn call<T, F, Fut>(rpc: Rpc, what: &str, url: &str, f: F) -> Result<T, Failure>
where
    F: Fn(Rpc) -> Fut,
    Fut: Future<Output = Result<tonic::Response<T>, tonic::Status>>,
{
    match tokio::time::timeout(CALL_TIMEOUT, with_retries(rpc, f)).await {
        Ok(r) => r
            .map(tonic::Response::into_inner)
            .map_err(|s| Failure::from_status(what, url, &s)),
        Err(_) => Err(Failure::new(
            Cause::Connection,
            format!(
                "{what}: no answer from {url} within {} s",
                CALL_TIMEOUT.as_secs()
            ),
        )),
    }
}

/// One env's reset: its session (a new one when it had none or the server
/// lost it), the observation, the corner count and the session's time.
type ResetDone = (String, Vec<f32>, u32, f64);

#[pymethods]
impl VectorClient {
    /// Connects to the servers at `addresses` (envs are spread over them in
    /// turn), or starts one embedded in this process when `addresses` is
    /// None. Every Step is judged by the rule `detect` with `i2_threshold`.
    #[new]
    #[pyo3(signature = (
        addresses = None,
        token = None,
        ca_cert = None,
        detect = "paper",
        i2_threshold = DEFAULT_I2_THRESHOLD,
        objects = None,
    ))]
    fn new(
        py: Python<'_>,
        addresses: Option<Vec<String>>,
        token: Option<String>,
        ca_cert: Option<Vec<u8>>,
        detect: &str,
        i2_threshold: f64,
        objects: Option<Vec<std::path::PathBuf>>,
    ) -> PyResult<Self> {
        let (detect, i2_threshold) = detection(detect, i2_threshold)?;
        // One worker thread: the requests' tasks go on while Python holds
        // the GIL; the physics runs on the servers' world threads.
        let rt = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .thread_name("binding-affordances-vector")
            .enable_all()
            .build()
            .map_err(|e| Failure::new(Cause::Other, format!("cannot start a runtime: {e}")))?;
        let objects = objects.unwrap_or_default();
        let targets: Vec<Option<String>> = match addresses {
            None => vec![None],
            Some(a) if a.is_empty() => {
                return Err(Failure::invalid(
                    "address=[]: give at least one server address, or None for an embedded server",
                )
                .into());
            }
            Some(a) => a.into_iter().map(Some).collect(),
        };
        let mut connections = Vec::with_capacity(targets.len());
        for t in targets {
            connections.push(Connection::open(
                py,
                &rt,
                t,
                token.clone(),
                ca_cert.clone(),
                objects.clone(),
            )?);
        }
        let spec = connections[0].spec.clone();
        for c in &connections[1..] {
            if c.spec.layout != spec.layout || c.spec.actions != spec.actions {
                return Err(Failure::invalid(format!(
                    "address: the servers at {} and {} publish different observation layouts or actions; a vector env needs servers of one version",
                    connections[0].url, c.url
                ))
                .into());
            }
        }
        let layout = Layout::from_spec(&spec).map_err(|e| Failure::new(Cause::Other, e))?;
        let perception = Perception {
            detect,
            i2_threshold,
            ..Perception::new(layout)
        };
        let embedded = connections[0].embedded;
        let server = connections.iter_mut().find_map(|c| c.server.take());
        let (done_tx, done_rx) = mpsc::channel();
        Ok(VectorClient {
            urls: connections.iter().map(|c| c.url.clone()).collect(),
            rpcs: connections.into_iter().map(|c| c.rpc).collect(),
            server: Mutex::new(server),
            closed: AtomicBool::new(false),
            pid: std::process::id(),
            embedded,
            spec,
            perception: Arc::new(perception),
            done_tx,
            done_rx: Mutex::new(done_rx),
            held: Mutex::new(VecDeque::new()),
            pending: AtomicUsize::new(0),
            busy: Mutex::new(Vec::new()),
            requests: AtomicU64::new(
                babbler::client::creation_id()
                    .map_err(|e| Failure::new(Cause::Other, e.to_string()))?
                    >> 1,
            ),
            rt,
        })
    }

    /// The servers' URLs (for an embedded server, its loopback address).
    #[getter]
    fn addresses(&self) -> Vec<String> {
        self.urls.clone()
    }

    /// Whether the server runs inside this process.
    #[getter]
    fn embedded(&self) -> bool {
        self.embedded
    }

    /// The (first) server's specification, as `Client.spec()` gives it.
    fn spec<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        spec_dict(py, &self.spec)
    }

    /// Resets env `env_ids[k]` to a world with `objects[k]` from
    /// `seeds[k]` (and `placements[k]` when given), concurrently. An env
    /// whose `sessions[k]` is None, or whose server lost it, gets a new
    /// session with `sample_every`. Returns per env `(session_id,
    /// observation, corner_count, sim_time)`, or, for an env whose reset
    /// failed, the exception it raised (naming the env): the others' are
    /// kept.
    #[pyo3(signature = (env_ids, sessions, seeds, objects, placements, sample_every = 0))]
    #[allow(clippy::too_many_arguments, clippy::type_complexity)]
    fn reset<'py>(
        &self,
        py: Python<'py>,
        env_ids: Vec<usize>,
        sessions: Vec<Option<String>>,
        seeds: Vec<u64>,
        objects: Vec<String>,
        placements: Vec<Option<(f64, f64, f64)>>,
        sample_every: u32,
    ) -> PyResult<Vec<Bound<'py, PyAny>>> {
        self.check_usable("Reset")?;
        let n = env_ids.len();
        if [sessions.len(), seeds.len(), objects.len(), placements.len()] != [n; 4] {
            return Err(Failure::invalid(
                "reset: env_ids, sessions, seeds, objects and placements must be as long",
            )
            .into());
        }
        self.check_idle(&env_ids, "reset")?;
        let mut jobs = Vec::with_capacity(n);
        for k in 0..n {
            let (rpc, url) = self.rpc(env_ids[k]);
            let url = url.to_string();
            let placement = placement(placements[k])?;
            let session = sessions[k].clone();
            let (seed, object) = (seeds[k], objects[k].clone());
            let request_id = self.next_request();
            let creation_id = babbler::client::creation_id()
                .map_err(|e| Failure::new(Cause::Other, e.to_string()))?;
            jobs.push(async move {
                if let Some(sid) = session {
                    let req = v1::ResetRequest {
                        session_id: sid.clone(),
                        seed: Some(seed),
                        object: object.clone(),
                        placement,
                        request_id,
                    };
                    match call(rpc.clone(), "Reset", &url, |mut c| {
                        let req = req.clone();
                        async move { c.reset(req).await }
                    })
                    .await
                    {
                        Ok(r) => {
                            let (v, count, t) = observation_parts(r.observation)?;
                            return Ok((sid, v, count, t));
                        }
                        // The server lost the session (it restarted, or
                        // expired it): a new one replays the same world.
                        Err(f) if f.cause == Cause::SessionNotFound => {}
                        Err(f) => return Err(f),
                    }
                }
                let req = v1::CreateSessionRequest {
                    object,
                    seed,
                    sample_every,
                    placement,
                    request_id: creation_id,
                };
                let r = call(rpc, "CreateSession", &url, |mut c| {
                    let req = req.clone();
                    async move { c.create_session(req).await }
                })
                .await?;
                let (v, count, t) = observation_parts(r.observation)?;
                Ok::<ResetDone, Failure>((r.session_id, v, count, t))
            });
        }
        let results: Vec<Result<ResetDone, Failure>> = py.detach(|| self.rt.block_on(all(jobs)));
        let mut out = Vec::with_capacity(n);
        for (k, r) in results.into_iter().enumerate() {
            out.push(match r {
                Ok((sid, v, count, t)) => (sid, PyArray1::from_vec(py, v), count, t)
                    .into_pyobject(py)?
                    .into_any(),
                Err(f) => env_exception(py, f, env_ids[k]),
            });
        }
        Ok(out)
    }

    /// Sends a Step to each env `env_ids[k]` (session `sessions[k]`): the
    /// discrete action `actions[k]`, or, where `behaviors` is given, the
    /// behavior text `behaviors[k]`. Every one is checked before any is
    /// sent; an env with a Step in flight is refused. Answers come from
    /// [`VectorClient::recv`].
    #[pyo3(signature = (env_ids, sessions, actions = None, behaviors = None, include_trajectory = false))]
    fn send(
        &self,
        env_ids: Vec<usize>,
        sessions: Vec<String>,
        actions: Option<Vec<i64>>,
        behaviors: Option<Vec<String>>,
        include_trajectory: bool,
    ) -> PyResult<()> {
        self.check_usable("Step")?;
        let n = env_ids.len();
        let chosen = match (&actions, &behaviors) {
            (Some(a), None) if a.len() == n => a
                .iter()
                .map(|&i| chosen_behavior(Some(i), None))
                .collect::<Result<Vec<_>, _>>(),
            (None, Some(b)) if b.len() == n => b
                .iter()
                .map(|t| chosen_behavior(None, Some(t)))
                .collect::<Result<Vec<_>, _>>(),
            _ => Err(Failure::invalid(
                "send: give actions= or behaviors=, one per env id",
            )),
        }?;
        if sessions.len() != n {
            return Err(Failure::invalid("send: give one session per env id").into());
        }
        {
            let mut busy = self.busy.lock().map_err(|_| poisoned())?;
            let most = env_ids.iter().copied().max().map_or(0, |m| m + 1);
            if busy.len() < most {
                busy.resize(most, false);
            }
            let mut seen = vec![false; busy.len()];
            for &e in &env_ids {
                if busy[e] || seen[e] {
                    return Err(Failure::invalid(format!(
                        "send: env {e} has a step in flight; recv() its answer first"
                    ))
                    .into());
                }
                seen[e] = true;
            }
            for &e in &env_ids {
                busy[e] = true;
            }
        }
        let width = self.spec.low.len();
        for k in 0..n {
            let env = env_ids[k];
            let b = chosen[k];
            let (rpc, url) = self.rpc(env);
            let url = url.to_string();
            let req = v1::StepRequest {
                session_id: sessions[k].clone(),
                action: Some(proto_action(b)),
                include_trajectory: true,
                frames: None,
                request_id: self.next_request(),
            };
            let tx = self.done_tx.clone();
            let perception = Arc::clone(&self.perception);
            self.pending.fetch_add(1, Ordering::AcqRel);
            self.rt.spawn(async move {
                let r = call(rpc, "Step", &url, |mut c| {
                    let req = req.clone();
                    async move { c.step(req).await }
                })
                .await
                .and_then(|r| Judged::new(r, b, &perception, width, include_trajectory));
                // The receiver lives as long as the client.
                tx.send((env, r)).ok();
            });
        }
        Ok(())
    }

    /// Waits (without the GIL) until at least `min_envs` sent Steps have
    /// answered (0: does not wait), then takes every answer ready: a list
    /// of `(env_id, result)`, each result the dict `Client.step` returns, or,
    /// for a Step that failed, the exception it raised (naming the env).
    /// Nothing is lost: a wait that times out keeps every answer for the
    /// next call.
    #[pyo3(signature = (min_envs = 1))]
    fn recv<'py>(
        &self,
        py: Python<'py>,
        min_envs: usize,
    ) -> PyResult<Vec<(usize, Bound<'py, PyAny>)>> {
        self.check_usable("Step")?;
        let in_flight = self.pending.load(Ordering::Acquire);
        if min_envs > in_flight {
            return Err(Failure::invalid(format!(
                "recv(min_envs={min_envs}): {in_flight} steps are in flight; ask for at most that"
            ))
            .into());
        }
        let got: Vec<Done> = py.detach(|| -> Result<Vec<Done>, Failure> {
            let rx = self.done_rx.lock().map_err(|_| poisoned())?;
            let mut held = self.held.lock().map_err(|_| poisoned())?;
            while held.len() < min_envs {
                match rx.recv_timeout(CALL_TIMEOUT + Duration::from_secs(10)) {
                    Ok(d) => held.push_back(d),
                    // What arrived stays held for the next call.
                    Err(_) => {
                        return Err(Failure::new(
                            Cause::Connection,
                            "recv: no answer from the servers in time",
                        ));
                    }
                }
            }
            held.extend(rx.try_iter());
            Ok(held.drain(..).collect())
        })?;
        self.pending.fetch_sub(got.len(), Ordering::AcqRel);
        {
            let mut busy = self.busy.lock().map_err(|_| poisoned())?;
            for (e, _) in &got {
                busy[*e] = false;
            }
        }
        got.into_iter()
            .map(|(env, r)| {
                let value = match r {
                    Ok(j) => j.into_dict(py, &self.perception)?.into_any(),
                    Err(f) => env_exception(py, f, env),
                };
                Ok((env, value))
            })
            .collect()
    }

    /// How many sent Steps have not been received.
    #[getter]
    fn in_flight(&self) -> usize {
        self.pending.load(Ordering::Acquire)
    }

    /// Each env's world state (Snapshot), taken concurrently: per env the
    /// bytes, or the exception its Snapshot raised (naming the env).
    fn snapshot<'py>(
        &self,
        py: Python<'py>,
        env_ids: Vec<usize>,
        sessions: Vec<String>,
    ) -> PyResult<Vec<Bound<'py, PyAny>>> {
        self.check_usable("Snapshot")?;
        if sessions.len() != env_ids.len() {
            return Err(Failure::invalid("snapshot: give one session per env id").into());
        }
        self.check_idle(&env_ids, "snapshot")?;
        let requests = sessions
            .into_iter()
            .map(|session_id| v1::SnapshotRequest { session_id })
            .collect();
        let jobs = self.calls(&env_ids, requests, "Snapshot", |mut c, r| async move {
            c.snapshot(r).await
        });
        let results = py.detach(|| self.rt.block_on(all(jobs)));
        results
            .into_iter()
            .zip(&env_ids)
            .map(|(r, &env)| match r {
                Ok(r) => Ok(PyBytes::new(py, &r.state).into_any()),
                Err(f) => Ok(env_exception(py, f, env)),
            })
            .collect()
    }

    /// Restores env `env_ids[k]`'s world from `states[k]` (Restore),
    /// concurrently: per env `(observation, corner_count, sim_time)`, or the
    /// exception its Restore raised (naming the env).
    fn restore<'py>(
        &self,
        py: Python<'py>,
        env_ids: Vec<usize>,
        sessions: Vec<String>,
        states: Vec<Vec<u8>>,
    ) -> PyResult<Vec<Bound<'py, PyAny>>> {
        self.check_usable("Restore")?;
        if sessions.len() != env_ids.len() || states.len() != env_ids.len() {
            return Err(
                Failure::invalid("restore: give one session and one state per env id").into(),
            );
        }
        self.check_idle(&env_ids, "restore")?;
        let requests = sessions
            .into_iter()
            .zip(states)
            .map(|(session_id, state)| v1::RestoreRequest { session_id, state })
            .collect();
        let jobs = self.calls(&env_ids, requests, "Restore", |mut c, r| async move {
            c.restore(r).await
        });
        let results = py.detach(|| self.rt.block_on(all(jobs)));
        let mut out = Vec::with_capacity(results.len());
        for (r, &env) in results.into_iter().zip(&env_ids) {
            out.push(match r.and_then(|r| observation_parts(r.observation)) {
                Ok((v, count, t)) => (PyArray1::from_vec(py, v), count, t)
                    .into_pyobject(py)?
                    .into_any(),
                Err(f) => env_exception(py, f, env),
            });
        }
        Ok(out)
    }

    /// Closes sessions (their worlds are freed); failures are ignored.
    fn close_sessions(&self, py: Python<'_>, env_ids: Vec<usize>, sessions: Vec<String>) {
        if self.check_usable("CloseSession").is_err() {
            return;
        }
        let requests = sessions
            .into_iter()
            .map(|session_id| v1::CloseSessionRequest { session_id })
            .collect();
        let jobs = self.calls(&env_ids, requests, "CloseSession", |mut c, r| async move {
            c.close_session(r).await
        });
        py.detach(|| {
            self.rt
                .block_on(async { tokio::time::timeout(Duration::from_secs(10), all(jobs)).await })
        })
        .ok();
    }

    /// Stops an embedded server (its sessions end). Calls after this fail.
    fn close(&self, py: Python<'_>) {
        self.closed.store(true, Ordering::Release);
        stop_embedded(py, &self.rt, &self.server, self.pid);
    }

    fn __repr__(&self) -> String {
        format!(
            "VectorClient(addresses={:?}, embedded={}, detect={:?}, i2_threshold={})",
            self.urls,
            self.embedded,
            self.perception.detect.name(),
            self.perception.i2_threshold
        )
    }
}

impl VectorClient {
    fn check_idle(&self, env_ids: &[usize], what: &str) -> Result<(), Failure> {
        let busy = self.busy.lock().map_err(|_| poisoned())?;
        match env_ids
            .iter()
            .find(|&&e| busy.get(e).copied().unwrap_or(false))
        {
            Some(e) => Err(Failure::invalid(format!(
                "{what}: env {e} has a step in flight; recv() its answer first"
            ))),
            None => Ok(()),
        }
    }
}

/// Runs `jobs` as tasks of the current runtime, concurrently; their
/// outputs in order.
async fn all<T, F>(jobs: Vec<F>) -> Vec<T>
where
    F: Future<Output = T> + Send + 'static,
    T: Send + 'static,
{
    let handles: Vec<_> = jobs.into_iter().map(tokio::spawn).collect();
    let mut out = Vec::with_capacity(handles.len());
    for h in handles {
        match h.await {
            Ok(v) => out.push(v),
            Err(e) => std::panic::resume_unwind(e.into_panic()),
        }
    }
    out
}

/// The exception env `env`'s failure raises, as a value in a per-env list.
fn env_exception(py: Python<'_>, f: Failure, env: usize) -> Bound<'_, PyAny> {
    PyErr::from(f.for_env(env))
        .into_value(py)
        .into_bound(py)
        .into_any()
}

fn poisoned() -> Failure {
    Failure::new(
        Cause::Other,
        "the vector client's state is poisoned by an earlier panic",
    )
}
