//! One simulated world: the arm, one object, the sensors, and the behaviors
//! as motor schemas with perceptual triggers. Knows nothing of the network.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier3d::prelude::*;

use crate::behavior::{Behavior, BehaviorError, BehaviorKind};
use crate::catalogue::{MAX_CORNERS, ObjectKind};
use crate::materials::{Coefficients, MaterialHooks};
use crate::math::{atan2, cos, radians, sin, wrap_angle};
use crate::observation::{Observation, clamp_camera_point, world_to_camera};
use crate::robot::{
    self, ArmPose, INNER_SENSORS, IkFailure, JOINTS, LEFT_FINGER, LEFT_INNER, LEFT_OUTER, Link,
    MARKERS, MAX_OPENING, OUTER_SENSORS, PALM, RIGHT_INNER, RIGHT_OUTER, START_OPENING,
    TACTILE_CAP, WAIST, WRIST_PITCH, WRIST_ROLL,
};
use crate::scene::{self, ArmHandles, DT, ObjectHandles, PhysicsSets};
use crate::squeeze::SqueezeLoop;

mod behaviors;
mod geometry;
mod gripper;
mod motors;
mod physics;
mod sensing;
mod snapshot;
mod types;

use geometry::*;
pub use geometry::{hand_frame_spread, rest_pose, validate_placement};
use snapshot::ReplayLog;
pub use snapshot::{MAX_STATE_BEHAVIORS, MAX_STATE_BYTES, STATE_FORMAT, StateError};
pub use types::*;

/// Default number of physics steps between two trajectory samples.
pub const DEFAULT_SAMPLE_EVERY: u32 = 10;
/// Largest accepted sampling interval (steps).
pub const MAX_SAMPLE_EVERY: u32 = 1000;

/// Random placements: the object frame's origin this far from the waist axis (m)...
pub const PLACEMENT_DISTANCE: [f32; 2] = [0.27, 0.35];
/// ...within this bearing of straight ahead (rad, ±45°); any yaw.
pub const PLACEMENT_BEARING: f32 = core::f32::consts::FRAC_PI_4;
/// The reachable zone: the object's origin this far from the waist axis (m)...
pub const REACH_DISTANCE: [f32; 2] = [0.15, 0.47];
/// ...within this bearing of straight ahead (rad, ±100°), and on the table
/// (origin no lower than [`REACH_MIN_HEIGHT`]).
pub const REACH_BEARING: f32 = 1.745;
/// See [`REACH_BEARING`] (m).
pub const REACH_MIN_HEIGHT: f32 = -0.05;

/// A contact on a hand sensor counts as a touch above this force (N).
pub const TOUCH_THRESHOLD: f32 = 0.3;
/// A finger's inner or outer sensor counts as firing above this force (N).
pub const GRIP_THRESHOLD: f32 = 0.5;

/// Peak joint speed of joint-space moves (rad/s).
pub const JOINT_SPEED: f32 = 1.0;
/// Peak joint speed of h0's move home, with nothing in the hand (rad/s).
pub const RESET_JOINT_SPEED: f32 = 2.0;
/// Speed of h0's rise clear of the object, after letting go (m/s).
pub const RESET_LIFT_SPEED: f32 = 0.25;
/// Speeds of the Cartesian moves (m/s): lift-arm and the rise before a
/// touch's transfer...
pub const LIFT_SPEED: f32 = 0.12;
/// ...lower-arm and a touch's descent to just above the object...
pub const APPROACH_SPEED: f32 = 0.10;
/// ...and its last centimetres, at 4 cm/s: at one substep, 5 cm/s left a touch on
/// the dumbbell's end block pressing with up to 8.6 N.
pub const CONTACT_SPEED: f32 = 0.04;
/// Height above the object's top at which a touch starts its slow descent (m).
pub const SLOW_ZONE: f32 = 0.02;
/// Clearance above the object's top for the transfer to a touch (m).
pub const APPROACH_CLEARANCE: f32 = 0.05;
/// A move that ends farther than this from its goal was blocked (rad).
const BLOCKED_ERROR: f32 = 0.1;
/// Steps to let a move settle after its path ends, at most...
pub const SETTLE_STEPS: u32 = 60;
/// ...until every joint is this near its target (rad).
pub const SETTLE_TOLERANCE: f32 = 0.004;
/// How far the hand backs off from a contact that stopped it (m).
pub const BACK_OFF: f32 = 0.003;
/// Steps the arm settles after backing off.
pub const CONTACT_SETTLE_STEPS: u32 = 20;
/// Time constant of the low-pass filter through which the arm's controller
/// reads the press (s). A stiff arm that strikes an object at speed feels
/// an impact impulse of a step or two (50 N for one step where a finger's
/// edge met the beam at rotate-arm's speed); a force limit, like the
/// filtered force/torque readings industrial controllers act on, responds to
/// a sustained force: 20 ms passes a force held for 50 ms at 92 % of it.
pub const PRESS_FILTER: f32 = 0.02;
/// A joint this near its target (rad)...
const SERVO_STILL: f32 = 1.0e-6;
/// ...and this slow (rad/s: half a micro-radian a step) is at rest there.
const SERVO_STILL_SPEED: f32 = 1.0e-4;
/// h0 ends at the start posture: every joint within this of it (rad).
const HOME_ERROR: f32 = 0.02;
/// How far h0 closes the fingers away from what their outer faces press on (m).
const RELEASE_CLEARANCE: f32 = 0.01;
/// Steps h0 gives the fingers to reach an opening.
const RELEASE_STEPS: u32 = 120;
/// Steps a grasp keeps squeezing (or an opening keeps pressing) after its trigger.
const GRIP_SETTLE_STEPS: u32 = 30;

/// One motion of the motor schemas, as `GetSpec` publishes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotionProfile {
    /// Its name.
    pub name: &'static str,
    /// Which behaviors use it, and how.
    pub summary: &'static str,
    /// Peak speed, in `unit`.
    pub peak_speed: f32,
    /// `rad/s` (joint space, the fastest joint) or `m/s` (the grip point).
    pub unit: &'static str,
    /// `smoothstep` (peak 1.5 times the mean speed) or `constant`.
    pub shape: &'static str,
}

/// Every motion the behaviors make; each ends with the settle
/// ([`SETTLE_STEPS`], [`SETTLE_TOLERANCE`]).
pub const MOTION_PROFILES: [MotionProfile; 6] = [
    MotionProfile {
        name: "joint-move",
        summary: "rotate-arm, rotate-wrist, pitch-wrist, and a touch's transfer above the object",
        peak_speed: JOINT_SPEED,
        unit: "rad/s",
        shape: "smoothstep",
    },
    MotionProfile {
        name: "home",
        summary: "reset-robot's move to the start posture",
        peak_speed: RESET_JOINT_SPEED,
        unit: "rad/s",
        shape: "smoothstep",
    },
    MotionProfile {
        name: "release-rise",
        summary: "reset-robot's vertical rise to the start height, after letting go",
        peak_speed: RESET_LIFT_SPEED,
        unit: "m/s",
        shape: "constant",
    },
    MotionProfile {
        name: "lift",
        summary: "lift-arm, and a touch's rise clear of the object before its transfer",
        peak_speed: LIFT_SPEED,
        unit: "m/s",
        shape: "constant",
    },
    MotionProfile {
        name: "approach",
        summary: "lower-arm, and a touch's descent to slow_zone above the object's top",
        peak_speed: APPROACH_SPEED,
        unit: "m/s",
        shape: "constant",
    },
    MotionProfile {
        name: "contact",
        summary: "a touch's last centimetres, to the first contact",
        peak_speed: CONTACT_SPEED,
        unit: "m/s",
        shape: "constant",
    },
];

/// What stops a guarded move (touch-object's descent, lower-arm).
#[derive(Clone, Copy, Debug)]
struct Guard {
    /// The hand's contacts when the move began.
    baseline: Touch,
    /// lower-arm's: the table stops it, the object does not.
    lower: bool,
    /// What the table bore on the hand when the move began (N).
    table_before: f32,
}

/// A hand resting on the object with a force (a touch's, or lower-arm's
/// hold): the hand's
/// target lies `depth` below the commanded pose, which the rest adjusts
/// each step by the squeeze's law (see [`World::drive_rest`]).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Rest {
    /// How far below the commanded pose the hand is sent (m; negative:
    /// above it).
    depth: f32,
    /// The force on the object a step earlier (N).
    last: f32,
    /// The force it holds (N): [`scene::TOUCH_FORCE`] after a touch,
    /// [`scene::LOWER_HOLD`] after a lower-arm pressed to the bound.
    force: f32,
}

/// Gripper command: what the world drives the coupled fingers to (travel, m).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Grip {
    /// Hold an opening (position control that stops at the force bound).
    Hold(f32),
    /// Close, squeezing with the bounded force.
    Close,
    /// Open, pressing outward with the bounded force.
    Open,
}

/// What a behavior shows each trajectory sample to, as it records it: the
/// world in the state the sample holds (see [`World::step_sampled`]).
pub type SampleHook<'a> = dyn FnMut(&World) + 'a;

/// One world: an arm and an object on a table.
pub struct World {
    sets: PhysicsSets,
    template: PhysicsSets,
    pipeline: PhysicsPipeline,
    params: IntegrationParameters,
    arm: ArmHandles,
    object: ObjectHandles,
    rng: ChaCha8Rng,
    seed: u64,
    sample_every: u32,
    /// Joint targets the servos follow.
    cmd: ArmPose,
    /// Joint positions (rad) and velocities (rad/s): the servos' state,
    /// from which the links are posed.
    q: ArmPose,
    qd: ArmPose,
    /// The joint positions a step earlier.
    q_before: ArmPose,
    /// The joint positions after the last step at which the hand's press
    /// (unfiltered) was within the press bound: where a move stopped by
    /// the bound goes back to, so that the arm does not rest pressing past
    /// it (the filter lags the press by a few steps).
    q_within: ArmPose,
    /// The largest press on the hand after the last step (N), low-pass
    /// filtered ([`PRESS_FILTER`]), against [`scene::PRESS_BOUND`].
    press: f32,
    /// The largest press while the arm moved in the running behavior (N).
    peak_press: f32,
    /// How hard the table resists each finger's opening after the last
    /// step (N; negative: its closing).
    table_against_opening: [f32; 2],
    grip: Grip,
    /// Each finger's travel: its inner face's distance from the hand's
    /// midplane (m).
    finger: f32,
    /// The squeeze the fingers felt a step earlier (N): closing and opening
    /// act on where the force is heading, not only where it is.
    last_squeeze: [f32; 2],
    /// The squeeze's loop from the pinch on (its fitted gain).
    squeeze_loop: SqueezeLoop,
    /// Roll and pitch the wrist behaviors added since the last reset-robot (rad).
    roll_offset: f32,
    pitch_offset: f32,
    touch: Touch,
    /// The hand's press on the object after the last step (N): its palm,
    /// fingertips and edges, not the gripping faces' squeeze, nor the
    /// table's contacts.
    on_object: f32,
    /// All the hand's contact forces on the object after the last step (N).
    object_contact: f32,
    /// A touch resting on the object (docs/world.md), if one is.
    rest: Option<Rest>,
    /// Where the servos were sent the last step: `cmd`, lowered by a rest.
    target: ArmPose,
    /// The friction each contact gets.
    hooks: MaterialHooks,
    /// The force a touch rests on the object with (N).
    touch_force: f32,
    steps: u64,
    diverged: bool,
    /// The last reset and the behaviors since: what a state replays.
    log: ReplayLog,
    // Recording of the running behavior.
    recording: Vec<Sample>,
    since_sample: u32,
    step_deadline: u32,
    steps_in_behavior: u32,
}

/// How a world starts: its object, the seed of its placements, how often
/// a behavior samples, and where the object is placed first.
///
/// ```
/// use affordance_world::{ObjectKind, WorldConfig};
/// let config = WorldConfig::new(ObjectKind::Stick).seed(7).sample_every(5);
/// assert_eq!((config.seed, config.sample_every, config.placement), (7, 5, None));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorldConfig {
    /// The object on the table.
    pub object: ObjectKind,
    /// The seed of the placements (and nothing else: the physics is the
    /// same for every seed). 0 by default.
    pub seed: u64,
    /// Physics steps between a behavior's samples (0, the default: 10).
    pub sample_every: u32,
    /// Where the object is placed first (`None`, the default: drawn from
    /// the seed).
    pub placement: Option<Placement>,
}

impl WorldConfig {
    /// `object`, seed 0, the default sampling, placed from the seed.
    pub fn new(object: ObjectKind) -> Self {
        WorldConfig {
            object,
            seed: 0,
            sample_every: 0,
            placement: None,
        }
    }

    /// With the seed `seed`.
    pub fn seed(self, seed: u64) -> Self {
        WorldConfig { seed, ..self }
    }

    /// Sampling every `steps` physics steps (0: the default).
    pub fn sample_every(self, steps: u32) -> Self {
        WorldConfig {
            sample_every: steps,
            ..self
        }
    }

    /// Placed first at `placement` (`None`: from the seed).
    pub fn placement(self, placement: Option<Placement>) -> Self {
        WorldConfig { placement, ..self }
    }
}

impl World {
    /// A new world as `config` says.
    pub fn new(config: WorldConfig) -> Result<Self, WorldError> {
        let WorldConfig {
            object,
            seed,
            sample_every,
            placement,
        } = config;
        let sample_every = check_sample_every(sample_every)?;
        let start = robot::start_pose();
        let (template, arm) = scene::build_robot_scene(&start, START_OPENING / 2.0);
        let mut sets = template.clone();
        let object_handles = scene::add_object(&mut sets, object, Pose::IDENTITY);
        let mut world = World {
            sets,
            template,
            pipeline: PhysicsPipeline::new(),
            params: scene::integration_parameters(),
            arm,
            object: object_handles,
            rng: ChaCha8Rng::seed_from_u64(seed),
            seed,
            sample_every,
            cmd: start,
            q: start,
            qd: [0.0; 5],
            q_before: start,
            q_within: start,
            press: 0.0,
            peak_press: 0.0,
            table_against_opening: [0.0; 2],
            grip: Grip::Hold(START_OPENING / 2.0),
            finger: START_OPENING / 2.0,
            last_squeeze: [0.0; 2],
            squeeze_loop: SqueezeLoop::default(),
            roll_offset: 0.0,
            pitch_offset: 0.0,
            touch: Touch::default(),
            on_object: 0.0,
            object_contact: 0.0,
            rest: None,
            target: start,
            hooks: MaterialHooks::default(),
            touch_force: scene::TOUCH_FORCE,
            steps: 0,
            diverged: false,
            log: ReplayLog::default(),
            recording: Vec::new(),
            since_sample: 0,
            step_deadline: 0,
            steps_in_behavior: 0,
        };
        world.reset(None, Some(object), placement)?;
        Ok(world)
    }

    /// Puts the robot in its start posture and the object (the same, or
    /// `object`) at `placement` or a new random placement. With `seed`, the
    /// random stream restarts from it. Clears a diverged state.
    pub fn reset(
        &mut self,
        seed: Option<u64>,
        object: Option<ObjectKind>,
        placement: Option<Placement>,
    ) -> Result<(), WorldError> {
        if let Some(p) = placement {
            validate_placement(p)?;
        }
        if let Some(seed) = seed {
            self.seed = seed;
            self.rng = ChaCha8Rng::seed_from_u64(seed);
        }
        let kind = object.unwrap_or(self.object.kind);
        let placement = placement.unwrap_or_else(|| self.random_placement());
        self.log = ReplayLog {
            steps_at_reset: self.steps,
            placement: Some(placement),
            behaviors: Vec::new(),
        };
        let start = robot::start_pose();
        self.sets = self.template.clone();
        self.object = scene::add_object(&mut self.sets, kind, rest_pose(kind, placement));
        self.cmd = start;
        self.q = start;
        self.qd = [0.0; 5];
        self.q_before = start;
        self.q_within = start;
        self.press = 0.0;
        self.table_against_opening = [0.0; 2];
        self.grip = Grip::Hold(START_OPENING / 2.0);
        self.finger = START_OPENING / 2.0;
        self.last_squeeze = [0.0; 2];
        self.squeeze_loop.reset();
        self.roll_offset = 0.0;
        self.pitch_offset = 0.0;
        self.rest = None;
        self.target = start;
        self.on_object = 0.0;
        self.object_contact = 0.0;
        self.diverged = false;
        // Let the object settle as physics has it (the spindle onto its
        // shaft's end, the mallet onto its handle's end).
        let mut still = 0;
        for _ in 0..600 {
            self.physics_step();
            still = if self.object_speed() < 2e-3 {
                still + 1
            } else {
                0
            };
            if still >= 10 {
                break;
            }
        }
        self.check_finite();
        Ok(())
    }

    /// Replaces the published friction coefficients and touch force with
    /// others, for a sensitivity study (the sensitivity example): servers
    /// never call it, and publish the defaults ([`Constants::default`]).
    /// The object already rests as the old constants settled it: call
    /// [`World::reset`] after it for a placement settled under the new ones.
    pub fn set_constants(&mut self, c: Constants) {
        self.hooks.table = c.friction;
        self.touch_force = c.touch_force;
    }

    /// Sets the sampling interval of trajectories (physics steps).
    pub fn set_sample_every(&mut self, every: u32) -> Result<(), WorldError> {
        self.sample_every = check_sample_every(every)?;
        Ok(())
    }

    /// The sampling interval (physics steps).
    pub fn sample_every(&self) -> u32 {
        self.sample_every
    }

    /// The current object.
    pub fn object(&self) -> ObjectKind {
        self.object.kind
    }

    /// The physics sets as they stand (read-only: for rendering and inspection).
    pub fn physics(&self) -> &PhysicsSets {
        &self.sets
    }

    /// Handles of the arm's bodies and colliders in [`World::physics`].
    pub fn arm_handles(&self) -> &ArmHandles {
        &self.arm
    }

    /// Handles of the placed object in [`World::physics`].
    pub fn object_handles(&self) -> &ObjectHandles {
        &self.object
    }

    /// The seed the random stream last started from.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Simulated seconds since the world was created.
    pub fn sim_time(&self) -> f64 {
        self.steps as f64 * DT as f64
    }

    /// Physics steps since the world was created.
    pub fn physics_steps(&self) -> u64 {
        self.steps
    }

    /// Marks the world unusable until [`World::reset`] (after a failure
    /// that may have left it half-updated).
    pub fn mark_diverged(&mut self) {
        self.diverged = true;
    }

    /// Whether the physics diverged (cleared by [`World::reset`]).
    pub fn diverged(&self) -> bool {
        self.diverged
    }

    /// The observation now.
    pub fn observe(&self) -> Observation {
        let mut markers = [[0.0f32; 3]; 23];
        for (m, out) in MARKERS.iter().zip(markers.iter_mut()) {
            let pose = self.link_pose(m.link);
            *out = camera(pose.transform_point(Vector::from(m.local)));
        }
        let mut corners = [[0.0f32; 3]; MAX_CORNERS];
        let world_corners = self.object_corners();
        for (c, out) in world_corners.iter().zip(corners.iter_mut()) {
            *out = camera(Vector::from(*c));
        }
        Observation {
            markers,
            touch: self.touch.sensors.map(|f| f.min(TACTILE_CAP)),
            color: self.object.kind.spec().color,
            corners,
            corner_count: world_corners.len(),
            sim_time: self.sim_time(),
        }
    }

    /// The true state now.
    pub fn truth(&self) -> TrueState {
        let obj = self.bodies()[self.object.body].position();
        let hand = self.bodies()[self.arm.body(Link::Hand)].position();
        let q = self.measured_joints();
        let fingers = self.finger_travel();
        let tips = [Link::LeftFinger, Link::RightFinger].map(|f| {
            self.link_pose(f)
                .transform_point(Vector::new(robot::GRIP_OFFSET, 0.0, 0.0))
        });
        let grip = (tips[0] + tips[1]) * 0.5;
        TrueState {
            object_position: obj.translation.into(),
            object_rotation: obj.rotation.to_array(),
            joints: q,
            fingers,
            grip_point: grip.into(),
            hand_position: hand.translation.into(),
            hand_rotation: hand.rotation.to_array(),
            touch: self.touch,
        }
    }

    /// The object's corners in the world frame, in corner order.
    pub fn object_corners(&self) -> Vec<[f32; 3]> {
        let pose = self.bodies()[self.object.body].position();
        self.object
            .kind
            .local_corners()
            .into_iter()
            .map(|c| pose.transform_point(Vector::from(c)).into())
            .collect()
    }

    /// The hand's contact forces after the last physics step.
    pub fn touch(&self) -> Touch {
        self.touch
    }

    /// Whether the object touches any link of the arm (a contact with
    /// penetration or force after the last step), the hand included.
    pub fn object_touches_arm(&self) -> bool {
        let sets = &self.sets;
        let object = &sets.bodies[self.object.body];
        object.colliders().iter().any(|&oc| {
            sets.narrow_phase.contact_pairs_with(oc).any(|pair| {
                let other = if pair.collider1 == oc {
                    pair.collider2
                } else {
                    pair.collider1
                };
                let on_arm = sets.colliders[other]
                    .parent()
                    .is_some_and(|b| self.arm.links.contains(&b));
                on_arm
                    && pair
                        .manifolds()
                        .iter()
                        .any(|m| m.points.iter().any(|p| p.dist <= 0.0))
            })
        })
    }

    /// Whether the object is out of the reachable zone or off the table.
    pub fn object_out_of_reach(&self) -> bool {
        let p = self.bodies()[self.object.body].translation();
        let r = (p.x * p.x + p.y * p.y).sqrt();
        let bearing = atan2(p.y, p.x);
        !(p.z >= REACH_MIN_HEIGHT
            && (REACH_DISTANCE[0]..=REACH_DISTANCE[1]).contains(&r)
            && bearing.abs() <= REACH_BEARING)
    }

    /// Advances the physics `n` steps with the motors holding their current
    /// targets, outside any behavior (nothing is sampled). For benchmarks
    /// and tests of the raw physics.
    pub fn advance(&mut self, n: u32) {
        for _ in 0..n {
            self.physics_step();
        }
        self.check_finite();
    }

    /// Runs a discrete action (docs/world.md).
    pub fn step_action(&mut self, index: u32) -> Result<StepResult, WorldError> {
        let b = Behavior::from_action(index)?;
        self.step(b)
    }

    /// Runs one behavior to its end and returns what happened.
    pub fn step(&mut self, behavior: Behavior) -> Result<StepResult, WorldError> {
        self.step_sampled(behavior, &mut |_| {})
    }

    /// Runs one behavior as [`World::step`] does, and calls `hook` with the
    /// world at each trajectory sample it records, as the sample is taken:
    /// the first (before the first physics step), every `sample_every`
    /// steps, and the last. Nothing is kept of `hook` when it returns; the
    /// renderer draws a behavior's frames this way.
    pub fn step_sampled(
        &mut self,
        behavior: Behavior,
        hook: &mut SampleHook<'_>,
    ) -> Result<StepResult, WorldError> {
        behavior.validate()?;
        if self.diverged {
            return Err(WorldError::Diverged);
        }
        self.log.behaviors.push(behavior);
        self.recording.clear();
        self.push_sample(hook);
        self.since_sample = 0;
        self.steps_in_behavior = 0;
        self.peak_press = 0.0;
        self.step_deadline = behavior.kind.spec().time_limit;
        // A rest persists through rotate-arm, open-gripper and
        // close-gripper, which neither lower nor raise the hand; any other
        // behavior ends it where the hand is.
        if !matches!(
            behavior.kind,
            BehaviorKind::RotateArm | BehaviorKind::OpenGripper | BehaviorKind::CloseGripper
        ) {
            self.end_rest();
        }
        let p = behavior.parameter;
        let outcome = match behavior.kind {
            BehaviorKind::ResetRobot => self.reset_robot(hook),
            BehaviorKind::RotateArm => self.rotate_joint(WAIST, radians(p), hook),
            BehaviorKind::RotateWrist => {
                let before = self.cmd[WRIST_ROLL];
                let end = self.rotate_joint(WRIST_ROLL, radians(p), hook);
                self.roll_offset += self.cmd[WRIST_ROLL] - before;
                end
            }
            BehaviorKind::PitchWrist => {
                let before = self.cmd[WRIST_PITCH];
                let end = self.rotate_joint(WRIST_PITCH, radians(p), hook);
                self.pitch_offset += self.cmd[WRIST_PITCH] - before;
                end
            }
            BehaviorKind::TouchObject => self.touch_object(p as f32 / 100.0, hook),
            BehaviorKind::LiftArm => self.vertical(p as f32 / 100.0, false, hook),
            BehaviorKind::LowerArm => self.vertical(p as f32 / 100.0, true, hook),
            BehaviorKind::OpenGripper => self.actuate(Grip::Open, hook),
            BehaviorKind::CloseGripper => self.actuate(Grip::Close, hook),
        };
        if self.steps_in_behavior == 0 {
            // Every behavior spans at least one step, so that it has a
            // first and a last sample.
            self.behavior_step(hook);
        }
        if self.since_sample != 0 || self.recording.len() < 2 {
            self.push_sample(hook);
        }
        self.check_finite();
        if self.diverged {
            self.recording.clear();
            return Err(WorldError::Diverged);
        }
        Ok(StepResult {
            behavior,
            outcome,
            trajectory: std::mem::take(&mut self.recording),
            steps: self.steps_in_behavior,
            object_out_of_reach: self.object_out_of_reach(),
            peak_press: self.peak_press,
        })
    }
}

#[cfg(test)]
mod tests;
