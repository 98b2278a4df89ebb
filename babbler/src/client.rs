//! A blocking client of one `sim-server` session, as the learner's [`Env`]:
//! owns a current-thread tokio runtime and the tonic client, sends the token,
//! trusts a CA for TLS, and retries with backoff only while the server is
//! down or restarting — with the same request id, so that nothing runs
//! twice — recreating the session when the server came back without it.
//! A refused certificate, a failed handshake or a wrong token fail at once,
//! each as its own [`EnvError`].

use std::time::Duration;

use affordance_proto::connect::{ConnectError, Failing};
use affordance_proto::v1::{self, step_request::Action};
use affordance_world::Behavior;
use tonic::Status;

use crate::learner::{Env, EnvError, StepData};

pub use affordance_proto::connect::{Client, Target};

impl From<ConnectError> for EnvError {
    fn from(e: ConnectError) -> Self {
        match e {
            ConnectError::InvalidArgument(m) => EnvError::InvalidArgument(m),
            ConnectError::Certificate(m) => EnvError::Certificate(m),
        }
    }
}

/// Whether a failed call may succeed when tried again with the same
/// request id: the server is down or restarting, the connection was cut,
/// or the session is still busy with the call's first try. Not a refused
/// certificate or a failed handshake, which fail the same way every time.
pub fn transient(s: &Status) -> bool {
    Failing::of(s, "--ca-cert").retryable()
}

/// Runs `call` until it succeeds, fails for good, or the retries run out.
/// Backoff doubles from 0.25 s to 8 s, about a minute in all; `notify`
/// says so on screen.
pub async fn with_retry<T, F, Fut>(
    what: &str,
    url: &str,
    notify: &dyn Fn(&str),
    mut call: F,
) -> Result<T, Status>
where
    F: FnMut() -> Fut,
    Fut: std::future::Future<Output = Result<T, Status>>,
{
    let mut wait = Duration::from_millis(250);
    let mut attempt = 0;
    loop {
        match call().await {
            Ok(v) => return Ok(v),
            Err(s) if transient(&s) && attempt < 10 => {
                attempt += 1;
                notify(&format!(
                    "{what}: server {url} unavailable ({}); retry {attempt}/10 in {:.1} s",
                    s.message(),
                    wait.as_secs_f64()
                ));
                tokio::time::sleep(wait).await;
                wait = (wait * 2).min(Duration::from_secs(8));
            }
            Err(s) => return Err(s),
        }
    }
}

pub use affordance_proto::convert::outcome_of;

/// A behavior as a Step's action: its discrete index when it is one of the
/// 14, else the kind and parameter.
pub fn proto_action(b: Behavior) -> Action {
    Action::from(b)
}

/// The error of rpc `what` that failed with `s`, by its cause.
pub fn env_error(what: &str, url: &str, s: Status) -> EnvError {
    let m = format!("{what} on {url}: {} ({:?})", s.message(), s.code());
    match Failing::of(&s, "--ca-cert") {
        Failing::Certificate(advice) => EnvError::Certificate(format!("{what} on {url}: {advice}")),
        Failing::SessionGone => EnvError::SessionLost(m),
        Failing::Unreachable | Failing::SessionBusy => EnvError::Unavailable(format!(
            "{m}; is sim-server running there? (tried again for about a minute)"
        )),
        Failing::TimedOut => EnvError::Unavailable(format!(
            "{m}: no answer within the call's deadline; is the server overloaded or hung?"
        )),
        Failing::Unauthenticated => EnvError::Unauthenticated(format!(
            "{m}: give the server's token with --token (or BABBLER_TOKEN)"
        )),
        Failing::InvalidArgument => EnvError::InvalidArgument(m),
        Failing::Exhausted | Failing::Precondition | Failing::Other => EnvError::Other(m),
    }
}

/// A CreateSession request id: 64 bits from the operating system's random
/// source, so that no other client can claim the session by it.
pub fn creation_id() -> Result<u64, EnvError> {
    let mut b = [0u8; 8];
    getrandom::fill(&mut b)
        .map_err(|e| EnvError::Other(format!("the operating system's random source: {e}")))?;
    Ok(u64::from_le_bytes(b).max(1))
}

/// One session on a server, as the learner's environment.
pub struct GrpcEnv {
    rt: tokio::runtime::Runtime,
    client: Client,
    url: String,
    object: String,
    seed: u64,
    sample_every: u32,
    session: String,
    /// Simulated time of sessions this env had before the current one.
    offset: f64,
    last: f64,
    notify: Box<dyn Fn(&str) + Send>,
    /// The last Step's or Reset's request id.
    requests: u64,
    /// The first observation of the first session, and its corner count.
    first: (Vec<f32>, usize),
    /// The world's state after the last placement (Snapshot), and the
    /// behaviors run since: what rebuilds the world, bit for bit, in a new
    /// session when the server loses this one. None from a server that
    /// cannot snapshot (then a lost session starts over from h0).
    checkpoint: Option<Vec<u8>>,
    since: Vec<Behavior>,
    /// Sessions lost and rebuilt from the checkpoint.
    pub recovered: u64,
}

/// A lost session rebuilt: the operation that found it lost runs again.
enum Lost {
    Rebuilt,
    Not(EnvError),
}

/// A current-thread runtime and a client of `conn` whose channel's
/// connection tasks run on it.
fn runtime_and_client(conn: &Target) -> Result<(tokio::runtime::Runtime, Client), EnvError> {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| EnvError::Other(format!("cannot start a runtime: {e}")))?;
    let client = {
        let _inside = rt.enter();
        conn.client("--token")?
    };
    Ok((rt, client))
}

/// The specification of the server at `conn` (retried while it is down or
/// restarting, as every call is).
pub fn fetch_spec(conn: &Target) -> Result<v1::Spec, EnvError> {
    let (rt, client) = runtime_and_client(conn)?;
    let quiet = |_: &str| {};
    rt.block_on(with_retry("GetSpec", &conn.url, &quiet, || {
        let mut c = client.clone();
        async move { c.get_spec(v1::GetSpecRequest {}).await }
    }))
    .map(|r| r.into_inner())
    .map_err(|s| env_error("GetSpec", &conn.url, s))
}

impl GrpcEnv {
    /// Creates a session for `object` on the server.
    pub fn new(
        conn: &Target,
        object: &str,
        seed: u64,
        sample_every: u32,
        notify: Box<dyn Fn(&str) + Send>,
    ) -> Result<Self, EnvError> {
        let (rt, client) = runtime_and_client(conn)?;
        let mut env = GrpcEnv {
            rt,
            client,
            url: conn.url.clone(),
            object: object.to_string(),
            seed,
            sample_every,
            session: String::new(),
            offset: 0.0,
            last: 0.0,
            notify,
            requests: 0,
            first: (Vec::new(), 0),
            checkpoint: None,
            since: Vec::new(),
            recovered: 0,
        };
        env.open()?;
        env.take_checkpoint();
        Ok(env)
    }

    /// Opens a session; a retry after a lost response gets the same one.
    fn open(&mut self) -> Result<(), EnvError> {
        let req = v1::CreateSessionRequest {
            object: self.object.clone(),
            seed: self.seed,
            sample_every: self.sample_every,
            placement: None,
            request_id: creation_id()?,
        };
        let client = self.client.clone();
        let r = self
            .rt
            .block_on(with_retry(
                "CreateSession",
                &self.url,
                &*self.notify,
                || {
                    let mut c = client.clone();
                    let req = req.clone();
                    async move { c.create_session(req).await }
                },
            ))
            .map_err(|s| env_error("CreateSession", &self.url, s))?
            .into_inner();
        self.offset += self.last;
        if self.first.0.is_empty()
            && let Some(o) = &r.observation
        {
            self.first = (o.values.clone(), o.corner_count as usize);
        }
        self.last = r.observation.map(|o| o.sim_time).unwrap_or(0.0);
        self.session = r.session_id;
        Ok(())
    }

    /// The first observation of the first session (the object as placed)
    /// and its corner count.
    pub fn first_observation(&self) -> (&[f32], usize) {
        (&self.first.0, self.first.1)
    }

    /// The server's specification.
    pub fn spec(&mut self) -> Result<v1::Spec, EnvError> {
        let client = self.client.clone();
        self.rt
            .block_on(with_retry("GetSpec", &self.url, &*self.notify, || {
                let mut c = client.clone();
                async move { c.get_spec(v1::GetSpecRequest {}).await }
            }))
            .map(|r| r.into_inner())
            .map_err(|s| env_error("GetSpec", &self.url, s))
    }

    /// Runs one behavior and returns the whole response.
    pub fn step_raw(&mut self, b: Behavior) -> Result<v1::StepResponse, EnvError> {
        self.step_with_frames(b, None)
    }

    /// Runs one behavior, with frames drawn during it when `frames` asks,
    /// and returns the whole response. A session the server lost is rebuilt
    /// from the checkpoint and the behavior run there; only without a
    /// checkpoint is it [`EnvError::SessionLost`], with a new session open
    /// (the caller starts over from h0).
    pub fn step_with_frames(
        &mut self,
        b: Behavior,
        frames: Option<v1::FrameRequest>,
    ) -> Result<v1::StepResponse, EnvError> {
        loop {
            // Numbered, so that a retry after a lost response (a deadline, a
            // cut connection) returns that response instead of running the
            // behavior again.
            self.requests += 1;
            let req = v1::StepRequest {
                session_id: self.session.clone(),
                action: Some(proto_action(b)),
                include_trajectory: true,
                frames: frames.clone(),
                request_id: self.requests,
            };
            let client = self.client.clone();
            let result = self
                .rt
                .block_on(with_retry("Step", &self.url, &*self.notify, || {
                    let mut c = client.clone();
                    let req = req.clone();
                    async move { c.step(req).await }
                }));
            match result {
                Ok(r) => {
                    let r = r.into_inner();
                    if let Some(o) = &r.observation {
                        self.last = o.sim_time;
                    }
                    self.since.push(b);
                    return Ok(r);
                }
                Err(s) => match self.lost_or(env_error("Step", &self.url, s))? {
                    Lost::Rebuilt => continue,
                    Lost::Not(e) => return Err(e),
                },
            }
        }
    }

    /// Takes the world's state as the checkpoint a lost session is rebuilt
    /// from (none when the server cannot give it).
    fn take_checkpoint(&mut self) {
        let req = v1::SnapshotRequest {
            session_id: self.session.clone(),
        };
        let client = self.client.clone();
        let got = self
            .rt
            .block_on(with_retry("Snapshot", &self.url, &*self.notify, || {
                let mut c = client.clone();
                let req = req.clone();
                async move { c.snapshot(req).await }
            }));
        self.checkpoint = got.ok().map(|r| r.into_inner().state);
        self.since.clear();
    }

    /// Rebuilds the lost world in a new session: the checkpoint restored,
    /// then the behaviors since replayed. The clock goes on from the lost
    /// session's.
    fn rebuild(&mut self) -> Result<bool, EnvError> {
        let Some(state) = self.checkpoint.clone() else {
            return Ok(false);
        };
        let (offset, last) = (self.offset, self.last);
        self.open()?;
        self.offset = offset;
        let req = v1::RestoreRequest {
            session_id: self.session.clone(),
            state,
        };
        let client = self.client.clone();
        let restored = self
            .rt
            .block_on(with_retry("Restore", &self.url, &*self.notify, || {
                let mut c = client.clone();
                let req = req.clone();
                async move { c.restore(req).await }
            }))
            .map_err(|s| env_error("Restore", &self.url, s))?
            .into_inner();
        self.last = restored.observation.map(|o| o.sim_time).unwrap_or(last);
        for chunk in self.since.clone().chunks(64) {
            let req = v1::StepSequenceRequest {
                session_id: self.session.clone(),
                actions: chunk
                    .iter()
                    .map(|&b| v1::SequenceAction {
                        action: Some(v1::sequence_action::Action::Behavior(v1::Behavior {
                            kind: affordance_proto::convert::kind_number(b.kind),
                            parameter: b.parameter,
                        })),
                    })
                    .collect(),
                include_trajectory: false,
                request_id: 0,
            };
            let client = self.client.clone();
            let r = self
                .rt
                .block_on(with_retry("StepSequence", &self.url, &*self.notify, || {
                    let mut c = client.clone();
                    let req = req.clone();
                    async move { c.step_sequence(req).await }
                }))
                .map_err(|s| env_error("StepSequence", &self.url, s))?
                .into_inner();
            if let Some(o) = r.steps.last().and_then(|s| s.observation.as_ref()) {
                self.last = o.sim_time;
            }
        }
        self.recovered += 1;
        Ok(true)
    }

    /// What to do about `e`. A lost session (the server came back without
    /// ours: restarted, or it expired) is rebuilt from the checkpoint when
    /// there is one ([`Lost::Rebuilt`]: run the operation again); else a
    /// new session is opened and `e` returned, the world new, so the caller
    /// starts over from h0.
    fn lost_or(&mut self, e: EnvError) -> Result<Lost, EnvError> {
        if let EnvError::SessionLost(why) = &e {
            if self.checkpoint.is_some() {
                (self.notify)(&format!(
                    "{why}; rebuilding the world in a new session from its checkpoint"
                ));
                if self.rebuild()? {
                    return Ok(Lost::Rebuilt);
                }
            }
            (self.notify)(&format!("{why}; opening a new session"));
            self.open()?;
            self.take_checkpoint();
        }
        Ok(Lost::Not(e))
    }

    /// Draws the session's world as it is now.
    pub fn render(&mut self, settings: v1::RenderSettings) -> Result<v1::Image, EnvError> {
        let req = v1::RenderRequest {
            session_id: self.session.clone(),
            settings: Some(settings),
        };
        let mut c = self.client.clone();
        self.rt
            .block_on(c.render(req))
            .map_err(|s| env_error("Render", &self.url, s))?
            .into_inner()
            .image
            .ok_or_else(|| EnvError::Other("Render: the server sent no image".into()))
    }

    /// Closes the session (dropping the env does the same).
    pub fn close(self) {}
}

impl Drop for GrpcEnv {
    /// Closes the session, so that an env that goes away early (an error,
    /// a run found complete on resume) does not hold a server's place.
    fn drop(&mut self) {
        if self.session.is_empty() {
            return;
        }
        let req = v1::CloseSessionRequest {
            session_id: std::mem::take(&mut self.session),
        };
        let mut c = self.client.clone();
        let _ = self.rt.block_on(c.close_session(req));
    }
}

impl Env for GrpcEnv {
    fn step(&mut self, b: Behavior) -> Result<StepData, EnvError> {
        let r = self.step_raw(b)?;
        let corner_count = r.observation.as_ref().map(|o| o.corner_count).unwrap_or(0) as usize;
        Ok(StepData {
            samples: r.trajectory.into_iter().map(|o| o.values).collect(),
            corner_count,
            out_of_reach: r.object_out_of_reach,
            outcome: outcome_of(r.outcome),
            session_lost: false,
        })
    }

    fn new_placement(&mut self) -> Result<(), EnvError> {
        loop {
            self.requests += 1;
            let req = v1::ResetRequest {
                session_id: self.session.clone(),
                seed: None,
                object: String::new(),
                placement: None,
                request_id: self.requests,
            };
            let client = self.client.clone();
            let result = self
                .rt
                .block_on(with_retry("Reset", &self.url, &*self.notify, || {
                    let mut c = client.clone();
                    let req = req.clone();
                    async move { c.reset(req).await }
                }));
            match result {
                Ok(r) => {
                    if let Some(o) = r.into_inner().observation {
                        self.last = o.sim_time;
                    }
                    self.take_checkpoint();
                    return Ok(());
                }
                Err(s) => match self.lost_or(env_error("Reset", &self.url, s))? {
                    Lost::Rebuilt => continue,
                    Lost::Not(e) => return Err(e),
                },
            }
        }
    }

    fn sim_time(&self) -> f64 {
        self.offset + self.last
    }

    fn sessions_recovered(&self) -> u64 {
        self.recovered
    }
}
