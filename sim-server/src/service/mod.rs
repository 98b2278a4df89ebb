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
use affordance_world::behavior::{ACTIONS, BEHAVIORS, Behavior};
use affordance_world::catalogue::{Catalogue, ObjectKind, UnknownObject};
use affordance_world::observation::{CAMERA_POSITION, LAYOUT, Observation, flat_bounds};
use affordance_world::render::{
    Camera, CameraView, DEFAULT_HEIGHT, DEFAULT_WIDTH, Image, RenderError, frame_capacity,
    render_with, step_with_frames,
};
use affordance_world::robot::{BODY_FRAMES, MARKERS, TACTILE_SENSORS};
use affordance_world::scene::DT;
use affordance_world::world::{
    DEFAULT_SAMPLE_EVERY, Outcome, Placement, StepResult, World, WorldConfig, WorldError,
};

mod convert;
mod fault;
mod frames;
mod retry;
mod spec;

use convert::*;
pub use fault::Fault;
use frames::*;
pub use frames::{FrameBudget, RETRY_WINDOW};
use retry::*;
pub use spec::{spec, spec_with};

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

/// Runs `f` on the blocking pool.
async fn blocking<T: Send + 'static>(
    f: impl FnOnce() -> Result<T, Fault> + Send + 'static,
) -> Result<T, Fault> {
    tokio::task::spawn_blocking(f)
        .await
        .map_err(|e| Fault::Internal(format!("the world's task failed: {e}")))?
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
        let world = blocking(move || {
            Ok(World::new(
                WorldConfig::new(object)
                    .seed(seed)
                    .sample_every(sample_every)
                    .placement(place),
            )?)
        })
        .await?;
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
        let mut world = World::new(WorldConfig::new(ObjectKind::Stick).seed(1)).unwrap();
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
        let mut world = World::new(WorldConfig::new(ObjectKind::Stick).seed(1)).unwrap();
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
    fn behavior_kinds_map_both_ways_and_an_unknown_one_is_its_fault() {
        let b = |kind| v1::Behavior {
            kind,
            parameter: 0.0,
        };
        for kind in affordance_world::BehaviorKind::ALL {
            let number = affordance_proto::convert::kind_number(kind);
            assert_eq!(parametrized(b(number)).unwrap().kind, kind);
        }
        assert!(matches!(parametrized(b(0)), Err(Fault::Kind(0))));
        assert!(matches!(parametrized(b(10)), Err(Fault::Kind(10))));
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
