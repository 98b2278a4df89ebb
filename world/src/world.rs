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

mod snapshot;
use snapshot::ReplayLog;
pub use snapshot::{MAX_STATE_BEHAVIORS, MAX_STATE_BYTES, STATE_FORMAT, StateError};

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

/// What ended a behavior (the proto's `Outcome`), or a part of one.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Outcome {
    /// The motor schema ran to its end.
    Completed,
    /// A perceptual trigger (touch) stopped it.
    Touched,
    /// Its time limit passed.
    TimedOut,
    /// It could not go on: a joint limit, out of reach, or an obstacle held the arm back.
    Blocked,
}

impl Outcome {
    /// The outcome as users read it: `completed`, `touched`, `timed-out`, `blocked`.
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Completed => "completed",
            Outcome::Touched => "touched",
            Outcome::TimedOut => "timed-out",
            Outcome::Blocked => "blocked",
        }
    }

    /// A settle that completed still reports the cause that stopped the path.
    fn min_with(self, cause: Outcome) -> Outcome {
        if self == Outcome::Completed {
            cause
        } else {
            self
        }
    }
}

/// Where an object goes: the object frame's origin on the table and the yaw
/// of its main axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// World x of the origin (m).
    pub x: f64,
    /// World y of the origin (m).
    pub y: f64,
    /// Yaw of the main axis about +z (rad).
    pub yaw: f64,
}

impl Placement {
    /// The placement `r` metres from the waist axis at `bearing` (rad from
    /// straight ahead), the main axis at `yaw`.
    pub fn polar(r: f64, bearing: f64, yaw: f64) -> Placement {
        Placement {
            x: r * bearing.cos(),
            y: r * bearing.sin(),
            yaw,
        }
    }

    /// The corners of the random placement band: nearest and farthest, both
    /// edges of the bearing range, with the main axis along the radius (so
    /// that offsets ±10 cm reach 0.17 and 0.45 m from the waist axis) or
    /// across it.
    pub fn band_corners() -> [Placement; 4] {
        let [near, far] = PLACEMENT_DISTANCE.map(f64::from);
        let b = f64::from(PLACEMENT_BEARING);
        [
            Placement::polar(near, -b, -b),
            Placement::polar(far, b, b),
            Placement::polar(far, -b, -b + core::f64::consts::FRAC_PI_2),
            Placement::polar(near, b, b + core::f64::consts::PI),
        ]
    }
}

/// A request the world refuses.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum WorldError {
    /// A behavior's parameter or action index is invalid.
    #[error(transparent)]
    Behavior(#[from] BehaviorError),
    /// An explicit placement outside the reachable zone or not finite.
    #[error(
        "placement ({}, {}, yaw {}) is invalid: {reason}; the origin must be {}..{} m from the waist axis, within ±{}° of straight ahead, with finite yaw",
        crate::text::Short(*.x), crate::text::Short(*.y), crate::text::Short(*.yaw), REACH_DISTANCE[0], REACH_DISTANCE[1], (REACH_BEARING.to_degrees()).round()
    )]
    Placement {
        /// Given x.
        x: f64,
        /// Given y.
        y: f64,
        /// Given yaw.
        yaw: f64,
        /// What is wrong.
        reason: &'static str,
    },
    /// A sampling interval of 0 or too many steps.
    #[error("sample_every {0} is outside 1..={MAX_SAMPLE_EVERY} physics steps")]
    SampleEvery(u32),
    /// The physics produced non-finite values; the world must be reset.
    #[error("the physics of this world diverged (non-finite state); reset it to go on")]
    Diverged,
}

/// The five tactile channels, the fingertips and the rest of the hand (N).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Touch {
    /// Left-inner, left-outer, right-inner, right-outer, palm (observation order).
    pub sensors: [f32; 5],
    /// Contact force on the left and right fingertip faces.
    pub tips: [f32; 2],
    /// Contact force on the fingers' side edges.
    pub edges: f32,
}

impl Touch {
    /// The contact force on the whole hand: the five sensors, both
    /// fingertips and the edges (N).
    pub fn total(&self) -> f32 {
        self.channels().iter().sum()
    }

    /// Every channel a touch trigger watches, in one array.
    fn channels(&self) -> [f32; 8] {
        let s = self.sensors;
        [
            s[0],
            s[1],
            s[2],
            s[3],
            s[4],
            self.tips[0],
            self.tips[1],
            self.edges,
        ]
    }
}

/// The simulator's own state, for debugging and tests.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrueState {
    /// Object pose, world frame: position (m)...
    pub object_position: [f32; 3],
    /// ...and orientation, quaternion `[x, y, z, w]`.
    pub object_rotation: [f32; 4],
    /// Arm joint positions (rad), chain order.
    pub joints: ArmPose,
    /// Finger travels (m): each inner face's distance from the hand's midplane.
    pub fingers: [f32; 2],
    /// Grip point, midway between the fingertips (m, world).
    pub grip_point: [f32; 3],
    /// Hand pose: position of the wrist pitch axis (m)...
    pub hand_position: [f32; 3],
    /// ...and orientation `[x, y, z, w]`.
    pub hand_rotation: [f32; 4],
    /// Fingertip and edge forces, beyond the five sensors.
    pub touch: Touch,
}

/// One trajectory sample: what the robot perceives and what is true.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// The observation.
    pub observation: Observation,
    /// The true state at the same instant.
    pub truth: TrueState,
}

/// The result of one behavior.
#[derive(Clone, Debug)]
pub struct StepResult {
    /// The behavior that ran.
    pub behavior: Behavior,
    /// What ended it.
    pub outcome: Outcome,
    /// The samples: before its first physics step, every `sample_every`
    /// steps, and after its last; the last equals the final state.
    pub trajectory: Vec<Sample>,
    /// Physics steps it took.
    pub steps: u32,
    /// Whether the object is out of reach (or off the table) at the end.
    pub object_out_of_reach: bool,
    /// The largest press on the hand while the arm moved (N, as the press
    /// bound reads it; see [`scene::PRESS_BOUND`]).
    pub peak_press: f32,
}

impl StepResult {
    /// The final sample.
    pub fn last(&self) -> &Sample {
        self.trajectory
            .last()
            .expect("a trajectory has at least two samples")
    }

    /// How far the object's origin rose from the first sample to the last
    /// (m, negative if it fell).
    pub fn object_rise(&self) -> f32 {
        self.last().truth.object_position[2] - self.trajectory[0].truth.object_position[2]
    }

    /// How far the object's origin moved on the table from the first sample
    /// to the last, horizontally (m).
    pub fn object_slide(&self) -> f32 {
        let a = self.trajectory[0].truth.object_position;
        let b = self.last().truth.object_position;
        ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt()
    }
}

/// The constants a sensitivity study may vary ([`World::set_constants`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Constants {
    /// The friction coefficients.
    pub friction: Coefficients,
    /// The force a touch rests on the object with (N).
    pub touch_force: f32,
}

impl Default for Constants {
    /// The published ones.
    fn default() -> Self {
        Constants {
            friction: Coefficients::default(),
            touch_force: scene::TOUCH_FORCE,
        }
    }
}

impl Constants {
    /// The sensitivity sweep's settings, each named: the published
    /// constants; touch forces of 10, 15 and 20 N; and each friction
    /// coefficient at either end of its published range, the others at
    /// their published values.
    pub fn sweep() -> Vec<(String, Constants)> {
        use crate::materials::{HAND_ON_LAMINATE, Material, Surface};
        let published = Constants::default();
        let mut settings = vec![("published".to_string(), published)];
        for f in [10.0, 15.0, 20.0] {
            settings.push((
                format!("touch force {f} N"),
                Constants {
                    touch_force: f,
                    ..published
                },
            ));
        }
        for (i, s) in Surface::ALL.iter().enumerate() {
            let [lo, hi] = Material::Wood.against(*s).range;
            for (end, v) in [("low", lo), ("high", hi)] {
                let mut friction = published.friction;
                friction.wood[i] = v;
                settings.push((
                    format!("wood on {} {v} ({end})", s.name()),
                    Constants {
                        friction,
                        ..published
                    },
                ));
            }
        }
        for (end, v) in [
            ("low", HAND_ON_LAMINATE.range[0]),
            ("high", HAND_ON_LAMINATE.range[1]),
        ] {
            let friction = Coefficients {
                hand_on_table: v,
                ..published.friction
            };
            settings.push((
                format!("hand on table {v} ({end})"),
                Constants {
                    friction,
                    ..published
                },
            ));
        }
        settings
    }
}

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

impl World {
    /// A new world with `object`, placed at `placement` or at random from `seed`.
    pub fn new(
        object: ObjectKind,
        seed: u64,
        sample_every: u32,
        placement: Option<Placement>,
    ) -> Result<Self, WorldError> {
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

    // --- Behaviors ---------------------------------------------------------

    fn reset_robot(&mut self, hook: &mut SampleHook<'_>) -> Outcome {
        // Let go first: open away from what the inner faces hold, or close
        // away from what the outer faces press on (a frame's legs); with
        // nothing in the fingers, keep the opening until clear of the object.
        let [l, r] = self.finger_travel();
        let mean = 0.5 * (l + r);
        let s = self.touch.sensors;
        let release = if s[LEFT_INNER] > GRIP_THRESHOLD || s[RIGHT_INNER] > GRIP_THRESHOLD {
            MAX_OPENING / 2.0
        } else if s[LEFT_OUTER] > GRIP_THRESHOLD || s[RIGHT_OUTER] > GRIP_THRESHOLD {
            (mean - RELEASE_CLEARANCE).clamp(0.0, START_OPENING / 2.0)
        } else {
            mean
        };
        let mut end = self.actuate_within(Grip::Hold(release), RELEASE_STEPS, hook);
        // Then rise clear of the object, go home, and set the start opening
        // there, where nothing is in the way.
        let start = robot::start_pose();
        let here = robot::grip_point(&self.cmd);
        let home = robot::grip_point(&start);
        if end != Outcome::TimedOut && here[2] < home[2] - 0.01 {
            end = self.line([here[0], here[1], home[2]], RESET_LIFT_SPEED, None, hook);
        }
        if end != Outcome::TimedOut {
            end = self.joint_move(start, RESET_JOINT_SPEED, hook);
        }
        if end != Outcome::TimedOut {
            end = self.actuate_within(Grip::Hold(START_OPENING / 2.0), RELEASE_STEPS, hook);
        }
        self.roll_offset = 0.0;
        self.pitch_offset = 0.0;
        if end == Outcome::TimedOut {
            return Outcome::TimedOut;
        }
        // At home the hand is high above the table: anything it still
        // touches is the object, which it failed to let go of.
        let [l, r] = self.finger_travel();
        let opening_ok =
            (l - START_OPENING / 2.0).abs() < 0.003 && (r - START_OPENING / 2.0).abs() < 0.003;
        let free = self.touch.channels().iter().all(|&f| f <= TOUCH_THRESHOLD);
        if self.tracking_error() > HOME_ERROR || !opening_ok || !free {
            Outcome::Blocked
        } else {
            Outcome::Completed
        }
    }

    fn rotate_joint(&mut self, joint: usize, delta: f32, hook: &mut SampleHook<'_>) -> Outcome {
        let [lo, hi] = JOINTS[joint].2;
        let wanted = self.cmd[joint] + delta;
        let mut target = self.cmd;
        target[joint] = wanted.clamp(lo, hi);
        let end = self.joint_move(target, JOINT_SPEED, hook);
        if end == Outcome::Completed && target[joint] != wanted {
            Outcome::Blocked
        } else {
            end
        }
    }

    fn touch_object(&mut self, offset: f32, hook: &mut SampleHook<'_>) -> Outcome {
        let pose = *self.bodies()[self.object.body].position();
        let axis = pose.transform_vector(Vector::X);
        let axis_yaw = atan2(axis.y, axis.x);
        let horizontal = Vector::new(cos(axis_yaw), sin(axis_yaw), 0.0);
        let point = pose.translation + horizontal * offset;
        let top = self
            .object_corners()
            .iter()
            .map(|c| c[2])
            .fold(f32::MIN, f32::max);
        let waist = atan2(point.y, point.x);
        let roll = wrap_angle(robot::roll_across(waist, axis_yaw) + self.roll_offset);
        let pitch = core::f32::consts::FRAC_PI_2 + self.pitch_offset;
        let above = top + APPROACH_CLEARANCE;
        // Rise clear of the object before moving across it.
        let here = robot::grip_point(&self.cmd);
        if here[2] < above {
            let end = self.line([here[0], here[1], above], LIFT_SPEED, None, hook);
            if end != Outcome::Completed {
                return end;
            }
        }
        let Ok(target) = robot::solve_ik([point.x, point.y, above], pitch, roll) else {
            return Outcome::Blocked;
        };
        let end = self.joint_move(target, JOINT_SPEED, hook);
        if end != Outcome::Completed {
            return end;
        }
        // Descend: quickly to just above the top, then slowly to the first
        // contact, or until the arm can go no lower.
        let guard = self.guard(false);
        let end = self.line(
            [point.x, point.y, top + SLOW_ZONE],
            APPROACH_SPEED,
            Some(&guard),
            hook,
        );
        if end != Outcome::Completed {
            return end;
        }
        match self.line([point.x, point.y, -0.02], CONTACT_SPEED, Some(&guard), hook) {
            // Reaching below the table top without a touch means the arm was
            // held back by something no sensor felt.
            Outcome::Completed => Outcome::Blocked,
            other => other,
        }
    }

    fn vertical(&mut self, height: f32, guarded: bool, hook: &mut SampleHook<'_>) -> Outcome {
        let here = robot::grip_point(&self.cmd);
        let goal = [here[0], here[1], height];
        if guarded {
            let guard = self.guard(true);
            self.line(goal, APPROACH_SPEED, Some(&guard), hook)
        } else {
            self.line(goal, LIFT_SPEED, None, hook)
        }
    }

    /// Drives the fingers to a held opening for at most `steps` steps: Completed
    /// when they reach it or the steps run out (the caller checks where
    /// they are), TimedOut only past the behavior's time limit.
    fn actuate_within(&mut self, grip: Grip, steps: u32, hook: &mut SampleHook<'_>) -> Outcome {
        let deadline = self.step_deadline;
        self.step_deadline = deadline.min(self.steps_in_behavior + steps);
        self.actuate(grip, hook);
        let timed_out = self.steps_in_behavior >= deadline;
        self.step_deadline = deadline;
        if timed_out {
            Outcome::TimedOut
        } else {
            Outcome::Completed
        }
    }

    // --- Motor schemas -------------------------------------------------------

    /// Drives the joints to `target` along a smooth joint-space path, then
    /// lets them settle.
    fn joint_move(&mut self, target: ArmPose, speed: f32, hook: &mut SampleHook<'_>) -> Outcome {
        let from = self.cmd;
        let span = from
            .iter()
            .zip(&target)
            .map(|(a, b)| (b - a).abs())
            .fold(0.0, f32::max);
        // A smoothstep path peaks at 1.5× its mean speed.
        let steps = ((1.5 * span / speed) / DT).ceil().max(1.0) as u32;
        for i in 1..=steps {
            let t = i as f32 / steps as f32;
            let s = t * t * (3.0 - 2.0 * t);
            for j in 0..5 {
                self.cmd[j] = from[j] + (target[j] - from[j]) * s;
            }
            if let Some(end) = self.guarded_step(None, hook) {
                return end;
            }
        }
        self.settle(None, hook)
    }

    /// Moves the grip point along a straight line to `goal`, keeping the
    /// hand's pitch and roll; with a guard, stops at a touch above it.
    fn line(
        &mut self,
        goal: [f32; 3],
        speed: f32,
        guard: Option<&Guard>,
        hook: &mut SampleHook<'_>,
    ) -> Outcome {
        let pitch = robot::hand_pitch(&self.cmd);
        let roll = self.cmd[WRIST_ROLL];
        let from = robot::grip_point(&self.cmd);
        let d = ((goal[0] - from[0]).powi(2)
            + (goal[1] - from[1]).powi(2)
            + (goal[2] - from[2]).powi(2))
        .sqrt();
        let steps = (d / speed / DT).ceil().max(1.0) as u32;
        for i in 1..=steps {
            let t = i as f32 / steps as f32;
            let p = [
                from[0] + (goal[0] - from[0]) * t,
                from[1] + (goal[1] - from[1]) * t,
                from[2] + (goal[2] - from[2]) * t,
            ];
            match robot::solve_ik(p, pitch, roll) {
                Ok(q) => self.cmd = q,
                Err(IkFailure::OutOfReach | IkFailure::JointLimit(_)) => {
                    return self.settle(guard, hook).min_with(Outcome::Blocked);
                }
            }
            if let Some(end) = self.guarded_step(guard, hook) {
                return end;
            }
        }
        self.settle(guard, hook)
    }

    /// One physics step of a move: TimedOut past the time limit; Touched
    /// when the guard's trigger fires (a touch-object resting on the
    /// object, or backing off from anything else; a lower-arm backing off
    /// from the table); Blocked (stopped where it last pressed within the
    /// bound) when the hand presses past the press bound, except a
    /// lower-arm's press on the object, which holds there as Touched.
    fn guarded_step(
        &mut self,
        guard: Option<&Guard>,
        hook: &mut SampleHook<'_>,
    ) -> Option<Outcome> {
        let press_before = self.press;
        if self.behavior_step(hook) {
            return Some(Outcome::TimedOut);
        }
        if let Some(g) = guard
            && self.touched(g)
        {
            self.hold_here(!g.lower, hook);
            return Some(Outcome::Touched);
        }
        self.peak_press = self.peak_press.max(self.press);
        if self.press > scene::PRESS_BOUND && self.press > press_before {
            if guard.is_some_and(|g| g.lower) && self.on_object > TOUCH_THRESHOLD {
                // lower-arm on the object: hold there, below the bound.
                self.back_within_the_bound();
                self.rest = Some(Rest {
                    depth: 0.0,
                    last: self.on_object,
                    force: scene::LOWER_HOLD,
                });
                // Until the hold has its force, as a move settles.
                for _ in 0..SETTLE_STEPS {
                    if self.behavior_step(hook) || (self.on_object - scene::LOWER_HOLD).abs() < 1.0
                    {
                        break;
                    }
                }
                return Some(Outcome::Touched);
            }
            self.stop_arm(hook);
            return Some(Outcome::Blocked);
        }
        None
    }

    /// Stops the arm where it last pressed within the bound and lets it
    /// rest there (a touch's rest on the object ends).
    fn stop_arm(&mut self, hook: &mut SampleHook<'_>) {
        self.rest = None;
        self.back_within_the_bound();
        for _ in 0..CONTACT_SETTLE_STEPS {
            if self.behavior_step(hook) {
                break;
            }
        }
    }

    /// Puts the arm back, still, at the last pose where it pressed within the
    /// bound, and commands it to stay there.
    fn back_within_the_bound(&mut self) {
        self.q = self.q_within;
        self.qd = [0.0; 5];
        self.cmd = self.q;
        self.pose_links();
    }

    /// A guard for a move starting now: lower-arm's (`lower`) or a touch's.
    fn guard(&self, lower: bool) -> Guard {
        Guard {
            baseline: self.touch,
            lower,
            table_before: self.table_share(),
        }
    }

    /// Holds the targets until the joints settle; Blocked if they stay far
    /// from them.
    fn settle(&mut self, guard: Option<&Guard>, hook: &mut SampleHook<'_>) -> Outcome {
        for _ in 0..SETTLE_STEPS {
            if self.tracking_error() < SETTLE_TOLERANCE {
                break;
            }
            if let Some(end) = self.guarded_step(guard, hook) {
                return end;
            }
        }
        if self.tracking_error() > BLOCKED_ERROR {
            Outcome::Blocked
        } else {
            Outcome::Completed
        }
    }

    /// Drives the fingers; Close ends when both inner sensors fire, Open when
    /// an outer one fires, each after a short squeeze; either ends when the
    /// fingers reach their limit.
    fn actuate(&mut self, grip: Grip, hook: &mut SampleHook<'_>) -> Outcome {
        self.grip = grip;
        let limit = MAX_OPENING / 2.0;
        let mut fired: Option<u32> = None;
        loop {
            if self.behavior_step(hook) {
                return Outcome::TimedOut;
            }
            let [l, r] = self.finger_travel();
            let s = self.touch.sensors;
            if let Some(n) = fired.as_mut() {
                *n += 1;
                if *n >= GRIP_SETTLE_STEPS {
                    return Outcome::Touched;
                }
                continue;
            }
            match grip {
                Grip::Close => {
                    if s[LEFT_INNER] > GRIP_THRESHOLD && s[RIGHT_INNER] > GRIP_THRESHOLD {
                        fired = Some(0);
                    } else if l + r < 0.002 {
                        return Outcome::Completed;
                    }
                }
                Grip::Open => {
                    if s[LEFT_OUTER] > GRIP_THRESHOLD || s[RIGHT_OUTER] > GRIP_THRESHOLD {
                        fired = Some(0);
                    } else if l > limit - 0.001 && r > limit - 0.001 {
                        return Outcome::Completed;
                    }
                }
                Grip::Hold(at) => {
                    if (l - at).abs() < 0.002 && (r - at).abs() < 0.002 {
                        return Outcome::Completed;
                    }
                }
            }
        }
    }

    // --- Physics and sensing -------------------------------------------------

    /// One physics step with the current joint targets.
    fn physics_step(&mut self) {
        self.drive_arm();
        self.drive_gripper();
        self.sets
            .step(&mut self.pipeline, &self.params, &self.hooks);
        self.steps += 1;
        let (touch, press, against_opening, [contact, on_object]) = self.read_touch();
        self.touch = touch;
        self.on_object = on_object;
        self.object_contact = contact;
        self.drive_rest();
        self.table_against_opening = against_opening;
        // The press through the force sensing's low-pass filter.
        self.press += (press - self.press) * DT / (PRESS_FILTER + DT);
        if press <= scene::PRESS_BOUND {
            self.q_within = self.q;
        }
    }

    /// One physics step of the running behavior; records a sample when
    /// due. Returns true when the behavior's time limit has passed.
    fn behavior_step(&mut self, hook: &mut SampleHook<'_>) -> bool {
        self.physics_step();
        self.steps_in_behavior += 1;
        self.since_sample += 1;
        if self.since_sample >= self.sample_every {
            self.since_sample = 0;
            self.push_sample(hook);
        }
        self.steps_in_behavior >= self.step_deadline
    }

    /// Records a sample of the running behavior and shows it to `hook`.
    fn push_sample(&mut self, hook: &mut SampleHook<'_>) {
        let s = self.sample();
        self.recording.push(s);
        hook(self);
    }

    /// Advances the joints one step along the servos' response to their
    /// targets (see [`scene::SERVO_FREQUENCY`]; implicit Euler, stable at any
    /// step), stopping each at its limits, and poses the links there for
    /// the coming step.
    fn drive_arm(&mut self) {
        let w = scene::SERVO_FREQUENCY;
        let (k, c) = (w * w, 2.0 * w);
        self.q_before = self.q;
        self.target = self.rest_target();
        for (j, (_, _, [lo, hi])) in JOINTS.iter().enumerate() {
            let error = self.target[j] - self.q[j];
            if error.abs() < SERVO_STILL && self.qd[j].abs() < SERVO_STILL_SPEED {
                self.q[j] = self.target[j].clamp(*lo, *hi);
                self.qd[j] = 0.0;
                continue;
            }
            let v = (self.qd[j] + DT * k * error) / (1.0 + DT * c + DT * DT * k);
            let q = self.q[j] + DT * v;
            let limited = q.clamp(*lo, *hi);
            self.qd[j] = if limited == q { v } else { 0.0 };
            self.q[j] = limited;
        }
        if self.q != self.q_before {
            self.pose_links();
        }
    }

    /// The servos' target: the commanded pose, lowered by a rest's depth
    /// (the hand's pitch and roll kept).
    fn rest_target(&self) -> ArmPose {
        match self.rest {
            Some(r) if r.depth != 0.0 => {
                let p = robot::grip_point(&self.cmd);
                robot::solve_ik(
                    [p[0], p[1], p[2] - r.depth],
                    self.cmd_pitch(),
                    self.cmd[WRIST_ROLL],
                )
                .unwrap_or(self.cmd)
            }
            _ => self.cmd,
        }
    }

    /// Adjusts a rest's depth for the next step so that the hand's press
    /// on the object approaches the rest's force, by the squeeze's law
    /// (the force of a contact pressed in grows with how far it is pressed,
    /// [`World::grip_growth`] a metre, so first undo the last step's
    /// growth, then close a fixed share of the gap), at most the slow
    /// descent's speed a step, within [`scene::REST_REACH`] below where the
    /// touch stopped and never further down while a hand part is on the
    /// table.
    fn drive_rest(&mut self) {
        let Some(mut r) = self.rest else {
            return;
        };
        // (A rest's descent is the schema's, not a move: it is never
        // stopped, only bounded by its reach and the table.)
        let now = self.on_object;
        let press = ((r.force - now) * scene::GRIP_RESPONSE - (now - r.last)) / self.grip_growth();
        let step = CONTACT_SPEED * DT;
        let mut depth = r.depth + press.clamp(-step, step);
        if self.table_share() > TOUCH_THRESHOLD {
            // The table bears on the hand: no deeper.
            depth = depth.min(r.depth);
        }
        r.depth = depth.clamp(-BACK_OFF, scene::REST_REACH);
        r.last = now;
        self.rest = Some(r);
    }

    /// What the table bears on the hand (N): its contacts beyond the object's.
    fn table_share(&self) -> f32 {
        (self.touch.total() - self.object_contact).max(0.0)
    }

    /// Ends a rest, the hand staying where the rest had it.
    fn end_rest(&mut self) {
        if self.rest.take().is_some() {
            self.cmd = self.q;
            self.target = self.q;
        }
    }

    /// Sets the links' next kinematic poses from the joints.
    fn pose_links(&mut self) {
        for (h, pose) in self.arm.links.iter().zip(scene::link_poses(&self.q)) {
            self.sets.bodies[*h].set_next_kinematic_position(pose);
        }
    }

    /// How fast the contact force on a finger pressed into the object grows
    /// per metre pressed, per step (N/m): proportional to the object's mass
    /// ([`scene::GRIP_GROWTH_PER_KG`]).
    fn grip_growth(&self) -> f32 {
        scene::GRIP_GROWTH_PER_KG * self.bodies()[self.object.body].mass()
    }

    /// Moves the coupled fingers for the next step, from the forces of the
    /// last: at [`scene::FINGER_SPEED`] with nothing in the way (or one
    /// finger pushing under the force bound); with both faces on what they
    /// squeeze, so that the squeeze approaches [`scene::GRIP_FORCE`]; holding
    /// an opening, towards it without passing the force bound; and, in every
    /// mode, giving way to a push along the travel past the force bound.
    fn drive_gripper(&mut self) {
        let s = self.touch.sensors;
        let inner = 0.5 * (s[LEFT_INNER] + s[RIGHT_INNER]);
        let outer = 0.5 * (s[LEFT_OUTER] + s[RIGHT_OUTER]);
        let [last_in, last_out] = std::mem::replace(&mut self.last_squeeze, [inner, outer]);
        // Closing (opening) squeezes once both inner (outer) faces touch;
        // until then the finger that touches pushes what it touches along,
        // as far as the force bound lets it.
        let both = |a: f32, b: f32| a > 0.0 && b > 0.0;
        let pinched = both(s[LEFT_INNER], s[RIGHT_INNER]);
        let spread = both(s[LEFT_OUTER], s[RIGHT_OUTER]);
        let pushing_in = s[LEFT_INNER].max(s[RIGHT_INNER]);
        let pushing_out = s[LEFT_OUTER].max(s[RIGHT_OUTER]);
        let step = scene::FINGER_SPEED * DT;
        // How much further to press (m) for the squeeze to go from `now`
        // towards `target` by a fixed share a step: the contact force of a
        // finger pressed in grows with how far it is pressed in (and stops
        // where it is not), so first undo the last step's growth.
        let growth = self.grip_growth();
        let press = |now: f32, before: f32, target: f32| {
            ((target - now) * scene::GRIP_RESPONSE - (now - before)) / growth
        };
        // Squeezing, the loop presses towards the squeeze's target (its
        // sign: which way is into what is squeezed, positive opens).
        let squeezing = match self.grip {
            Grip::Close if pinched => Some((inner, last_in, -1.0)),
            Grip::Open if spread => Some((outer, last_out, 1.0)),
            _ => None,
        };
        if squeezing.is_none() {
            self.squeeze_loop.reset();
        }
        // Positive opens.
        let dx = match self.grip {
            _ if squeezing.is_some() => {
                let (now, before, into) = squeezing.unwrap_or_default();
                let p = self.squeeze_loop.press(
                    now,
                    before,
                    scene::GRIP_FORCE,
                    scene::GRIP_RESPONSE,
                    growth,
                    step,
                );
                into * p
            }
            Grip::Close if pushing_in < scene::FINGER_MAX_FORCE => -step,
            Grip::Open if pushing_out < scene::FINGER_MAX_FORCE => step,
            Grip::Close | Grip::Open => 0.0,
            Grip::Hold(at) => {
                let mut dx = (at - self.finger).clamp(-step, step);
                if dx < 0.0 && inner > 0.0 {
                    dx = dx.max(-press(inner, last_in, scene::FINGER_MAX_FORCE));
                }
                if dx > 0.0 && outer > 0.0 {
                    dx = dx.min(press(outer, last_out, scene::FINGER_MAX_FORCE));
                }
                dx
            }
        };
        // Whatever the fingers are doing, the gripper gives way to a push
        // along its travel (the arm pressing a finger into something) once
        // it passes the force bound: the push, per finger, is the mean of the
        // inner faces' forces less that of the outer faces' (positive opens).
        let push = inner - outer;
        let push_before = last_in - last_out;
        let dx = if push > scene::FINGER_MAX_FORCE {
            dx.max(-press(push, push_before, scene::FINGER_MAX_FORCE))
        } else if push < -scene::FINGER_MAX_FORCE {
            dx.min(press(-push, -push_before, scene::FINGER_MAX_FORCE))
        } else {
            dx
        };
        // A finger driven into the table stalls at the force bound, as
        // against anything else.
        let [l, r] = self.table_against_opening;
        let stalled = (dx > 0.0 && l.max(r) >= scene::FINGER_MAX_FORCE)
            || (dx < 0.0 && (-l).max(-r) >= scene::FINGER_MAX_FORCE);
        let dx = if stalled { 0.0 } else { dx };
        let dx = if dx.abs() < scene::FINGER_STILL {
            0.0
        } else {
            dx.clamp(-step, step)
        };
        let travel = (self.finger + dx).clamp(0.0, MAX_OPENING / 2.0);
        if let Some((_, _, into)) = squeezing {
            self.squeeze_loop.pressed(into * (travel - self.finger));
        }
        if travel != self.finger {
            self.finger = travel;
            for (i, &fc) in self.arm.finger_colliders.iter().enumerate() {
                self.sets.colliders[fc].set_position_wrt_parent(scene::finger_pose(i, travel));
            }
        }
    }

    /// The pose of `link`'s frame in the world (a finger's: the hand's moved
    /// by the finger's travel).
    fn link_pose(&self, link: Link) -> Pose {
        let body = *self.bodies()[self.arm.body(link)].position();
        match link {
            Link::LeftFinger => body * scene::finger_frame(LEFT_FINGER, self.finger),
            Link::RightFinger => body * scene::finger_frame(robot::RIGHT_FINGER, self.finger),
            _ => body,
        }
    }

    /// The hand's contact forces after a step, and the press on it: the
    /// object's contacts from the solver's impulses, the table's from the
    /// hand colliders' depth below the table top ([`scene::TABLE_STIFFNESS`]).
    /// The press is the largest force on any part of the hand but the faces
    /// the gripper squeezes with (the inner faces closing, the outer ones
    /// opening), and, while the hand touches the object, how much more than
    /// its weight the object bears on the table.
    fn read_touch(&self) -> (Touch, f32, [f32; 2], [f32; 2]) {
        let mut t = Touch::default();
        let hand = *self.bodies()[self.arm.body(Link::Hand)].position();
        let y = hand.transform_vector(Vector::Y);
        let x = hand.transform_vector(Vector::X);
        let np = &self.sets.narrow_phase;
        // Where a force on finger `i` along `n` (from the finger to what it
        // touches, world frame) is felt.
        let feel = |t: &mut Touch, i: usize, n: Vector, f: f32| {
            // Inner faces look towards the other finger.
            let inner = if i == LEFT_FINGER { -y } else { y };
            let along = n.dot(inner);
            if along > 0.5 {
                t.sensors[INNER_SENSORS[i]] += f;
            } else if along < -0.5 {
                t.sensors[OUTER_SENSORS[i]] += f;
            } else if n.dot(x) > 0.5 {
                t.tips[i] += f;
            } else {
                t.edges += f;
            }
        };
        for (i, &fc) in self.arm.finger_colliders.iter().enumerate() {
            for pair in np.contact_pairs_with(fc) {
                for m in pair.solver_manifolds() {
                    let impulse: f32 = m.points.iter().map(|p| p.data.impulse).sum();
                    if impulse <= 0.0 {
                        continue;
                    }
                    // The manifold normal points from collider 1 to collider 2;
                    // turn it to point from the finger to what it touches.
                    let n = if pair.collider1 == fc {
                        m.data.normal
                    } else {
                        -m.data.normal
                    };
                    feel(&mut t, i, n, impulse / DT);
                }
            }
        }
        for pair in np.contact_pairs_with(self.arm.palm) {
            for m in pair.solver_manifolds() {
                let impulse: f32 = m.points.iter().map(|p| p.data.impulse).sum();
                t.sensors[PALM] += impulse.max(0.0) / DT;
            }
        }
        let object_force = t.total();
        let object_press = t.sensors[PALM] + t.tips[0] + t.tips[1] + t.edges;
        let on_object = object_force > 0.0;
        // The table, where a hand collider reaches below its top; and how
        // hard it resists each finger opening (negative: closing).
        let mut against_opening = [0.0; 2];
        if hand.translation.z < TABLE_REACH {
            let down = Vector::NEG_Z;
            let [fl, ft, fw] = robot::FINGER_SIZE;
            for i in [LEFT_FINGER, robot::RIGHT_FINGER] {
                let pose = hand * scene::finger_pose(i, self.finger);
                let depth = depth_below_table(pose, [fl / 2.0, ft / 2.0, fw / 2.0]);
                if depth > 0.0 {
                    let f = scene::TABLE_STIFFNESS * depth;
                    feel(&mut t, i, down, f);
                    // The table resists a finger that travels into it with
                    // the normal force's share along the travel and the
                    // friction of sliding along its top.
                    let outward = if i == LEFT_FINGER { y } else { -y };
                    let c = down.dot(outward);
                    let friction = self.hooks.table.hand_on_table * (1.0 - c * c).max(0.0).sqrt();
                    against_opening[i] = f * (c + c.signum() * friction);
                }
            }
            let palm = hand * Pose::from_translation(Vector::from(scene::PALM_CENTRE));
            t.sensors[PALM] += scene::TABLE_STIFFNESS * depth_below_table(palm, scene::PALM_HALF);
        }
        // The press.
        let s = t.sensors;
        let (inner, outer) = match self.grip {
            Grip::Close => (0.0, s[LEFT_OUTER].max(s[RIGHT_OUTER])),
            Grip::Open => (s[LEFT_INNER].max(s[RIGHT_INNER]), 0.0),
            Grip::Hold(_) => (
                s[LEFT_INNER].max(s[RIGHT_INNER]),
                s[LEFT_OUTER].max(s[RIGHT_OUTER]),
            ),
        };
        let mut press = [s[PALM], t.tips[0], t.tips[1], t.edges, inner, outer]
            .into_iter()
            .fold(0.0, f32::max);
        if on_object {
            let body = &self.bodies()[self.object.body];
            let weight = body.mass() * scene::GRAVITY;
            let mut on_table = 0.0;
            for pair in np.contact_pairs_with(self.arm.table) {
                for m in pair.solver_manifolds() {
                    let impulse: f32 = m.points.iter().map(|p| p.data.impulse).sum();
                    on_table += impulse.max(0.0) / DT;
                }
            }
            press = press.max(on_table - weight);
        }
        (t, press, against_opening, [object_force, object_press])
    }

    /// Whether the guard's trigger fires: some hand contact rose above its
    /// level at the start of the move; for a lower-arm's guard, only while
    /// the hand touches nothing but the table (on the object it goes on
    /// pressing, up to the press bound).
    fn touched(&self, guard: &Guard) -> bool {
        if guard.lower {
            return self.table_share() > TOUCH_THRESHOLD + 1.25 * guard.table_before;
        }
        self.touch
            .channels()
            .iter()
            .zip(guard.baseline.channels())
            .any(|(now, before)| *now > TOUCH_THRESHOLD + 1.25 * before)
    }

    /// Stops at a contact; with `rest` and a press on the object, rests on
    /// it with the touch force from the measured pose; otherwise the targets
    /// become the measured pose raised by [`BACK_OFF`] (off the table, or
    /// what a lower-arm met). Then lets the arm settle there.
    fn hold_here(&mut self, rest: bool, hook: &mut SampleHook<'_>) {
        let q = self.measured_joints();
        if rest && self.on_object > TOUCH_THRESHOLD {
            // On the object: rest on it where the touch stopped.
            self.cmd = q;
            self.rest = Some(Rest {
                depth: 0.0,
                last: self.on_object,
                force: self.touch_force,
            });
        } else {
            let p = robot::grip_point(&q);
            self.cmd = robot::solve_ik(
                [p[0], p[1], p[2] + BACK_OFF],
                self.cmd_pitch(),
                self.cmd[WRIST_ROLL],
            )
            .unwrap_or(q);
        }
        for _ in 0..CONTACT_SETTLE_STEPS {
            if self.behavior_step(hook) {
                break;
            }
        }
    }

    fn cmd_pitch(&self) -> f32 {
        robot::hand_pitch(&self.cmd)
    }

    fn sample(&self) -> Sample {
        Sample {
            observation: self.observe(),
            truth: self.truth(),
        }
    }

    fn tracking_error(&self) -> f32 {
        self.measured_joints()
            .iter()
            .zip(self.target)
            .map(|(q, c)| (q - c).abs())
            .fold(0.0, f32::max)
    }

    /// Arm joint positions (rad), where the servos hold them.
    pub fn measured_joints(&self) -> ArmPose {
        self.q
    }

    fn finger_travel(&self) -> [f32; 2] {
        [self.finger; 2]
    }

    /// The object's speed: linear (m/s) plus a tenth of angular (rad/s).
    pub fn object_speed(&self) -> f32 {
        let b = &self.bodies()[self.object.body];
        b.linvel().length() + 0.1 * b.angvel().length()
    }

    fn check_finite(&mut self) {
        let finite = self
            .sets
            .bodies
            .iter()
            .all(|(_, b)| b.translation().is_finite() && b.rotation().is_finite());
        if !finite {
            self.diverged = true;
        }
    }

    fn bodies(&self) -> &RigidBodySet {
        &self.sets.bodies
    }

    fn random_placement(&mut self) -> Placement {
        let [r0, r1] = PLACEMENT_DISTANCE;
        let r = r0 as f64 + (r1 - r0) as f64 * self.rng.random::<f64>();
        let bearing = PLACEMENT_BEARING as f64 * (2.0 * self.rng.random::<f64>() - 1.0);
        let yaw = core::f64::consts::PI * (2.0 * self.rng.random::<f64>() - 1.0);
        let (b, r) = (bearing as f32, r as f32);
        Placement {
            x: (r * cos(b)) as f64,
            y: (r * sin(b)) as f64,
            yaw,
        }
    }
}

/// The object's corners' spread relative to the hand, from the simulator's
/// own poses: the mean over corners of the RMS distance of each corner from
/// its mean position in the hand frame, over the samples (m). The invariant
/// I1 of the paper, computed from the truth instead of perception.
pub fn hand_frame_spread(samples: &[Sample], object: ObjectKind) -> f32 {
    let local = object.local_corners();
    let per_sample: Vec<Vec<Vector>> = samples
        .iter()
        .map(|s| {
            let t = &s.truth;
            let hand = Pose::from_parts(
                Vector::from(t.hand_position),
                Rotation::from_array(t.hand_rotation),
            );
            let obj = Pose::from_parts(
                Vector::from(t.object_position),
                Rotation::from_array(t.object_rotation),
            );
            local
                .iter()
                .map(|c| hand.inverse_transform_point(obj.transform_point(Vector::from(*c))))
                .collect()
        })
        .collect();
    let n = per_sample.len() as f32;
    let mut total = 0.0;
    for i in 0..local.len() {
        let mean = per_sample.iter().fold(Vector::ZERO, |a, s| a + s[i]) / n;
        let var: f32 = per_sample
            .iter()
            .map(|s| (s[i] - mean).length_squared())
            .sum::<f32>()
            / n;
        total += var.sqrt();
    }
    total / local.len() as f32
}

/// Above this height of the wrist pitch axis (m), no part of the hand can
/// reach the table top: the fingertips are 14 cm from it, the palm's corners
/// nearer.
const TABLE_REACH: f32 = 0.16;

/// How deep the box of half-extents `half` at `pose` (world frame) reaches
/// below the table top (m; 0 where it is above it or off the table).
fn depth_below_table(pose: Pose, half: [f32; 3]) -> f32 {
    let [x0, x1] = [
        scene::TABLE_CENTRE_X - scene::TABLE_HALF[0],
        scene::TABLE_CENTRE_X + scene::TABLE_HALF[0],
    ];
    let mut depth = 0.0f32;
    for corner in 0..8 {
        let sign = |bit: u32| if corner & bit == 0 { -1.0 } else { 1.0 };
        let local = Vector::new(sign(1) * half[0], sign(2) * half[1], sign(4) * half[2]);
        let p = pose.transform_point(local);
        if p.z < 0.0 && (x0..=x1).contains(&p.x) && p.y.abs() <= scene::TABLE_HALF[1] {
            depth = depth.max(-p.z);
        }
    }
    depth
}

fn camera(p: Vector) -> [f32; 3] {
    clamp_camera_point(world_to_camera(p.into()))
}

fn check_sample_every(every: u32) -> Result<u32, WorldError> {
    match every {
        0 => Ok(DEFAULT_SAMPLE_EVERY),
        1..=MAX_SAMPLE_EVERY => Ok(every),
        _ => Err(WorldError::SampleEvery(every)),
    }
}

/// Checks an explicit placement against the reachable zone.
pub fn validate_placement(p: Placement) -> Result<(), WorldError> {
    let fail = |reason| WorldError::Placement {
        x: p.x,
        y: p.y,
        yaw: p.yaw,
        reason,
    };
    if !(p.x.is_finite() && p.y.is_finite() && p.yaw.is_finite()) {
        return Err(fail("not finite"));
    }
    let r = (p.x * p.x + p.y * p.y).sqrt() as f32;
    if !(REACH_DISTANCE[0]..=REACH_DISTANCE[1]).contains(&r) {
        return Err(fail("distance from the waist axis out of range"));
    }
    if atan2(p.y as f32, p.x as f32).abs() > REACH_BEARING {
        return Err(fail("bearing out of range"));
    }
    Ok(())
}

/// The pose at which `kind` rests on the table at `placement`: its main axis
/// at the given yaw; level, or for objects that rest on an end
/// ([`ObjectSpec::rests_on_end`](crate::catalogue::ObjectSpec)) tilted about
/// `v` until the end at −u reaches the table; its lowest corner 0.5 mm above
/// the table. Physics then settles it from there.
pub fn rest_pose(kind: ObjectKind, placement: Placement) -> Pose {
    let corners = kind.local_corners();
    let end_u = corners.iter().map(|c| c[0]).fold(f32::MAX, f32::min);
    // Height of a corner for a tilt t about v (negative t lowers −u).
    let z = |p: &[f32; 3], t: f32| -p[0] * sin(t) + p[2] * cos(t);
    let lowest = |t: f32, at_end: bool| {
        corners
            .iter()
            .filter(|c| (c[0] - end_u).abs() < 1e-6 || !at_end)
            .map(|c| z(c, t))
            .fold(f32::MAX, f32::min)
    };
    let mut tilt = 0.0f32;
    if kind.spec().rests_on_end {
        while tilt > -0.6 && lowest(tilt, true) > lowest(tilt, false) + 1e-5 {
            tilt -= 0.0005;
        }
    }
    // Any finite yaw is a turn: one past a full turn is brought within it
    // first (as f32, a yaw past 3.4e38 would be infinite).
    let yaw = if placement.yaw.abs() > std::f64::consts::TAU {
        placement.yaw.rem_euclid(std::f64::consts::TAU)
    } else {
        placement.yaw
    };
    let rotation = Rotation::from_rotation_z(yaw as f32) * Rotation::from_rotation_y(tilt);
    Pose::from_parts(
        Vector::new(
            placement.x as f32,
            placement.y as f32,
            -lowest(tilt, false) + 0.0005,
        ),
        rotation,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fingers' travel after one drive of the gripper in `grip`, from a
    /// travel of 2 cm, with the faces' forces `now` after `before` (left
    /// inner, left outer, right inner, right outer).
    fn driven(grip: Grip, before: [f32; 4], now: [f32; 4]) -> f32 {
        let mut w = World::new(ObjectKind::Stick, 1, 0, None).expect("a world");
        w.finger = 0.02;
        w.grip = grip;
        let [li, lo, ri, ro] = before;
        w.last_squeeze = [0.5 * (li + ri), 0.5 * (lo + ro)];
        let [li, lo, ri, ro] = now;
        w.touch.sensors = [0.0; 5];
        for (i, f) in [
            (LEFT_INNER, li),
            (LEFT_OUTER, lo),
            (RIGHT_INNER, ri),
            (RIGHT_OUTER, ro),
        ] {
            w.touch.sensors[i] = f;
        }
        w.drive_gripper();
        w.finger
    }

    #[test]
    fn joints_driven_past_their_limits_stop_at_them() {
        for (joint, over) in [(robot::WAIST, 0.5), (robot::WRIST_ROLL, -0.5)] {
            let mut w = World::new(ObjectKind::Stick, 1, 0, None).expect("a world");
            let [lo, hi] = JOINTS[joint].2;
            let limit = if over > 0.0 { hi } else { lo };
            w.cmd[joint] = limit + over;
            w.advance(600);
            assert_eq!(w.measured_joints()[joint], limit, "{}", JOINTS[joint].1);
            // And it leaves the limit again when driven back.
            w.cmd[joint] = 0.0;
            w.advance(600);
            assert!(w.measured_joints()[joint].abs() < 0.02);
        }
    }

    #[test]
    fn the_servos_follow_their_targets_without_overshoot_and_pose_the_links() {
        // A 0.1 rad step: the critically damped response reaches it without
        // overshoot and rests there; the hand's body is where the closed-form
        // kinematics puts it.
        let mut w = World::new(ObjectKind::Stick, 1, 0, None).expect("a world");
        let start = w.measured_joints();
        w.cmd[robot::ELBOW] += 0.1;
        let mut peak = 0.0f32;
        for _ in 0..200 {
            w.advance(1);
            peak = peak.max(w.measured_joints()[robot::ELBOW] - start[robot::ELBOW]);
        }
        assert!(peak <= 0.1 + 1e-6, "overshoot to {peak}");
        assert_eq!(w.measured_joints(), w.cmd);
        let hand = *w.bodies()[w.arm.body(Link::Hand)].position();
        let expected = scene::link_poses(&w.cmd)[Link::Hand as usize];
        assert!((hand.translation - expected.translation).length() < 1e-6);
    }

    #[test]
    fn the_gripper_travels_pushes_squeezes_and_gives_way_as_its_law_says() {
        let step = scene::FINGER_SPEED * DT;
        let none = [0.0; 4];
        let close = |b, n| driven(Grip::Close, b, n) - 0.02;
        let open = |b, n| driven(Grip::Open, b, n) - 0.02;
        let hold = |b, n| driven(Grip::Hold(0.02), b, n) - 0.02;
        let near = |a: f32, b: f32| (a - b).abs() < 1e-7;
        // Free travel at full speed; one finger pushes along under the bound
        // and stops at it.
        assert!(near(close(none, none), -step));
        assert!(near(open(none, none), step));
        assert!(near(close(none, [10.0, 0.0, 0.0, 0.0]), -step));
        assert!(near(close(none, [31.0, 0.0, 0.0, 0.0]), 0.0));
        assert!(near(open(none, [0.0, 0.0, 0.0, 31.0]), 0.0));
        // Both faces on: the squeeze goes a fifth of the way to 26 N, after
        // undoing the last step's growth; at 26 N and steady it stays put.
        let growth = World::new(ObjectKind::Stick, 1, 0, None)
            .expect("a world")
            .grip_growth();
        let squeeze = 6.0 * scene::GRIP_RESPONSE / growth;
        let both = |f: f32| [f, 0.0, f, 0.0];
        assert!(near(close(both(20.0), both(20.0)), -squeeze));
        assert!(near(close(both(26.0), both(26.0)), 0.0));
        assert!(close(both(20.0), both(24.0)) > -squeeze, "growth is undone");
        // Holding still, a push within the bound is borne; past it, the
        // gripper gives way in the direction of the push, in both modes.
        let outer = |f: f32| [0.0, f, 0.0, f];
        assert!(near(hold(outer(25.0), outer(25.0)), 0.0));
        let give = 10.0 * scene::GRIP_RESPONSE / growth;
        assert!(near(hold(outer(40.0), outer(40.0)), -give));
        assert!(near(hold(both(40.0), both(40.0)), give));
        // Closing or opening, a finger pushed alone past 60 N (where the
        // mode itself would stand still, at its bound) gives way too.
        assert!(close(none, [70.0, 0.0, 0.0, 0.0]) > 0.0);
        assert!(open(none, [0.0, 70.0, 0.0, 0.0]) < 0.0);
        // One finger pushed alone counts half: 60 N is the bound's mean.
        assert!(near(hold(none, [0.0, 55.0, 0.0, 0.0]), 0.0));
        assert!(hold(none, [0.0, 70.0, 0.0, 0.0]) < 0.0);
        // A closed gripper has nowhere to give way to.
        let mut w = World::new(ObjectKind::Stick, 1, 0, None).expect("a world");
        w.finger = 0.0;
        w.grip = Grip::Hold(0.0);
        w.touch.sensors[LEFT_OUTER] = 100.0;
        w.touch.sensors[RIGHT_OUTER] = 100.0;
        w.drive_gripper();
        assert_eq!(w.finger, 0.0);
    }

    #[test]
    fn level_objects_rest_level_and_the_mallet_tilts() {
        let p = Placement {
            x: 0.3,
            y: 0.0,
            yaw: 0.0,
        };
        for kind in ObjectKind::ALL {
            let pose = rest_pose(kind, p);
            let tilted = (pose.rotation.to_scaled_axis().length()) > 0.01;
            let expect = kind == ObjectKind::Mallet;
            assert_eq!(tilted, expect, "{kind}");
        }
    }

    #[test]
    fn bad_placements_and_sampling_rates_are_refused() {
        let bad = [
            (f64::NAN, 0.0, 0.0),
            (0.9, 0.0, 0.0),
            (-0.3, 0.0, 0.0),
            (0.3, 0.0, f64::INFINITY),
        ];
        for (x, y, yaw) in bad {
            let err = World::new(ObjectKind::Stick, 1, 0, Some(Placement { x, y, yaw }));
            assert!(
                matches!(err, Err(WorldError::Placement { .. })),
                "{x} {y} {yaw}"
            );
        }
        assert!(matches!(
            World::new(ObjectKind::Stick, 1, 5000, None),
            Err(WorldError::SampleEvery(5000))
        ));
    }

    #[test]
    fn any_finite_yaw_is_a_turn_even_one_too_big_for_f32() {
        let at = |yaw: f64| {
            let w = World::new(
                ObjectKind::Stick,
                1,
                0,
                Some(Placement {
                    x: 0.3,
                    y: 0.0,
                    yaw,
                }),
            )
            .unwrap();
            w.observe().flat()
        };
        let huge = at(1e300);
        assert!(huge.iter().all(|v| v.is_finite()));
        assert_eq!(huge, at(1e300_f64.rem_euclid(std::f64::consts::TAU)));
        assert_eq!(at(0.5), at(0.5));
    }
}
