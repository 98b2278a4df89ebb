//! The scene as plain functions: the table, the arm as kinematic links, an
//! object. The world, the tests and the benchmarks all build it here.

use rapier3d::prelude::*;

use crate::catalogue::ObjectKind;
use crate::materials::{MaterialHooks, Surface, Tag};
use crate::robot::{
    ArmPose, ELBOW, FINGER_SIZE, FOREARM, LEFT_FINGER, Link, PALM_OFFSET, RIGHT_FINGER, SHOULDER,
    SHOULDER_HEIGHT, UPPER_ARM, WAIST, WRIST_PITCH, WRIST_ROLL,
};

/// Physics time step (s): 200 Hz, as in the paper.
pub const DT: f32 = 0.005;
/// Gravity (m/s²), along −z.
pub const GRAVITY: f32 = 9.81;

/// Constraint solver iterations per step. rapier makes each one a substep.
/// With the contact and grip settings below one keeps every grasp the
/// physics tests pin (bench/README.md gives the margins over 48 placements).
pub const SOLVER_ITERATIONS: usize = 1;
/// Internal stabilization iterations (rapier's default is 1).
pub const STABILIZATION_ITERATIONS: usize = 0;

/// Penetration the contact solver leaves uncorrected (m).
pub const ALLOWED_PENETRATION: f32 = 0.0005;

/// How close two colliders come before their contacts enter the solver (m).
/// rapier's default, 2 cm, keeps every arm link within 2 cm of the object in
/// the solver. 5 mm is about what the hand moves in a step at its fastest
/// (h0's move home, high above the table) and 25 times what it moves in a
/// touch's last centimetres.
pub const PREDICTION_DISTANCE: f32 = 0.005;

/// Natural frequency of the contact constraints between moving bodies (Hz):
/// the hand (its fingers included) and the object. 60 Hz at the 5 ms substep
/// (ω·dt ≈ 1.9) holds a grasp more firmly than 100 Hz (ω·dt ≈ 3.1, past
/// what one substep resolves), which let an object lifted near its end turn
/// in the hand.
pub const CONTACT_FREQUENCY: f32 = 60.0;
/// Natural frequency of the contacts with the table and the floor (Hz),
/// half of rapier's default: at one substep its 60 Hz rocked the spindle
/// off its flange (a 2.4 cm tilt) instead of letting it settle level.
pub const TABLE_CONTACT_FREQUENCY: f32 = 30.0;
/// Damping ratio of every contact constraint, between moving bodies and with
/// the table (rapier's default).
pub const CONTACT_DAMPING_RATIO: f32 = 10.0;

/// The arm is stiff, as the position-servoed CRS A251 is: its links are
/// kinematic bodies that follow the joint trajectories the motor schemas
/// command, whatever pushes on them, and nothing the size of these objects
/// deflects them. The joints follow their commands through the servo's
/// closed-loop response, a critically damped second-order system of this
/// natural frequency (rad/s): the response of the position motors the arm
/// had before it was made stiff (stiffness 1e4 s⁻², damping 200 s⁻¹),
/// without their sag under load. A joint's motion does not depend on what
/// it touches: the behaviors stop the arm when the hand presses past
/// [`PRESS_BOUND`].
pub const SERVO_FREQUENCY: f32 = 100.0;
/// How the arm is modelled, as `GetSpec` publishes it.
pub const ARM_MODEL: &str = "stiff: kinematic links posed from position servos";
/// The press bound (N): no contact force on the hand, nor that of a held
/// object pressed onto the table, may pass it while the arm moves; a move
/// that would press harder stops where it last pressed within it and ends
/// BLOCKED. A grasp's squeeze is bounded by the gripper itself
/// ([`FINGER_MAX_FORCE`]).
pub const PRESS_BOUND: f32 = 40.0;
/// Stiffness of the table top under the hand (N/m). A kinematic hand and the
/// fixed table exchange no solver forces, so the world finds their contacts
/// geometrically: each hand collider's deepest corner below the table top
/// reads this stiffness times its depth on the sensor (or fingertip) that
/// faces the table. 1e5 N/m (100 N per mm) is the order of a padded
/// fingertip's contact stiffness (rubber pads of a few mm, Young's modulus
/// of a few MPa, over a square centimetre), far softer than the laminate.
pub const TABLE_STIFFNESS: f32 = 1.0e5;
/// The gripper is a parallel gripper whose two fingers are coupled, as a
/// linkage couples them: one coordinate, each finger's travel from the hand's
/// midplane, that the world drives itself. The fingers are colliders of the
/// hand's body, moved along its y axis. Closing squeezes with this force
/// (N), the mean of the two inner faces' contact forces; opening presses
/// outward with it on the outer faces.
pub const GRIP_FORCE: f32 = 26.0;
/// The force bound (N): holding an opening, the fingers stop before the mean
/// of the two faces' forces passes it; one finger that pushes something along
/// before its twin touches stops at it; and in every mode the gripper gives
/// way to a push along its travel past it (the arm pressing a finger into
/// something): the mean of the inner faces' forces less that of the outer
/// faces', as a linkage sums them.
pub const FINGER_MAX_FORCE: f32 = 30.0;
/// Finger speed with nothing in the way (m/s).
pub const FINGER_SPEED: f32 = 0.1;
/// How fast the contact force of a finger pressed into what it holds grows,
/// per metre pressed in beyond where the force stays as it is, per kilogram
/// of the object (N a step per m per kg). Against a kinematic finger rapier's
/// soft contact corrects a penetration with an impulse proportional to the
/// object's effective mass, so the growth is proportional to the mass; the
/// constant is measured with the solver settings below (bench/README.md,
/// the squeeze across masses); other settings need it measured again.
pub const GRIP_GROWTH_PER_KG: f32 = 48_000.0;
/// The share of the gap between the squeeze and its target that the gripper
/// closes a step.
pub const GRIP_RESPONSE: f32 = 0.2;
/// The force a touch-object rests on the object with (N), docs/world.md: the
/// largest the arm's guarded stop leaves on an object when it does not back
/// off, measured over touch-object at −10, 0 and +10 on the seven objects,
/// eight placements each (4.8 N on the h-frame's crossbar, 4.3 N on the
/// dumbbell's blocks, 1.4 N on the spindle's flange, 0.1–1.2 N on the beam),
/// rounded up: resting, the hand presses as hard as an unregulated stop
/// might, no harder.
pub const TOUCH_FORCE: f32 = 5.0;
/// The force a lower-arm holds on the object it pressed to the press bound
/// (N): 90 % of the bound, so that the hold's ripple (under ±1.5 N) stays
/// under it.
pub const LOWER_HOLD: f32 = 0.9 * PRESS_BOUND;
/// How far below where its touch stopped a resting hand may press to keep
/// [`TOUCH_FORCE`] (m): a contact lost (the fingertips swept off the
/// object's edge) is sought this far down, no farther.
pub const REST_REACH: f32 = 0.01;
/// A finger move smaller than this is not made (m): it would only cost the
/// broad phase an update.
pub const FINGER_STILL: f32 = 2.0e-6;

/// Table top: x from −0.2 to 0.8 m, y from −0.6 to 0.6 m, at z = 0.
pub const TABLE_HALF: [f32; 2] = [0.5, 0.6];
/// Centre of the table top in x (m).
pub const TABLE_CENTRE_X: f32 = 0.3;
/// Height of the floor under the table (m).
pub const FLOOR_HEIGHT: f32 = -0.75;

const G_TABLE: Group = Group::GROUP_1;
const G_ARM: Group = Group::GROUP_2;
const G_HAND: Group = Group::GROUP_3;
const G_OBJECT: Group = Group::GROUP_4;

fn groups(member: Group, filter: Group) -> InteractionGroups {
    InteractionGroups::new(member, filter, InteractionTestMode::And)
}

/// Every set rapier steps, cloned as one to snapshot and restore a world.
#[derive(Clone)]
pub struct PhysicsSets {
    /// Rigid bodies.
    pub bodies: RigidBodySet,
    /// Colliders.
    pub colliders: ColliderSet,
    /// Impulse joints (none in this scene).
    pub impulse_joints: ImpulseJointSet,
    /// Multibody joints (none in this scene: the arm is kinematic).
    pub multibody_joints: MultibodyJointSet,
    /// Islands.
    pub islands: IslandManager,
    /// Broad phase.
    pub broad_phase: BroadPhaseBvh,
    /// Narrow phase, with the contacts the sensors read.
    pub narrow_phase: NarrowPhase,
    /// Soft bodies (none in this scene).
    pub soft_bodies: SoftBodySet,
    /// CCD (unused, but `step` takes it).
    pub ccd_solver: CCDSolver,
}

impl PhysicsSets {
    fn new() -> Self {
        PhysicsSets {
            bodies: RigidBodySet::new(),
            colliders: ColliderSet::new(),
            impulse_joints: ImpulseJointSet::new(),
            multibody_joints: MultibodyJointSet::new(),
            islands: IslandManager::new(),
            broad_phase: BroadPhaseBvh::new(),
            narrow_phase: NarrowPhase::new(),
            soft_bodies: SoftBodySet::new(),
            ccd_solver: CCDSolver::new(),
        }
    }

    /// Advances the world by one step.
    pub fn step(
        &mut self,
        pipeline: &mut PhysicsPipeline,
        params: &IntegrationParameters,
        hooks: &MaterialHooks,
    ) {
        pipeline.step(
            Vector::new(0.0, 0.0, -GRAVITY),
            params,
            &mut self.islands,
            &mut self.broad_phase,
            &mut self.narrow_phase,
            &mut self.bodies,
            &mut self.colliders,
            &mut self.impulse_joints,
            &mut self.multibody_joints,
            &mut self.soft_bodies,
            &mut self.ccd_solver,
            hooks,
            &(),
        );
    }
}

/// The solver settings of every world.
pub fn integration_parameters() -> IntegrationParameters {
    IntegrationParameters {
        dt: DT,
        num_solver_iterations: SOLVER_ITERATIONS,
        num_internal_stabilization_iterations: STABILIZATION_ITERATIONS,
        // Recycled contacts keep stale points while a pair drifts a little:
        // that doubled the slip of a held object.
        contact_recycling: false,
        // rapier's default slop is 5 mm, deeper than a finger sinks into a
        // bar; this scene is measured in millimetres.
        normalized_allowed_linear_error: ALLOWED_PENETRATION,
        normalized_prediction_distance: PREDICTION_DISTANCE,
        // Contacts stiffer than rapier's 30 Hz default: at 60 Hz the fingers
        // sink about 1.2 mm into the stick under their 26 N grip.
        contact_softness: SpringCoefficients {
            natural_frequency: CONTACT_FREQUENCY,
            damping_ratio: CONTACT_DAMPING_RATIO,
        },
        static_contact_softness: SpringCoefficients {
            natural_frequency: TABLE_CONTACT_FREQUENCY,
            damping_ratio: CONTACT_DAMPING_RATIO,
        },
        ..IntegrationParameters::default()
    }
}

/// The physics engine the worlds run on.
pub const ENGINE: &str = "rapier3d 0.36";

/// The solver settings as the server publishes them (`Spec.solver`), read
/// from [`integration_parameters`] itself, in the solver's own precision.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolverSettings {
    /// Time step (s).
    pub dt: f32,
    /// Solver iterations a step.
    pub iterations: u32,
    /// Internal stabilization iterations a step.
    pub stabilization_iterations: u32,
    /// Natural frequency of the contact constraints between moving bodies (Hz).
    pub contact_frequency_hz: f32,
    /// Natural frequency of the contacts with the table and floor (Hz).
    pub table_contact_frequency_hz: f32,
    /// Damping ratio of the contact constraints.
    pub contact_damping_ratio: f32,
    /// Penetration the contact solver leaves uncorrected (m).
    pub allowed_error_m: f32,
    /// Whether contacts are recycled from one step to the next.
    pub contact_recycling: bool,
    /// Distance within which contacts enter the solver (m).
    pub prediction_distance_m: f32,
}

/// The settings of [`integration_parameters`].
pub fn solver_settings() -> SolverSettings {
    let p = integration_parameters();
    SolverSettings {
        dt: p.dt,
        iterations: p.num_solver_iterations as u32,
        stabilization_iterations: p.num_internal_stabilization_iterations as u32,
        contact_frequency_hz: p.contact_softness.natural_frequency,
        table_contact_frequency_hz: p.static_contact_softness.natural_frequency,
        contact_damping_ratio: p.contact_softness.damping_ratio,
        allowed_error_m: p.allowed_linear_error(),
        contact_recycling: p.contact_recycling,
        prediction_distance_m: p.prediction_distance(),
    }
}

/// Handles of the arm's parts.
#[derive(Clone, Copy, Debug)]
pub struct ArmHandles {
    /// Waist, upper arm, forearm, wrist, hand (the arm's [`Link`]s, in
    /// order): kinematic bodies posed by [`link_poses`].
    pub links: [RigidBodyHandle; 5],
    /// The palm collider (the fifth tactile sensor).
    pub palm: ColliderHandle,
    /// The finger colliders, left (+y of the hand) and right: colliders of
    /// the hand's body, which the gripper slides along the hand's y axis
    /// ([`finger_pose`]).
    pub finger_colliders: [ColliderHandle; 2],
    /// The table top's collider.
    pub table: ColliderHandle,
}

impl ArmHandles {
    /// The rigid body that carries `link`: the fingers ride on the hand's.
    pub fn body(&self, link: Link) -> RigidBodyHandle {
        match link {
            Link::LeftFinger | Link::RightFinger => self.links[Link::Hand as usize],
            arm => self.links[arm as usize],
        }
    }
}

/// The finger frame of `finger` ([`LEFT_FINGER`] or [`RIGHT_FINGER`]) in the
/// hand frame, its inner face `travel` metres from the hand's midplane: the
/// hand frame moved along ±y.
pub fn finger_frame(finger: usize, travel: f32) -> Pose {
    let side = if finger == LEFT_FINGER { 1.0 } else { -1.0 };
    Pose::from_translation(Vector::new(0.0, side * travel, 0.0))
}

/// The finger collider's pose in the hand frame (its centre), inner face
/// `travel` metres from the hand's midplane.
pub fn finger_pose(finger: usize, travel: f32) -> Pose {
    let [fl, ft, _] = FINGER_SIZE;
    let side = if finger == LEFT_FINGER { 1.0 } else { -1.0 };
    Pose::from_translation(Vector::new(
        PALM_OFFSET + fl / 2.0,
        side * (travel + ft / 2.0),
        0.0,
    ))
}

/// Handles of the placed object.
#[derive(Clone, Copy, Debug)]
pub struct ObjectHandles {
    /// Which object.
    pub kind: ObjectKind,
    /// Its rigid body.
    pub body: RigidBodyHandle,
}

/// The table and the floor, and nothing else: the scene the robot and the
/// objects are added to. Returns the table top's collider too.
pub fn build_table_scene() -> (PhysicsSets, ColliderHandle) {
    let mut s = PhysicsSets::new();
    let table_body = s.bodies.insert(RigidBodyBuilder::fixed());
    let table = s.colliders.insert_with_parent(
        ColliderBuilder::cuboid(TABLE_HALF[0], TABLE_HALF[1], 0.025)
            .translation(Vector::new(TABLE_CENTRE_X, 0.0, -0.025))
            .user_data(Tag::Surface(Surface::Table).encode())
            .collision_groups(groups(G_TABLE, G_ARM | G_HAND | G_OBJECT)),
        table_body,
        &mut s.bodies,
    );
    s.colliders.insert_with_parent(
        ColliderBuilder::cuboid(4.0, 4.0, 0.05)
            .translation(Vector::new(TABLE_CENTRE_X, 0.0, FLOOR_HEIGHT - 0.05))
            .user_data(Tag::Surface(Surface::Table).encode())
            .collision_groups(groups(G_TABLE, G_OBJECT)),
        table_body,
        &mut s.bodies,
    );
    (s, table)
}

/// The table, the floor and the arm in `pose`, fingers with inner faces
/// `finger` metres from the hand's midplane.
pub fn build_robot_scene(pose: &ArmPose, finger: f32) -> (PhysicsSets, ArmHandles) {
    let (mut s, table) = build_table_scene();

    // --- Arm links ---------------------------------------------------------
    // Kinematic bodies: the world poses them from the joints every step.
    // Against the fixed table they make no contacts (rapier pairs kinematic
    // bodies only with dynamic ones): the world reads the hand's contacts
    // with the table geometrically.
    let arm_groups = groups(G_ARM, G_TABLE | G_OBJECT);
    let hand_groups = groups(G_HAND, G_TABLE | G_OBJECT);
    let poses = link_poses(pose);
    let link = |s: &mut PhysicsSets, i: usize, half: [f32; 3], centre: [f32; 3], g| {
        let body = s
            .bodies
            .insert(RigidBodyBuilder::kinematic_position_based().pose(poses[i]));
        let collider = s.colliders.insert_with_parent(
            ColliderBuilder::cuboid(half[0], half[1], half[2])
                .translation(Vector::from(centre))
                .user_data(Tag::Surface(Surface::Arm).encode())
                .collision_groups(g),
            body,
            &mut s.bodies,
        );
        (body, collider)
    };
    let (waist, _) = link(&mut s, 0, [0.05, 0.05, 0.11], [0.0, 0.0, 0.13], arm_groups);
    let (upper, _) = link(
        &mut s,
        1,
        [0.125, 0.03, 0.03],
        [0.125, 0.0, 0.0],
        arm_groups,
    );
    let (fore, _) = link(
        &mut s,
        2,
        [0.12, 0.025, 0.025],
        [0.125, 0.0, 0.0],
        arm_groups,
    );
    let (wrist, _) = link(
        &mut s,
        3,
        [0.015, 0.03, 0.03],
        [0.015, 0.0, 0.0],
        arm_groups,
    );
    // The palm face is at x = PALM_OFFSET; the fingers slide along y.
    let (hand, palm) = link(&mut s, 4, PALM_HALF, PALM_CENTRE, hand_groups);
    let [fl, ft, fw] = FINGER_SIZE;
    let finger_collider = |s: &mut PhysicsSets, side: usize| {
        s.colliders.insert_with_parent(
            ColliderBuilder::cuboid(fl / 2.0, ft / 2.0, fw / 2.0)
                .position(finger_pose(side, finger))
                .user_data(
                    Tag::Finger {
                        inner_y: if side == LEFT_FINGER { -1 } else { 1 },
                    }
                    .encode(),
                )
                .collision_groups(hand_groups),
            hand,
            &mut s.bodies,
        )
    };
    let left_c = finger_collider(&mut s, LEFT_FINGER);
    let right_c = finger_collider(&mut s, RIGHT_FINGER);

    let handles = ArmHandles {
        links: [waist, upper, fore, wrist, hand],
        palm,
        finger_colliders: [left_c, right_c],
        table,
    };
    (s, handles)
}

/// Half-extents of the palm's box, in the hand frame (m).
pub const PALM_HALF: [f32; 3] = [0.025, 0.055, 0.02];
/// Centre of the palm's box in the hand frame (m): its face at
/// [`PALM_OFFSET`].
pub const PALM_CENTRE: [f32; 3] = [PALM_OFFSET - 0.025, 0.0, 0.0];

/// Forward kinematics of the links: the world pose of each arm link's frame
/// (waist, upper arm, forearm, wrist, hand; see [`robot::MARKERS`](crate::robot::MARKERS)
/// for the frames) with the joints at `q`.
pub fn link_poses(q: &ArmPose) -> [Pose; 5] {
    let waist = Pose::from_rotation(Rotation::from_rotation_z(q[WAIST]));
    let upper = waist
        * Pose::from_parts(
            Vector::new(0.0, 0.0, SHOULDER_HEIGHT),
            Rotation::from_rotation_y(q[SHOULDER]),
        );
    let fore = upper
        * Pose::from_parts(
            Vector::new(UPPER_ARM, 0.0, 0.0),
            Rotation::from_rotation_y(q[ELBOW]),
        );
    let wrist = fore
        * Pose::from_parts(
            Vector::new(FOREARM, 0.0, 0.0),
            Rotation::from_rotation_y(q[WRIST_PITCH]),
        );
    let hand = wrist * Pose::from_rotation(Rotation::from_rotation_x(q[WRIST_ROLL]));
    [waist, upper, fore, wrist, hand]
}

/// Adds `kind` as a dynamic body at `pose` (the object frame's pose).
pub fn add_object(s: &mut PhysicsSets, kind: ObjectKind, pose: Pose) -> ObjectHandles {
    let body = s
        .bodies
        .insert(RigidBodyBuilder::dynamic().pose(pose).can_sleep(false));
    for b in kind.boxes() {
        s.colliders.insert_with_parent(
            ColliderBuilder::cuboid(b.size[0] / 2.0, b.size[1] / 2.0, b.size[2] / 2.0)
                .translation(Vector::from(b.centre))
                .density(kind.spec().density)
                .user_data(Tag::Object(kind.spec().material, kind.spec().friction).encode())
                .active_hooks(ActiveHooks::MODIFY_SOLVER_CONTACTS)
                .collision_groups(groups(G_OBJECT, G_TABLE | G_ARM | G_HAND)),
            body,
            &mut s.bodies,
        );
    }
    ObjectHandles { kind, body }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_links_are_posed_where_the_closed_form_kinematics_puts_the_grip_point() {
        for q in [
            crate::robot::start_pose(),
            [0.3, -0.2, 1.1, 0.6, -0.4],
            [-1.0, 0.4, 0.9, 0.2, 1.3],
        ] {
            let hand = link_poses(&q)[4];
            let grip = hand.transform_point(Vector::new(crate::robot::GRIP_OFFSET, 0.0, 0.0));
            let expected = Vector::from(crate::robot::grip_point(&q));
            assert!(
                (grip - expected).length() < 1e-5,
                "{grip:?} vs {expected:?}"
            );
            // The hand points along its x axis, pitched down by the pitch sum.
            let x = hand.transform_vector(Vector::X);
            assert!((x.z + crate::robot::hand_pitch(&q).sin()).abs() < 1e-5);
        }
    }

    #[test]
    fn the_published_engine_is_the_locked_rapier_and_the_settings_are_the_solvers() {
        // ENGINE is written by hand: it must name the rapier3d the lock file
        // pins, so that an upgrade cannot leave the provenance behind.
        let lock = include_str!("../../Cargo.lock");
        let at = lock
            .find("name = \"rapier3d\"\nversion = \"")
            .expect("rapier3d in Cargo.lock");
        let version = lock[at..].lines().nth(1).unwrap();
        let version = version
            .trim_start_matches("version = \"")
            .trim_end_matches('"');
        let minor: String = version.split('.').take(2).collect::<Vec<_>>().join(".");
        assert_eq!(ENGINE, format!("rapier3d {minor}"));
        let s = solver_settings();
        assert_eq!(s.dt, DT);
        assert_eq!(s.iterations as usize, SOLVER_ITERATIONS);
        assert_eq!(
            s.stabilization_iterations as usize,
            STABILIZATION_ITERATIONS
        );
        assert_eq!(s.contact_frequency_hz, CONTACT_FREQUENCY);
        assert_eq!(s.table_contact_frequency_hz, TABLE_CONTACT_FREQUENCY);
        assert_eq!(s.contact_damping_ratio, CONTACT_DAMPING_RATIO);
        let p = integration_parameters();
        assert_eq!(
            p.static_contact_softness.damping_ratio,
            CONTACT_DAMPING_RATIO
        );
        assert_eq!(s.allowed_error_m, ALLOWED_PENETRATION);
        assert!(!s.contact_recycling);
        assert_eq!(s.prediction_distance_m, PREDICTION_DISTANCE);
    }
}
