//! The gRPC service: translates `affordance.v1` messages to the world's
//! types and back, runs every world on its session's thread (so one slow
//! session never stalls the executor or another session), and maps every
//! domain error to one status code with a message that names the remedy.
//! Steps, StepSequences and Resets numbered by a request id are answered
//! once: a retry gets the kept response; CreateSession by its request id
//! likewise. The bytes of the frames that requests draw, and that kept
//! responses hold, come from one server-wide budget.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex, Weak};
use std::time::{Duration, Instant};

use tokio::sync::{OwnedSemaphorePermit, Semaphore};

use affordance_proto::v1;
use affordance_proto::v1::simulator_server::Simulator;
use affordance_world::StateError;
use tonic::{Request, Response, Status};

use crate::metrics::Metrics;
use crate::sessions::{LastRequest, Memo, SessionError, Sessions};
use affordance_world::behavior::{ACTIONS, BEHAVIORS, Behavior, BehaviorKind};
use affordance_world::catalogue::{Catalogue, ObjectKind, UnknownObject};
use affordance_world::observation::{CAMERA_POSITION, LAYOUT, Observation, flat_bounds};
use affordance_world::render::{
    Camera, CameraView, DEFAULT_HEIGHT, DEFAULT_WIDTH, Image, RenderError, frame_capacity,
    render_with, step_with_frames,
};
use affordance_world::robot::{BODY_FRAMES, MARKERS, TACTILE_SENSORS};
use affordance_world::scene::DT;
use affordance_world::world::{
    DEFAULT_SAMPLE_EVERY, Outcome, Placement, StepResult, World, WorldError,
};

/// Everything a request can fail with, before it becomes a status.
#[derive(Debug, thiserror::Error)]
pub enum Fault {
    /// The world refused the request.
    #[error(transparent)]
    World(#[from] WorldError),
    /// A world state that cannot be taken or restored.
    #[error(transparent)]
    State(#[from] StateError),
    /// The session registry refused it.
    #[error(transparent)]
    Session(#[from] SessionError),
    /// An object name not in the catalogue.
    #[error(transparent)]
    Object(#[from] UnknownObject),
    /// A Step without an action.
    #[error("the request has no action: set `discrete` (0..=13) or `behavior`")]
    NoAction,
    /// A StepSequence with no behaviors, or more than [`MAX_SEQUENCE`].
    #[error("a sequence has {0} behaviors: give 1 to {MAX_SEQUENCE} (split a longer one)")]
    SequenceLength(usize),
    /// A StepSequence whose trajectories could be too large for a response.
    #[error(
        "with include_trajectory, these behaviors' samples could take up to {mib:.1} MiB at this session's sample_every {every} (each behavior running to its time limit), and a StepSequence carries at most {MAX_SEQUENCE_TRAJECTORY_MIB} MiB of them: split the sequence, leave include_trajectory off, or create the session with a larger sample_every"
    )]
    SequenceTrajectories {
        /// MiB the samples could take at most.
        mib: f64,
        /// The session's sampling interval (physics steps).
        every: u32,
    },
    /// A behavior of a StepSequence that is not valid.
    #[error("behavior {index} of the sequence (from 0): {fault}")]
    InSequence {
        /// Its place in the sequence, from 0.
        index: usize,
        /// What is wrong with it.
        fault: Box<Fault>,
    },
    /// A behavior kind that is unspecified or unknown.
    #[error("behavior kind {0} is not valid: use one of 1..=9 (RESET_ROBOT .. CLOSE_GRIPPER)")]
    Kind(i32),
    /// A picture that cannot be drawn as asked.
    #[error(transparent)]
    Render(#[from] RenderError),
    /// An image format that is not in the enum.
    #[error("image format {0} is not valid: use PNG (1) or RGB (2)")]
    Format(i32),
    /// The server's frame budget is in use.
    #[error(
        "the frames asked for need {need_mib:.1} MiB and the server's frame budget ({budget_mib} MiB, shared by every request and kept response) has {free_mib:.1} MiB free: retry later, ask for fewer or smaller frames, or start the server with a larger --frame-budget-mib"
    )]
    FrameBudget {
        /// MiB the request needs at most.
        need_mib: f64,
        /// MiB free now.
        free_mib: f64,
        /// The whole budget, MiB.
        budget_mib: usize,
    },
    /// Frames that could never fit the server's budget.
    #[error(
        "the frames asked for may need {need_mib:.1} MiB (their most: 240 frames, or 96 MiB) and the server's whole frame budget is {budget_mib} MiB: ask for smaller frames, or start the server with a larger --frame-budget-mib"
    )]
    FrameTooBig {
        /// MiB the request needs at most.
        need_mib: f64,
        /// The whole budget, MiB.
        budget_mib: usize,
    },
    /// A request id that was the session's previous request's, for another
    /// request.
    #[error(
        "request_id {0} was that of the session's previous request, which was another request (a retry must repeat its request exactly): number every Step, StepSequence and Reset of a session anew, upward"
    )]
    ReusedId(u64),
    /// A request id older than the session's last.
    #[error(
        "request_id {given} is older than the session's last request ({last}), so it is not run: number a session's Steps, StepSequences and Resets upward (a retry repeats its request's id)"
    )]
    StaleId {
        /// The id given.
        given: u64,
        /// The session's last.
        last: u64,
    },
    /// A retry of the session's last request whose response was let go.
    #[error(
        "request_id {0} was the session's last request, but its response is no longer kept (a Restore came after it, or its frames were released after the retry window or for the frame budget): the request ran once; read the session's state with a new request"
    )]
    NotKept(u64),
    /// A bug on the server's side.
    #[error("internal error: {0}")]
    Internal(String),
}

impl From<Fault> for Status {
    fn from(f: Fault) -> Status {
        let message = f.to_string();
        match f {
            Fault::World(WorldError::Diverged) => Status::failed_precondition(message),
            Fault::State(StateError::Invalid(_)) => Status::invalid_argument(message),
            Fault::State(StateError::OtherObject { .. } | StateError::Unavailable(_)) => {
                Status::failed_precondition(message)
            }
            Fault::World(_)
            | Fault::Object(_)
            | Fault::NoAction
            | Fault::Kind(_)
            | Fault::SequenceLength(_)
            | Fault::SequenceTrajectories { .. }
            | Fault::InSequence { .. }
            | Fault::ReusedId(_) => Status::invalid_argument(message),
            Fault::Session(SessionError::Busy(_)) => Status::aborted(message),
            Fault::FrameBudget { .. } | Fault::FrameTooBig { .. } => {
                Status::resource_exhausted(message)
            }
            Fault::Session(SessionError::NotFound(_)) => Status::not_found(message),
            Fault::Session(SessionError::Full(_)) => Status::resource_exhausted(message),
            Fault::Session(SessionError::Broken(_)) | Fault::StaleId { .. } | Fault::NotKept(_) => {
                Status::failed_precondition(message)
            }
            Fault::Session(SessionError::Thread(_)) => Status::resource_exhausted(message),
            Fault::Render(RenderError::Png(_)) | Fault::Internal(_) => Status::internal(message),
            Fault::Render(_) | Fault::Format(_) => Status::invalid_argument(message),
        }
    }
}

/// The `Simulator` service over a session registry.
pub struct SimulatorService {
    sessions: Arc<Sessions>,
    catalogue: Catalogue,
    spec: v1::Spec,
    frames: FrameBudget,
    metrics: Arc<Metrics>,
    exit_after: Option<u64>,
}

/// The most behaviors one StepSequence runs.
pub const MAX_SEQUENCE: usize = 64;

/// The most MiB of samples a StepSequence with trajectories may carry,
/// counted before it runs as if every behavior ran to its time limit: a
/// response stays under the 4 MiB that gRPC clients accept by default.
pub const MAX_SEQUENCE_TRAJECTORY_MIB: usize = 3;

/// [`MAX_SEQUENCE_TRAJECTORY_MIB`] in bytes.
pub const MAX_SEQUENCE_TRAJECTORY_BYTES: usize = MAX_SEQUENCE_TRAJECTORY_MIB << 20;

/// One encoded sample at most: the floats, the corner count, the time and
/// the framing.
const SAMPLE_BYTES: usize = affordance_world::FLAT_LEN * 4 + 24;

/// Default server-wide budget for the bytes of frames (MiB).
pub const DEFAULT_FRAME_BUDGET_MIB: usize = 256;

impl SimulatorService {
    /// A service over `sessions` with the default frame budget.
    pub fn new(sessions: Arc<Sessions>) -> Self {
        Self::with_frame_budget(sessions, DEFAULT_FRAME_BUDGET_MIB)
    }

    /// A service over `sessions` whose requests may hold at most
    /// `budget_mib` MiB of frames at once (drawn, or kept for a retry).
    pub fn with_frame_budget(sessions: Arc<Sessions>, budget_mib: usize) -> Self {
        SimulatorService {
            sessions,
            catalogue: Catalogue::paper(),
            spec: spec(),
            frames: FrameBudget::new(budget_mib),
            metrics: Arc::default(),
            exit_after: None,
        }
    }

    /// The same service ending the process abruptly after `n` behaviors
    /// (`ServerConfig::exit_after_behaviors`, for crash tests).
    pub fn with_exit_after(mut self, n: Option<u64>) -> Self {
        self.exit_after = n;
        self
    }

    /// The same service counting what it does in `metrics`.
    pub fn with_metrics(mut self, metrics: Arc<Metrics>) -> Self {
        self.metrics = metrics;
        self
    }

    /// Its frame budget (shared by its clones).
    pub fn frame_budget(&self) -> FrameBudget {
        self.frames.clone()
    }

    /// The same service offering `catalogue`'s objects (the seven and the
    /// user objects of its objects files).
    pub fn with_catalogue(mut self, catalogue: Catalogue) -> Self {
        self.spec = spec_with(&catalogue);
        self.catalogue = catalogue;
        self
    }
}

/// How long a response's frames are kept for a retry of its request
/// (unless the budget needs them sooner); a retry after that is answered
/// FAILED_PRECONDITION, its request having run once.
pub const RETRY_WINDOW: Duration = Duration::from_secs(60);

/// The bytes of frames the server may hold at once, as permits of one byte,
/// and the kept responses that hold some, oldest first (so that they can
/// be let go after [`RETRY_WINDOW`], or when a new request needs the bytes).
#[derive(Clone)]
pub struct FrameBudget {
    bytes: Arc<Semaphore>,
    mib: usize,
    kept: Arc<Mutex<VecDeque<KeptFrames>>>,
}

/// A kept response holding frames: when, whose, under which request id.
struct KeptFrames {
    at: Instant,
    memo: Weak<Mutex<LastRequest>>,
    id: u64,
}

impl FrameBudget {
    /// The bytes held now, and the whole budget's.
    pub fn usage(&self) -> (usize, usize) {
        let total = self.mib << 20;
        (total.saturating_sub(self.bytes.available_permits()), total)
    }

    /// A budget of `mib` MiB (at least 1, at most 4095).
    pub fn new(mib: usize) -> Self {
        let mib = mib.clamp(1, 4095);
        FrameBudget {
            bytes: Arc::new(Semaphore::new(mib << 20)),
            mib,
            kept: Arc::default(),
        }
    }

    /// Notes that `memo` now keeps a response with frames.
    fn keeping(&self, memo: &Memo, id: u64) {
        self.kept_list().push_back(KeptFrames {
            at: Instant::now(),
            memo: Arc::downgrade(memo),
            id,
        });
    }

    fn kept_list(&self) -> std::sync::MutexGuard<'_, VecDeque<KeptFrames>> {
        self.kept.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Lets kept responses' frames go, oldest first, while `more` says so
    /// (a session busy with a request keeps its own).
    fn release_while(&self, mut more: impl FnMut(&KeptFrames) -> bool) -> usize {
        let mut kept = self.kept_list();
        let mut released = 0;
        while let Some(k) = kept.front() {
            if !more(k) {
                break;
            }
            let k = kept.pop_front().expect("a front");
            let Some(memo) = k.memo.upgrade() else {
                continue;
            };
            let Ok(mut last) = memo.try_lock() else {
                continue;
            };
            if last.frames && last.id == k.id {
                last.response = None;
                last.frames = false;
                released += 1;
            }
        }
        released
    }

    /// Lets go the frames of responses kept longer than `window`; how many.
    pub fn release_older_than(&self, window: Duration) -> usize {
        self.release_while(|k| k.at.elapsed() > window)
    }

    /// Takes `bytes` from the budget at once, or says how much is free.
    pub fn take(&self, bytes: usize) -> Result<OwnedSemaphorePermit, Fault> {
        let mib = |b: usize| b as f64 / f64::from(1u32 << 20);
        if bytes > self.mib << 20 {
            return Err(Fault::FrameTooBig {
                need_mib: mib(bytes),
                budget_mib: self.mib,
            });
        }
        let n = u32::try_from(bytes).unwrap_or(u32::MAX);
        let mut permit = Arc::clone(&self.bytes).try_acquire_many_owned(n).ok();
        if permit.is_none() {
            // Kept responses give their frames back before a request is
            // refused for want of them.
            self.release_while(|_| self.bytes.available_permits() < bytes);
            permit = Arc::clone(&self.bytes).try_acquire_many_owned(n).ok();
        }
        permit.ok_or_else(|| Fault::FrameBudget {
            need_mib: mib(bytes),
            free_mib: mib(self.bytes.available_permits()),
            budget_mib: self.mib,
        })
    }

    /// Bytes free now.
    pub fn available(&self) -> usize {
        self.bytes.available_permits()
    }
}

/// Keeps at most `bytes` of `permit` (what a response really holds).
fn shrink(mut permit: OwnedSemaphorePermit, bytes: usize) -> OwnedSemaphorePermit {
    let excess = permit.num_permits().saturating_sub(bytes);
    if excess > 0 {
        drop(permit.split(excess));
    }
    permit
}

/// A response kept for a retry of its request, with the request's
/// fingerprint and the frame bytes it holds.
struct Kept<R> {
    response: R,
    fingerprint: u64,
    _frames: Option<OwnedSemaphorePermit>,
}

/// A request's fingerprint: a retry is the same request, byte for byte.
fn fingerprint(request: &impl prost::Message) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    request.encode_to_vec().hash(&mut h);
    h.finish()
}

/// The kept response of request `request_id` with fingerprint `print`, if
/// it is a retry of the session's last request; `None` for a new request;
/// an error for an id older than the last, one that was another request's,
/// or a retry whose response was let go.
fn kept<R: Clone + 'static>(
    last: &LastRequest,
    request_id: u64,
    print: u64,
) -> Result<Option<R>, Fault> {
    if request_id == 0 || request_id > last.id {
        return Ok(None);
    }
    if request_id < last.id {
        return Err(Fault::StaleId {
            given: request_id,
            last: last.id,
        });
    }
    let previous = last.response.as_ref().ok_or(Fault::NotKept(request_id))?;
    previous
        .downcast_ref::<Kept<R>>()
        .filter(|k| k.fingerprint == print)
        .map(|k| Some(k.response.clone()))
        .ok_or(Fault::ReusedId(request_id))
}

/// Runs `f` on the blocking pool.
async fn blocking<T: Send + 'static>(
    f: impl FnOnce() -> Result<T, Fault> + Send + 'static,
) -> Result<T, Fault> {
    tokio::task::spawn_blocking(f)
        .await
        .map_err(|e| Fault::Internal(format!("the world's task failed: {e}")))?
}

fn placement(p: Option<v1::Placement>) -> Option<Placement> {
    p.map(|p| Placement {
        x: p.x,
        y: p.y,
        yaw: p.yaw,
    })
}

fn kind_of(value: i32) -> Result<BehaviorKind, Fault> {
    match v1::BehaviorKind::try_from(value) {
        Ok(v1::BehaviorKind::ResetRobot) => Ok(BehaviorKind::ResetRobot),
        Ok(v1::BehaviorKind::RotateArm) => Ok(BehaviorKind::RotateArm),
        Ok(v1::BehaviorKind::RotateWrist) => Ok(BehaviorKind::RotateWrist),
        Ok(v1::BehaviorKind::PitchWrist) => Ok(BehaviorKind::PitchWrist),
        Ok(v1::BehaviorKind::TouchObject) => Ok(BehaviorKind::TouchObject),
        Ok(v1::BehaviorKind::LiftArm) => Ok(BehaviorKind::LiftArm),
        Ok(v1::BehaviorKind::LowerArm) => Ok(BehaviorKind::LowerArm),
        Ok(v1::BehaviorKind::OpenGripper) => Ok(BehaviorKind::OpenGripper),
        Ok(v1::BehaviorKind::CloseGripper) => Ok(BehaviorKind::CloseGripper),
        Ok(v1::BehaviorKind::Unspecified) | Err(_) => Err(Fault::Kind(value)),
    }
}

fn behavior_of(action: Option<v1::step_request::Action>) -> Result<Behavior, Fault> {
    match action.ok_or(Fault::NoAction)? {
        v1::step_request::Action::Discrete(i) => discrete(i),
        v1::step_request::Action::Behavior(b) => parametrized(b),
    }
}

/// A sequence's behaviors, every one checked.
fn sequence_of(actions: Vec<v1::SequenceAction>) -> Result<Vec<Behavior>, Fault> {
    if actions.is_empty() || actions.len() > MAX_SEQUENCE {
        return Err(Fault::SequenceLength(actions.len()));
    }
    actions
        .into_iter()
        .enumerate()
        .map(|(index, a)| {
            let action = a.action.ok_or(Fault::NoAction);
            action
                .and_then(|a| match a {
                    v1::sequence_action::Action::Discrete(i) => discrete(i),
                    v1::sequence_action::Action::Behavior(b) => parametrized(b),
                })
                .map_err(|f| Fault::InSequence {
                    index,
                    fault: Box::new(f),
                })
        })
        .collect()
}

fn discrete(index: u32) -> Result<Behavior, Fault> {
    Ok(Behavior::from_action(index).map_err(WorldError::from)?)
}

fn parametrized(b: v1::Behavior) -> Result<Behavior, Fault> {
    let b = Behavior {
        kind: kind_of(b.kind)?,
        parameter: b.parameter,
    };
    b.validate().map_err(WorldError::from)?;
    Ok(b)
}

fn observation(o: &Observation) -> v1::Observation {
    v1::Observation {
        values: o.flat(),
        corner_count: o.corner_count as u32,
        sim_time: o.sim_time,
    }
}

fn outcome(o: Outcome) -> v1::Outcome {
    match o {
        Outcome::Completed => v1::Outcome::Completed,
        Outcome::Touched => v1::Outcome::Touched,
        Outcome::TimedOut => v1::Outcome::TimedOut,
        Outcome::Blocked => v1::Outcome::Blocked,
    }
}

/// The camera and format a request asks for (defaults: overhead, 320 × 240, PNG).
fn render_settings(s: Option<v1::RenderSettings>) -> Result<(Camera, v1::ImageFormat), Fault> {
    let s = s.unwrap_or_default();
    let view = if s.camera.is_empty() {
        CameraView::Overhead
    } else {
        s.camera.parse()?
    };
    let (width, height) = match (s.width, s.height) {
        (0, 0) => (DEFAULT_WIDTH, DEFAULT_HEIGHT),
        size => size,
    };
    let format = match v1::ImageFormat::try_from(s.format) {
        Ok(v1::ImageFormat::Unspecified | v1::ImageFormat::Png) => v1::ImageFormat::Png,
        Ok(v1::ImageFormat::Rgb) => v1::ImageFormat::Rgb,
        Err(_) => return Err(Fault::Format(s.format)),
    };
    Ok((Camera::new(view, width, height)?, format))
}

fn proto_image(
    sim_time: f64,
    image: Image,
    format: v1::ImageFormat,
) -> Result<v1::Image, RenderError> {
    let data = match format {
        v1::ImageFormat::Rgb => image.rgb,
        _ => image.to_png()?,
    }
    .into();
    Ok(v1::Image {
        width: image.width,
        height: image.height,
        format: format as i32,
        data,
        sim_time,
    })
}

fn step_response(r: StepResult, include_trajectory: bool) -> v1::StepResponse {
    let last = r.last();
    let t = last.truth;
    let doubles = |v: &[f32]| v.iter().map(|&x| f64::from(x)).collect::<Vec<_>>();
    v1::StepResponse {
        observation: Some(observation(&last.observation)),
        trajectory: if include_trajectory {
            r.trajectory
                .iter()
                .map(|s| observation(&s.observation))
                .collect()
        } else {
            Vec::new()
        },
        object_out_of_reach: r.object_out_of_reach,
        outcome: outcome(r.outcome) as i32,
        steps: r.steps,
        true_state: Some(v1::TrueState {
            object_position: doubles(&t.object_position),
            object_rotation: doubles(&t.object_rotation),
            joints: doubles(&t.joints),
            fingers: doubles(&t.fingers),
            grip_point: doubles(&t.grip_point),
        }),
        frames: Vec::new(),
    }
}

/// The rpcs' work; the `Simulator` impl below counts what fails.
impl SimulatorService {
    async fn get_spec_rpc(
        &self,
        _: Request<v1::GetSpecRequest>,
    ) -> Result<Response<v1::Spec>, Status> {
        Ok(Response::new(self.spec.clone()))
    }

    async fn create_session_rpc(
        &self,
        request: Request<v1::CreateSessionRequest>,
    ) -> Result<Response<v1::CreateSessionResponse>, Status> {
        let req = request.into_inner();
        let object = self.catalogue.find(&req.object).map_err(Fault::from)?;
        if req.request_id == 0 {
            return Ok(Response::new(self.create(object, &req).await?));
        }
        // A retry waits for its first try, then finds the session it made.
        let print = fingerprint(&req);
        let (mut made, mut pending) = loop {
            let slot = self.sessions.creation(req.request_id);
            let made = Arc::clone(&slot).lock_owned().await;
            // The first try may have failed, or been given up, and let its
            // slot go while this one waited: then take the slot anew.
            if self.sessions.is_creation(req.request_id, &slot) {
                let pending = Pending {
                    sessions: Arc::clone(&self.sessions),
                    request_id: req.request_id,
                    slot,
                    made: made.is_some(),
                };
                break (made, pending);
            }
        };
        if let Some((session_id, first)) = made.clone() {
            if first != print {
                return Err(Fault::ReusedId(req.request_id).into());
            }
            if let Ok(session) = self.sessions.get(&session_id) {
                let obs = session
                    .run(&session_id, 0, |w| observation(&w.observe()))
                    .await
                    .map_err(Fault::from)?;
                return Ok(Response::new(v1::CreateSessionResponse {
                    session_id,
                    observation: Some(obs),
                }));
            }
        }
        let r = self.create(object, &req).await?;
        *made = Some((r.session_id.clone(), print));
        pending.made = true;
        Ok(Response::new(r))
    }

    async fn reset_rpc(
        &self,
        request: Request<v1::ResetRequest>,
    ) -> Result<Response<v1::ResetResponse>, Status> {
        let req = request.into_inner();
        let object = if req.object.is_empty() {
            None
        } else {
            Some(self.catalogue.find(&req.object).map_err(Fault::from)?)
        };
        let session = self.sessions.get(&req.session_id).map_err(Fault::from)?;
        let place = placement(req.placement);
        let request_id = req.request_id;
        let print = fingerprint(&req);
        let memo = session.last_step();
        let budget = self.frames.clone();
        let metrics = Arc::clone(&self.metrics);
        let response = session
            .run(&req.session_id, request_id, move |world| {
                answer_once(&memo, &budget, request_id, print, || {
                    let t0 = world.sim_time();
                    world.reset(req.seed, object, place)?;
                    metrics.ran(0, world.sim_time() - t0);
                    let response = v1::ResetResponse {
                        observation: Some(observation(&world.observe())),
                    };
                    Ok((response, None))
                })
            })
            .await
            .map_err(Fault::from)??;
        Ok(Response::new(response))
    }

    async fn step_rpc(
        &self,
        request: Request<v1::StepRequest>,
    ) -> Result<Response<v1::StepResponse>, Status> {
        let req = request.into_inner();
        let print = fingerprint(&req);
        let session = self.sessions.get(&req.session_id).map_err(Fault::from)?;
        let behavior = behavior_of(req.action)?;
        let include = req.include_trajectory;
        let frames = match req.frames {
            Some(f) => Some((render_settings(f.settings)?, f.every)),
            None => None,
        };
        let request_id = req.request_id;
        let memo = session.last_step();
        let budget = self.frames.clone();
        let metrics = Arc::clone(&self.metrics);
        let exit_after = self.exit_after;
        let response = session
            .run(&req.session_id, request_id, move |world| {
                answer_once(&memo, &budget, request_id, print, || {
                    let permit = match &frames {
                        Some(((camera, _), _)) => Some(budget.take(frame_bytes(camera))?),
                        None => None,
                    };
                    let t0 = world.sim_time();
                    let response = run_step(world, behavior, include, frames)?;
                    metrics.ran(1, world.sim_time() - t0);
                    if exit_after.is_some_and(|n| metrics.behaviors_run() >= n) {
                        // A crash, as a test asked: the answer is never sent.
                        std::process::exit(86);
                    }
                    let held = response.frames.iter().map(|f| f.data.len()).sum();
                    Ok((response, permit.map(|p| shrink(p, held))))
                })
            })
            .await
            .map_err(Fault::from)??;
        Ok(Response::new(response))
    }

    async fn step_sequence_rpc(
        &self,
        request: Request<v1::StepSequenceRequest>,
    ) -> Result<Response<v1::StepSequenceResponse>, Status> {
        let req = request.into_inner();
        let print = fingerprint(&req);
        let session = self.sessions.get(&req.session_id).map_err(Fault::from)?;
        let behaviors = sequence_of(req.actions)?;
        let include = req.include_trajectory;
        let request_id = req.request_id;
        let memo = session.last_step();
        let budget = self.frames.clone();
        let metrics = Arc::clone(&self.metrics);
        let response = session
            .run(&req.session_id, request_id, move |world| {
                if include {
                    trajectory_room(&behaviors, world.sample_every())?;
                }
                answer_once(&memo, &budget, request_id, print, || {
                    let t0 = world.sim_time();
                    let response = run_sequence(world, &behaviors, include, World::step)?;
                    metrics.ran(response.steps.len() as u64, world.sim_time() - t0);
                    Ok((response, None))
                })
            })
            .await
            .map_err(Fault::from)??;
        Ok(Response::new(response))
    }

    async fn render_rpc(
        &self,
        request: Request<v1::RenderRequest>,
    ) -> Result<Response<v1::RenderResponse>, Status> {
        let req = request.into_inner();
        let session = self.sessions.get(&req.session_id).map_err(Fault::from)?;
        let (camera, format) = render_settings(req.settings)?;
        let budget = self.frames.clone();
        let image = session
            .run(&req.session_id, 0, move |world| -> Result<_, Fault> {
                let _frame = budget.take(camera.width() as usize * camera.height() as usize * 3)?;
                Ok(proto_image(
                    world.sim_time(),
                    render_with(world, &camera),
                    format,
                )?)
            })
            .await
            .map_err(Fault::from)??;
        Ok(Response::new(v1::RenderResponse { image: Some(image) }))
    }

    async fn snapshot_rpc(
        &self,
        request: Request<v1::SnapshotRequest>,
    ) -> Result<Response<v1::SnapshotResponse>, Status> {
        let req = request.into_inner();
        let session = self.sessions.get(&req.session_id).map_err(Fault::from)?;
        let state = session
            .run(&req.session_id, 0, |world| {
                world.snapshot().map_err(Fault::from)
            })
            .await
            .map_err(Fault::from)??;
        Ok(Response::new(v1::SnapshotResponse {
            state,
            format: affordance_world::STATE_FORMAT.to_string(),
        }))
    }

    async fn restore_rpc(
        &self,
        request: Request<v1::RestoreRequest>,
    ) -> Result<Response<v1::RestoreResponse>, Status> {
        let req = request.into_inner();
        let session = self.sessions.get(&req.session_id).map_err(Fault::from)?;
        let memo = session.last_step();
        let state = req.state;
        let observation = session
            .run(&req.session_id, 0, move |world| -> Result<_, Fault> {
                world.restore(&state)?;
                // A retry of a request made before the Restore is not
                // answered from before it: refused, as an older id is.
                let mut last = memo.lock().unwrap_or_else(|p| p.into_inner());
                last.response = None;
                last.frames = false;
                Ok(observation(&world.observe()))
            })
            .await
            .map_err(Fault::from)??;
        Ok(Response::new(v1::RestoreResponse {
            observation: Some(observation),
        }))
    }

    async fn close_session_rpc(
        &self,
        request: Request<v1::CloseSessionRequest>,
    ) -> Result<Response<v1::CloseSessionResponse>, Status> {
        let id = request.into_inner().session_id;
        self.sessions.remove(&id).map_err(Fault::from)?;
        tracing::debug!(session_id = %id, "session closed");
        Ok(Response::new(v1::CloseSessionResponse {}))
    }
}

#[tonic::async_trait]
impl Simulator for SimulatorService {
    async fn get_spec(
        &self,
        request: Request<v1::GetSpecRequest>,
    ) -> Result<Response<v1::Spec>, Status> {
        self.metrics
            .observe("GetSpec", self.get_spec_rpc(request).await)
    }

    async fn create_session(
        &self,
        request: Request<v1::CreateSessionRequest>,
    ) -> Result<Response<v1::CreateSessionResponse>, Status> {
        self.metrics
            .observe("CreateSession", self.create_session_rpc(request).await)
    }

    async fn reset(
        &self,
        request: Request<v1::ResetRequest>,
    ) -> Result<Response<v1::ResetResponse>, Status> {
        self.metrics.observe("Reset", self.reset_rpc(request).await)
    }

    async fn step(
        &self,
        request: Request<v1::StepRequest>,
    ) -> Result<Response<v1::StepResponse>, Status> {
        let start = std::time::Instant::now();
        let result = self.metrics.observe("Step", self.step_rpc(request).await);
        self.metrics.step_took(start.elapsed());
        result
    }

    async fn step_sequence(
        &self,
        request: Request<v1::StepSequenceRequest>,
    ) -> Result<Response<v1::StepSequenceResponse>, Status> {
        self.metrics
            .observe("StepSequence", self.step_sequence_rpc(request).await)
    }

    async fn render(
        &self,
        request: Request<v1::RenderRequest>,
    ) -> Result<Response<v1::RenderResponse>, Status> {
        self.metrics
            .observe("Render", self.render_rpc(request).await)
    }

    async fn snapshot(
        &self,
        request: Request<v1::SnapshotRequest>,
    ) -> Result<Response<v1::SnapshotResponse>, Status> {
        self.metrics
            .observe("Snapshot", self.snapshot_rpc(request).await)
    }

    async fn restore(
        &self,
        request: Request<v1::RestoreRequest>,
    ) -> Result<Response<v1::RestoreResponse>, Status> {
        self.metrics
            .observe("Restore", self.restore_rpc(request).await)
    }

    async fn close_session(
        &self,
        request: Request<v1::CloseSessionRequest>,
    ) -> Result<Response<v1::CloseSessionResponse>, Status> {
        self.metrics
            .observe("CloseSession", self.close_session_rpc(request).await)
    }
}

/// Answers a request numbered `request_id` (0: none) with fingerprint
/// `print` once, on the world's thread (so after the first try of a retry):
/// a repeat of the session's previous request gets its kept response again;
/// any other request first lets the kept response go (its frames given back
/// before new ones are drawn), then runs `run`, whose response is kept,
/// with the frame bytes it holds, when it is numbered.
fn answer_once<R: Clone + Send + 'static>(
    memo: &Memo,
    budget: &FrameBudget,
    request_id: u64,
    print: u64,
    run: impl FnOnce() -> Result<(R, Option<OwnedSemaphorePermit>), Fault>,
) -> Result<R, Fault> {
    let mut last = memo.lock().unwrap_or_else(|p| p.into_inner());
    if let Some(r) = kept::<R>(&last, request_id, print)? {
        return Ok(r);
    }
    last.response = None;
    last.frames = false;
    let (response, frames) = run()?;
    if request_id != 0 {
        last.id = request_id;
        last.frames = frames.is_some();
        if frames.is_some() {
            budget.keeping(memo, request_id);
        }
        last.response = Some(Box::new(Kept {
            response: response.clone(),
            fingerprint: print,
            _frames: frames,
        }));
    }
    Ok(response)
}

/// A CreateSession request id's slot while its session is being made: let
/// go (the id forgotten) unless the session was made, however the request
/// ends (an error, a caller that gave up).
struct Pending {
    sessions: Arc<Sessions>,
    request_id: u64,
    slot: crate::sessions::Creation,
    made: bool,
}

impl Drop for Pending {
    fn drop(&mut self) {
        if !self.made {
            self.sessions
                .forget_creation_of(self.request_id, &self.slot);
        }
    }
}

/// Raw bytes of the most frames one behavior may draw with `camera`.
fn frame_bytes(camera: &Camera) -> usize {
    frame_capacity(camera) * camera.width() as usize * camera.height() as usize * 3
}

impl SimulatorService {
    /// Makes a session for `object` as `req` asks.
    async fn create(
        &self,
        object: ObjectKind,
        req: &v1::CreateSessionRequest,
    ) -> Result<v1::CreateSessionResponse, Fault> {
        self.sessions.check_capacity()?;
        let place = placement(req.placement);
        let (seed, sample_every) = (req.seed, req.sample_every);
        let world = blocking(move || Ok(World::new(object, seed, sample_every, place)?)).await?;
        let first = observation(&world.observe());
        let session_id = self.sessions.insert_for(world, req.request_id)?;
        tracing::debug!(%session_id, %object, seed, "session created");
        Ok(v1::CreateSessionResponse {
            session_id,
            observation: Some(first),
        })
    }
}

/// Runs one behavior, with frames when asked, as a Step's response.
fn run_step(
    world: &mut World,
    behavior: Behavior,
    include: bool,
    frames: Option<((Camera, v1::ImageFormat), u32)>,
) -> Result<v1::StepResponse, Fault> {
    let Some(((camera, format), every)) = frames else {
        return Ok(step_response(world.step(behavior)?, include));
    };
    let (result, images) = step_with_frames(world, behavior, &camera, every)?;
    let mut response = step_response(result, include);
    response.frames = images
        .into_iter()
        .map(|(t, image)| proto_image(t, image, format))
        .collect::<Result<_, _>>()?;
    Ok(response)
}

/// Refuses trajectories that could pass [`MAX_SEQUENCE_TRAJECTORY_BYTES`]
/// with the session's sampling interval `every`.
fn trajectory_room(behaviors: &[Behavior], every: u32) -> Result<(), Fault> {
    let samples: usize = behaviors
        .iter()
        .map(|b| (b.kind.spec().time_limit / every.max(1)) as usize + 3)
        .sum();
    let bytes = samples * SAMPLE_BYTES;
    if bytes > MAX_SEQUENCE_TRAJECTORY_BYTES {
        return Err(Fault::SequenceTrajectories {
            mib: bytes as f64 / f64::from(1u32 << 20),
            every,
        });
    }
    Ok(())
}

/// Runs `behaviors` in order with `step` (the world's own, but for tests)
/// until one has no response (the world diverged): the first's failure is
/// the request's, a later one's ends the sequence with what ran and why the
/// next has none.
fn run_sequence(
    world: &mut World,
    behaviors: &[Behavior],
    include: bool,
    mut step: impl FnMut(&mut World, Behavior) -> Result<StepResult, WorldError>,
) -> Result<v1::StepSequenceResponse, Fault> {
    let mut response = v1::StepSequenceResponse {
        steps: Vec::with_capacity(behaviors.len()),
        stopped: String::new(),
    };
    for &b in behaviors {
        match step(world, b) {
            Ok(r) => response.steps.push(step_response(r, include)),
            Err(e) if response.steps.is_empty() => return Err(e.into()),
            Err(e) => {
                response.stopped = Status::from(Fault::from(e)).message().to_string();
                break;
            }
        }
    }
    Ok(response)
}

/// A constant as the decimal it was written as (0.005, not 0.004999999888).
fn decimal(x: f32) -> f64 {
    x.to_string().parse().unwrap_or(f64::from(x))
}

/// The published specification of a server with the paper's seven objects.
pub fn spec() -> v1::Spec {
    spec_with(&Catalogue::paper())
}

/// An object as the specification lists it.
fn object_spec(o: ObjectKind) -> v1::ObjectSpec {
    // To the micrometre, so that 0.3 m reads 30 cm.
    let cm = |m: f32| (decimal(m) * 1e8).round() / 1e6;
    v1::ObjectSpec {
        name: o.name().to_string(),
        color: o.spec().color.to_vec(),
        corner_count: o.corner_count() as u32,
        boxes: o
            .boxes()
            .iter()
            .map(|b| v1::ObjectBox {
                size_cm: b.size.iter().map(|&x| cm(x)).collect(),
                at_cm: b.centre.iter().map(|&x| cm(x)).collect(),
            })
            .collect(),
        user_defined: o.builtin_index().is_none(),
        density: decimal(o.spec().density),
        friction: decimal(o.spec().friction),
        material: o.spec().material.name().to_string(),
    }
}

/// The published specification of a server offering `catalogue`, built from
/// the world's tables.
pub fn spec_with(catalogue: &Catalogue) -> v1::Spec {
    let proto_behavior = |b: &Behavior| v1::Behavior {
        kind: b.kind.proto_number(),
        parameter: b.parameter,
    };
    let (low, high) = flat_bounds();
    v1::Spec {
        version: env!("CARGO_PKG_VERSION").to_string(),
        actions: ACTIONS
            .iter()
            .enumerate()
            .map(|(i, a)| v1::Action {
                index: i as u32,
                behavior: Some(proto_behavior(a)),
                text: a.to_string(),
            })
            .collect(),
        behaviors: BEHAVIORS
            .iter()
            .map(|b| v1::BehaviorSpec {
                kind: b.kind.proto_number(),
                name: b.name.to_string(),
                short_id: b.short.to_string(),
                unit: b.unit.unwrap_or("").to_string(),
                min: b.range[0],
                max: b.range[1],
                summary: b.summary.to_string(),
                time_limit_steps: b.time_limit,
            })
            .collect(),
        objects: catalogue
            .objects()
            .iter()
            .map(|&o| object_spec(o))
            .collect(),
        layout: LAYOUT
            .iter()
            .map(|b| v1::LayoutBlock {
                name: b.name.to_string(),
                offset: b.offset as u32,
                length: b.len as u32,
                unit: b.unit.to_string(),
            })
            .collect(),
        low,
        high,
        marker_names: MARKERS.iter().map(|m| m.name.to_string()).collect(),
        tactile_names: TACTILE_SENSORS.iter().map(|s| s.to_string()).collect(),
        frames: BODY_FRAMES
            .iter()
            .map(|f| v1::BodyFrameSpec {
                name: f.name.to_string(),
                markers: f.markers.iter().map(|&m| m as u32).collect(),
            })
            .collect(),
        dt: decimal(DT),
        camera_position: CAMERA_POSITION.iter().map(|&c| decimal(c)).collect(),
        default_sample_every: DEFAULT_SAMPLE_EVERY,
        solver: Some(solver_spec(&affordance_world::scene::solver_settings())),
        max_sequence: MAX_SEQUENCE as u32,
        max_sequence_trajectory_bytes: MAX_SEQUENCE_TRAJECTORY_BYTES as u64,
        arm: Some(arm_spec()),
        motion_profiles: affordance_world::world::MOTION_PROFILES
            .iter()
            .map(|m| v1::MotionProfile {
                name: m.name.to_string(),
                summary: m.summary.to_string(),
                peak_speed: decimal(m.peak_speed),
                unit: m.unit.to_string(),
                shape: m.shape.to_string(),
            })
            .collect(),
        hand: Some(hand_spec()),
        materials: material_pairs(),
        friction_rule: affordance_world::materials::COMBINE_RULE.to_string(),
        hand_on_table: Some(material_pair(
            "metal",
            "table",
            &affordance_world::materials::HAND_ON_LAMINATE,
        )),
        max_snapshot_bytes: affordance_world::MAX_STATE_BYTES as u64,
        snapshot_format: affordance_world::STATE_FORMAT.to_string(),
    }
}

/// One published coefficient.
fn material_pair(
    material: &str,
    surface: &str,
    p: &affordance_world::materials::MaterialPair,
) -> v1::MaterialPair {
    v1::MaterialPair {
        material: material.to_string(),
        surface: surface.to_string(),
        coefficient: decimal(p.coefficient),
        range_low: decimal(p.range[0]),
        range_high: decimal(p.range[1]),
        source: p.source.to_string(),
    }
}

/// Every material against itself and against every surface, as published.
fn material_pairs() -> Vec<v1::MaterialPair> {
    use affordance_world::materials::{Material, Surface};
    Material::ALL
        .iter()
        .flat_map(|m| {
            std::iter::once(material_pair(m.name(), "self", &m.own())).chain(
                Surface::ALL
                    .iter()
                    .map(|s| material_pair(m.name(), s.name(), &m.against(*s))),
            )
        })
        .collect()
}

/// How the arm is modelled and what bounds its contacts, as published.
fn arm_spec() -> v1::ArmSpec {
    use affordance_world::{scene, world};
    v1::ArmSpec {
        model: scene::ARM_MODEL.to_string(),
        servo_frequency_rad_s: decimal(scene::SERVO_FREQUENCY),
        press_bound_n: decimal(scene::PRESS_BOUND),
        press_filter_s: decimal(world::PRESS_FILTER),
        table_stiffness_n_per_m: decimal(scene::TABLE_STIFFNESS),
        grip_force_n: decimal(scene::GRIP_FORCE),
        finger_max_force_n: decimal(scene::FINGER_MAX_FORCE),
        finger_speed_m_s: decimal(scene::FINGER_SPEED),
        settle_steps: world::SETTLE_STEPS,
        settle_tolerance_rad: decimal(world::SETTLE_TOLERANCE),
        back_off_m: decimal(world::BACK_OFF),
        contact_settle_steps: world::CONTACT_SETTLE_STEPS,
        slow_zone_m: decimal(world::SLOW_ZONE),
        approach_clearance_m: decimal(world::APPROACH_CLEARANCE),
        touch_force_n: decimal(scene::TOUCH_FORCE),
        lower_hold_n: decimal(scene::LOWER_HOLD),
        rest_reach_m: decimal(scene::REST_REACH),
    }
}

/// The hand's geometry, as published.
fn hand_spec() -> v1::HandSpec {
    use affordance_world::robot;
    let [length, thickness, width] = robot::FINGER_SIZE;
    v1::HandSpec {
        finger_length_m: decimal(length),
        finger_thickness_m: decimal(thickness),
        finger_width_m: decimal(width),
        min_opening_m: 0.0,
        max_opening_m: decimal(robot::MAX_OPENING),
        start_opening_m: decimal(robot::START_OPENING),
        palm_offset_m: decimal(robot::PALM_OFFSET),
        grip_offset_m: decimal(robot::GRIP_OFFSET),
    }
}

/// The solver's settings as published.
fn solver_spec(s: &affordance_world::scene::SolverSettings) -> v1::SolverSpec {
    v1::SolverSpec {
        engine: affordance_world::scene::ENGINE.to_string(),
        iterations: s.iterations,
        stabilization_iterations: s.stabilization_iterations,
        contact_frequency_hz: decimal(s.contact_frequency_hz),
        table_contact_frequency_hz: decimal(s.table_contact_frequency_hz),
        prediction_distance_m: decimal(s.prediction_distance_m),
        contact_damping_ratio: decimal(s.contact_damping_ratio),
        allowed_error_m: decimal(s.allowed_error_m),
        contact_recycling: s.contact_recycling,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_spec_publishes_the_solver_the_worlds_run() {
        let solver = spec().solver.unwrap();
        assert_eq!(solver.engine, "rapier3d 0.36");
        assert_eq!(
            solver.iterations,
            affordance_world::scene::SOLVER_ITERATIONS as u32
        );
        assert_eq!(
            solver.stabilization_iterations,
            affordance_world::scene::STABILIZATION_ITERATIONS as u32
        );
        assert_eq!(solver.contact_frequency_hz, 60.0);
        assert_eq!(solver.table_contact_frequency_hz, 30.0);
        assert_eq!(solver.contact_damping_ratio, 10.0);
        assert_eq!(solver.allowed_error_m, 0.0005);
        assert_eq!(solver.prediction_distance_m, 0.005);
        assert!(!solver.contact_recycling);
        assert_eq!(spec().dt, 0.005);
    }

    #[test]
    fn the_spec_publishes_the_stiff_arm_its_motions_and_the_hand() {
        let s = spec();
        let arm = s.arm.unwrap();
        assert!(arm.model.starts_with("stiff"), "{}", arm.model);
        assert_eq!(arm.press_bound_n, 40.0);
        assert_eq!(arm.table_stiffness_n_per_m, 100_000.0);
        assert_eq!(arm.servo_frequency_rad_s, 100.0);
        assert_eq!(arm.grip_force_n, 26.0);
        assert_eq!(arm.settle_steps, 60);
        assert_eq!(arm.back_off_m, 0.003);
        let names: Vec<_> = s.motion_profiles.iter().map(|m| m.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "joint-move",
                "home",
                "release-rise",
                "lift",
                "approach",
                "contact"
            ]
        );
        let contact = &s.motion_profiles[5];
        assert_eq!((contact.peak_speed, contact.unit.as_str()), (0.04, "m/s"));
        let hand = s.hand.unwrap();
        assert_eq!(hand.start_opening_m, 0.04);
        assert_eq!(hand.max_opening_m, 0.08);
        assert_eq!(hand.finger_length_m, 0.06);
        assert_eq!(hand.grip_offset_m, 0.14);
    }

    #[test]
    fn a_sequence_on_a_diverged_world_fails_as_its_first_step_would() {
        let mut world = World::new(ObjectKind::Stick, 1, 0, None).unwrap();
        let behaviors = [ACTIONS[8], ACTIONS[13]];
        let ran = run_sequence(&mut world, &behaviors, false, World::step).unwrap();
        assert_eq!((ran.steps.len(), ran.stopped.as_str()), (2, ""));
        world.mark_diverged();
        let e = Status::from(run_sequence(&mut world, &behaviors, false, World::step).unwrap_err());
        let step = Status::from(Fault::from(world.step(ACTIONS[8]).unwrap_err()));
        assert_eq!(e.code(), tonic::Code::FailedPrecondition);
        assert_eq!((e.code(), e.message()), (step.code(), step.message()));
    }

    #[test]
    fn a_world_that_diverges_mid_way_ends_the_sequence_with_what_ran() {
        let mut world = World::new(ObjectKind::Stick, 1, 0, None).unwrap();
        let behaviors = [ACTIONS[8], ACTIONS[13], ACTIONS[10], ACTIONS[1]];
        let mut calls = 0;
        // The third behavior diverges as it runs.
        let step = |w: &mut World, b: Behavior| {
            calls += 1;
            if calls == 3 {
                w.mark_diverged();
            }
            w.step(b)
        };
        let r = run_sequence(&mut world, &behaviors, true, step).unwrap();
        assert_eq!(calls, 3, "nothing runs after the divergence");
        assert_eq!(r.steps.len(), 2);
        assert!(r.steps.iter().all(|s| s.trajectory.len() >= 2));
        let diverged = Status::from(Fault::from(WorldError::Diverged));
        assert_eq!(r.stopped, diverged.message());
        assert!(r.stopped.contains("diverged"), "{}", r.stopped);
    }

    #[test]
    fn trajectories_that_could_pass_3_mib_are_refused_before_anything_runs() {
        // At the default sampling, 20 touches (2400 steps each, 243 samples
        // at most, 150,660 bytes) fit in 3 MiB and 21 do not; sampled every
        // 1000 steps, 64 fit.
        let touches = |n| vec![ACTIONS[8]; n];
        assert!(trajectory_room(&touches(20), DEFAULT_SAMPLE_EVERY).is_ok());
        assert!(trajectory_room(&touches(21), DEFAULT_SAMPLE_EVERY).is_err());
        match trajectory_room(&touches(64), DEFAULT_SAMPLE_EVERY) {
            Err(f @ Fault::SequenceTrajectories { every: 10, .. }) => {
                assert!(f.to_string().contains("sample_every 10"), "{f}");
            }
            other => panic!("{other:?}"),
        }
        assert!(trajectory_room(&touches(64), 1000).is_ok());
    }

    #[test]
    fn sequences_are_checked_whole_before_they_run() {
        let a = |i| v1::SequenceAction {
            action: Some(v1::sequence_action::Action::Discrete(i)),
        };
        assert_eq!(
            sequence_of(vec![a(8), a(13)]).unwrap(),
            [ACTIONS[8], ACTIONS[13]]
        );
        assert!(matches!(
            sequence_of(Vec::new()),
            Err(Fault::SequenceLength(0))
        ));
        assert!(matches!(
            sequence_of(vec![a(0); MAX_SEQUENCE + 1]),
            Err(Fault::SequenceLength(65))
        ));
        assert_eq!(sequence_of(vec![a(0); MAX_SEQUENCE]).unwrap().len(), 64);
        match sequence_of(vec![a(8), a(99)]) {
            Err(Fault::InSequence { index: 1, fault }) => {
                assert!(matches!(*fault, Fault::World(_)), "{fault}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn behavior_kinds_map_both_ways() {
        for kind in BehaviorKind::ALL {
            assert_eq!(kind_of(kind.proto_number()).unwrap(), kind);
        }
        assert!(matches!(kind_of(0), Err(Fault::Kind(0))));
        assert!(matches!(kind_of(10), Err(Fault::Kind(10))));
    }

    #[test]
    fn every_fault_has_its_code() {
        use tonic::Code;
        let cases = [
            (Fault::NoAction, Code::InvalidArgument),
            (Fault::World(WorldError::Diverged), Code::FailedPrecondition),
            (
                Fault::World(WorldError::SampleEvery(5000)),
                Code::InvalidArgument,
            ),
            (
                Fault::Session(SessionError::NotFound("x".into())),
                Code::NotFound,
            ),
            (
                Fault::Session(SessionError::Full(3)),
                Code::ResourceExhausted,
            ),
            (Fault::Internal("x".into()), Code::Internal),
        ];
        for (fault, code) in cases {
            let status = Status::from(fault);
            assert_eq!(status.code(), code);
            assert!(!status.message().is_empty());
        }
    }
}
