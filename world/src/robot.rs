//! The CRS A251-like arm as data: link lengths, joints and their limits, the
//! 23 body markers, the two body frames, the tactile sensors, and the
//! closed-form kinematics the behaviors plan with.
//!
//! Angles follow one convention: the three pitch joints turn about the arm
//! plane's normal so that a positive angle tips the link *downwards*; the arm's
//! pitch angles add up along the chain. With all joints at zero the arm points
//! straight forward (+x), horizontally, at shoulder height.

use crate::math::{acos, atan2, cos, sin, wrap_angle};

/// Height of the shoulder axis above the table (m).
pub const SHOULDER_HEIGHT: f32 = 0.25;
/// Shoulder axis to elbow axis (m).
pub const UPPER_ARM: f32 = 0.25;
/// Elbow axis to wrist pitch axis (m).
pub const FOREARM: f32 = 0.25;
/// Wrist pitch axis to the palm face (m).
pub const PALM_OFFSET: f32 = 0.08;
/// Finger length, thickness (across the gap) and width (m).
pub const FINGER_SIZE: [f32; 3] = [0.06, 0.01, 0.02];
/// Wrist pitch axis to the grip point, midway between the fingertips (m).
pub const GRIP_OFFSET: f32 = PALM_OFFSET + FINGER_SIZE[0];
/// Largest gap between the fingers' inner faces (m).
pub const MAX_OPENING: f32 = 0.08;
/// Gap between the fingers in the start posture (m).
pub const START_OPENING: f32 = 0.04;
/// Where the start posture puts the grip point (m, world frame).
pub const START_GRIP_POINT: [f32; 3] = [0.30, 0.0, 0.25];

/// The five arm joints, in chain order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Joint {
    /// Waist yaw about the vertical axis.
    Waist,
    /// Shoulder pitch.
    Shoulder,
    /// Elbow pitch.
    Elbow,
    /// Wrist pitch.
    WristPitch,
    /// Wrist roll about the hand's pointing axis.
    WristRoll,
}

/// Name and limits (radians) of each arm joint, in chain order.
pub const JOINTS: [(Joint, &str, [f32; 2]); 5] = [
    (Joint::Waist, "waist", [-2.6, 2.6]),
    (Joint::Shoulder, "shoulder", [-1.9, 1.2]),
    (Joint::Elbow, "elbow", [-0.3, 2.7]),
    (Joint::WristPitch, "wrist-pitch", [-2.0, 2.0]),
    (Joint::WristRoll, "wrist-roll", [-2.9, 2.9]),
];

/// Joint positions of the arm (radians), in chain order.
pub type ArmPose = [f32; 5];

/// Index of the waist joint in an [`ArmPose`] and in [`JOINTS`].
pub const WAIST: usize = Joint::Waist as usize;
/// Index of the shoulder joint in an [`ArmPose`] and in [`JOINTS`].
pub const SHOULDER: usize = Joint::Shoulder as usize;
/// Index of the elbow joint in an [`ArmPose`] and in [`JOINTS`].
pub const ELBOW: usize = Joint::Elbow as usize;
/// Index of the wrist pitch joint in an [`ArmPose`] and in [`JOINTS`].
pub const WRIST_PITCH: usize = Joint::WristPitch as usize;
/// Index of the wrist roll joint in an [`ArmPose`] and in [`JOINTS`].
pub const WRIST_ROLL: usize = Joint::WristRoll as usize;

/// Index of the left finger (on the hand's +y side) in every pair of
/// finger data: colliders, finger frames, travels, tip forces.
pub const LEFT_FINGER: usize = 0;
/// Index of the right finger in every pair of finger data.
pub const RIGHT_FINGER: usize = 1;

/// The links that carry markers; the five arm links first, in chain order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Link {
    /// Turns with the waist; holds the shoulder.
    Waist,
    /// Shoulder to elbow.
    UpperArm,
    /// Elbow to wrist pitch axis.
    Forearm,
    /// Between wrist pitch and wrist roll.
    Wrist,
    /// The hand and palm, after wrist roll.
    Hand,
    /// The finger on the hand's +y side.
    LeftFinger,
    /// The finger on the hand's −y side.
    RightFinger,
}

/// A body marker: a named point fixed on one link (link frame, metres).
#[derive(Clone, Copy, Debug)]
pub struct Marker {
    /// Marker name.
    pub name: &'static str,
    /// The link it is fixed to.
    pub link: Link,
    /// Position in the link's frame.
    pub local: [f32; 3],
}

const fn marker(name: &'static str, link: Link, local: [f32; 3]) -> Marker {
    Marker { name, link, local }
}

/// The index in [`MARKERS`] of the marker called `name`; in a constant, a
/// name that is not there fails the build.
pub const fn marker_index(name: &str) -> usize {
    let mut i = 0;
    while i < MARKERS.len() {
        if same_str(MARKERS[i].name, name) {
            return i;
        }
        i += 1;
    }
    panic!("no marker of that name");
}

/// String equality, for constants.
const fn same_str(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// The 23 body markers, in observation order (o1..o23).
///
/// Link frames: the waist frame sits at the base with z up; the upper-arm,
/// forearm and wrist frames sit on their proximal joint axis with x along the
/// link; the hand frame sits on the wrist pitch axis with x pointing towards
/// the fingertips and y towards the left finger; finger frames are the hand
/// frame moved by the finger's travel.
pub const MARKERS: [Marker; 23] = [
    marker("waist-front", Link::Waist, [0.06, 0.0, 0.15]),
    marker("shoulder-left", Link::Waist, [0.0, 0.07, SHOULDER_HEIGHT]),
    marker("shoulder-right", Link::Waist, [0.0, -0.07, SHOULDER_HEIGHT]),
    marker("upper-arm-top", Link::UpperArm, [0.125, 0.0, 0.035]),
    marker("upper-arm-left", Link::UpperArm, [0.125, 0.04, 0.0]),
    marker("upper-arm-right", Link::UpperArm, [0.125, -0.04, 0.0]),
    marker("elbow-left", Link::UpperArm, [UPPER_ARM, 0.05, 0.0]),
    marker("elbow-right", Link::UpperArm, [UPPER_ARM, -0.05, 0.0]),
    marker("forearm-top-near", Link::Forearm, [0.06, 0.0, 0.03]),
    marker("forearm-top-far", Link::Forearm, [0.20, 0.0, 0.03]),
    marker("forearm-left", Link::Forearm, [0.20, 0.035, 0.0]),
    marker("forearm-right", Link::Forearm, [0.20, -0.035, 0.0]),
    marker("wrist-left", Link::Forearm, [FOREARM, 0.04, 0.0]),
    marker("wrist-right", Link::Forearm, [FOREARM, -0.04, 0.0]),
    marker("wrist-top", Link::Wrist, [0.02, 0.0, 0.03]),
    marker("hand-top", Link::Hand, [0.05, 0.0, 0.025]),
    marker("hand-left", Link::Hand, [0.07, 0.05, 0.0]),
    marker("hand-right", Link::Hand, [0.07, -0.05, 0.0]),
    marker("palm-centre", Link::Hand, [PALM_OFFSET, 0.0, 0.0]),
    marker(
        "left-finger-base",
        Link::LeftFinger,
        [PALM_OFFSET, 0.005, 0.0],
    ),
    marker(
        "left-finger-tip",
        Link::LeftFinger,
        [GRIP_OFFSET, 0.005, 0.0],
    ),
    marker(
        "right-finger-base",
        Link::RightFinger,
        [PALM_OFFSET, -0.005, 0.0],
    ),
    marker(
        "right-finger-tip",
        Link::RightFinger,
        [GRIP_OFFSET, -0.005, 0.0],
    ),
];

/// A body frame: named, defined by three markers of one rigid link
/// (origin at the first; x towards the second; y from the third by
/// Gram–Schmidt; z = x × y).
#[derive(Clone, Copy, Debug)]
pub struct BodyFrame {
    /// Frame name (`arm`, `wrist`).
    pub name: &'static str,
    /// Indices into [`MARKERS`].
    pub markers: [usize; 3],
}

/// The two body frames of the paper: on the forearm and on the hand.
pub const BODY_FRAMES: [BodyFrame; 2] = [
    BodyFrame {
        name: "arm",
        markers: [
            marker_index("forearm-top-near"),
            marker_index("forearm-top-far"),
            marker_index("forearm-left"),
        ],
    },
    BodyFrame {
        name: "wrist",
        markers: [
            marker_index("hand-top"),
            marker_index("hand-left"),
            marker_index("hand-right"),
        ],
    },
];

/// The tactile sensors, in observation order (o24..o28).
pub const TACTILE_SENSORS: [&str; 5] = [
    "left-inner",
    "left-outer",
    "right-inner",
    "right-outer",
    "palm",
];

/// Index of the left finger's inner sensor in [`TACTILE_SENSORS`] (and in
/// the observation's touch).
pub const LEFT_INNER: usize = 0;
/// Index of the left finger's outer sensor.
pub const LEFT_OUTER: usize = 1;
/// Index of the right finger's inner sensor.
pub const RIGHT_INNER: usize = 2;
/// Index of the right finger's outer sensor.
pub const RIGHT_OUTER: usize = 3;
/// Index of the palm sensor.
pub const PALM: usize = 4;
/// The inner sensors, by finger ([`LEFT_FINGER`], [`RIGHT_FINGER`]).
pub const INNER_SENSORS: [usize; 2] = [LEFT_INNER, RIGHT_INNER];
/// The outer sensors, by finger.
pub const OUTER_SENSORS: [usize; 2] = [LEFT_OUTER, RIGHT_OUTER];

/// Largest reported tactile activation (N).
pub const TACTILE_CAP: f32 = 200.0;

/// The arm's pitch-plane geometry: where the wrist pitch axis and the grip
/// point are for a pose, in the arm plane (`r` horizontal from the waist
/// axis, `z` height above the table).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanarPoint {
    /// Horizontal distance from the waist axis (m).
    pub r: f32,
    /// Height above the table (m).
    pub z: f32,
}

/// The hand's pitch from horizontal (positive: pointing down), the sum of the
/// three pitch joints.
pub fn hand_pitch(q: &ArmPose) -> f32 {
    q[SHOULDER] + q[ELBOW] + q[WRIST_PITCH]
}

/// Forward kinematics: the grip point (on the hand's pointing axis, at the
/// fingertips) in the world frame.
pub fn grip_point(q: &ArmPose) -> [f32; 3] {
    let a1 = q[SHOULDER];
    let a12 = q[SHOULDER] + q[ELBOW];
    let a = hand_pitch(q);
    let r = UPPER_ARM * cos(a1) + FOREARM * cos(a12) + GRIP_OFFSET * cos(a);
    let z = SHOULDER_HEIGHT - UPPER_ARM * sin(a1) - FOREARM * sin(a12) - GRIP_OFFSET * sin(a);
    [r * cos(q[WAIST]), r * sin(q[WAIST]), z]
}

/// Why a pose cannot be reached.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IkFailure {
    /// The point is farther than the arm reaches (or too close to the shoulder).
    OutOfReach,
    /// A joint would pass its limit.
    JointLimit(Joint),
}

/// Inverse kinematics, elbow up: the joint positions that put the grip point
/// at `target` (world frame) with the hand pitched `pitch` from horizontal
/// (π/2: straight down) and the wrist roll at `roll`.
pub fn solve_ik(target: [f32; 3], pitch: f32, roll: f32) -> Result<ArmPose, IkFailure> {
    let waist = atan2(target[1], target[0]);
    let r_grip = (target[0] * target[0] + target[1] * target[1]).sqrt();
    // Wrist pitch axis, in the arm plane.
    let r = r_grip - GRIP_OFFSET * cos(pitch);
    let dz = target[2] + GRIP_OFFSET * sin(pitch) - SHOULDER_HEIGHT;
    let d2 = r * r + dz * dz;
    let c2 = (d2 - UPPER_ARM * UPPER_ARM - FOREARM * FOREARM) / (2.0 * UPPER_ARM * FOREARM);
    if !(-1.0..=1.0).contains(&c2) || d2 < 1e-6 {
        return Err(IkFailure::OutOfReach);
    }
    let elbow = acos(c2);
    // Direction to the wrist, positive when below the shoulder.
    let phi = atan2(-dz, r);
    let shoulder = phi - atan2(FOREARM * sin(elbow), UPPER_ARM + FOREARM * cos(elbow));
    let wrist = pitch - shoulder - elbow;
    let q = [waist, shoulder, elbow, wrap_angle(wrist), wrap_angle(roll)];
    check_limits(&q)?;
    Ok(q)
}

/// Checks every joint against its limit.
pub fn check_limits(q: &ArmPose) -> Result<(), IkFailure> {
    for (i, (joint, _, [lo, hi])) in JOINTS.iter().enumerate() {
        if q[i] < *lo || q[i] > *hi {
            return Err(IkFailure::JointLimit(*joint));
        }
    }
    Ok(())
}

/// The wrist roll that puts the fingers across a horizontal main axis of
/// yaw `axis_yaw` (their closing direction perpendicular to it), with the
/// hand pointing down and the waist at `waist`; the smaller of the two
/// solutions, in (−π/2, π/2].
pub fn roll_across(waist: f32, axis_yaw: f32) -> f32 {
    let mut roll = wrap_angle(waist - axis_yaw);
    let half = core::f32::consts::FRAC_PI_2;
    if roll > half {
        roll -= core::f32::consts::PI;
    } else if roll <= -half {
        roll += core::f32::consts::PI;
    }
    roll
}

/// The start posture: grip point at [`START_GRIP_POINT`], hand pointing
/// down, fingers across the robot's forward axis.
pub fn start_pose() -> ArmPose {
    solve_ik(START_GRIP_POINT, core::f32::consts::FRAC_PI_2, 0.0)
        .expect("the start posture is reachable")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ik_and_fk_agree_over_the_work_area() {
        for &(x, y, z) in &[
            (0.30, 0.0, 0.25),
            (0.17, 0.05, 0.0),
            (0.40, -0.15, 0.02),
            (0.25, 0.25, 0.20),
            (0.2, -0.3, 0.1),
        ] {
            for pitch in [1.2f32, core::f32::consts::FRAC_PI_2, 1.9] {
                let q = solve_ik([x, y, z], pitch, 0.3).unwrap();
                let p = grip_point(&q);
                for (a, b) in p.iter().zip([x, y, z]) {
                    assert!((a - b).abs() < 1e-4, "{p:?} vs {:?}", (x, y, z));
                }
                assert!((hand_pitch(&q) - pitch).abs() < 1e-4);
                // Elbow up: the elbow is above the line from shoulder to wrist.
                assert!(q[ELBOW] > 0.0);
            }
        }
    }

    #[test]
    fn far_points_are_out_of_reach() {
        assert_eq!(
            solve_ik([0.9, 0.0, 0.0], core::f32::consts::FRAC_PI_2, 0.0),
            Err(IkFailure::OutOfReach)
        );
    }

    #[test]
    fn frames_use_three_markers_of_one_rigid_link() {
        for f in BODY_FRAMES {
            let links: Vec<_> = f.markers.iter().map(|&m| MARKERS[m].link).collect();
            assert!(links.iter().all(|&l| l == links[0]), "{}", f.name);
            assert!(!matches!(links[0], Link::LeftFinger | Link::RightFinger));
        }
        assert_eq!(BODY_FRAMES[0].name, "arm");
        assert_eq!(MARKERS[BODY_FRAMES[0].markers[0]].link, Link::Forearm);
        assert_eq!(MARKERS[BODY_FRAMES[1].markers[0]].link, Link::Hand);
        let mut names: Vec<_> = MARKERS.iter().map(|m| m.name).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), 23);
    }

    #[test]
    fn joint_indices_follow_the_chain() {
        for (i, (joint, _, _)) in JOINTS.iter().enumerate() {
            assert_eq!(*joint as usize, i);
        }
        assert_eq!(TACTILE_SENSORS[LEFT_INNER], "left-inner");
        assert_eq!(TACTILE_SENSORS[RIGHT_OUTER], "right-outer");
        assert_eq!(TACTILE_SENSORS[PALM], "palm");
    }

    #[test]
    fn roll_across_is_the_small_solution() {
        let r = roll_across(0.0, 0.0);
        assert!(r.abs() < 1e-6);
        let r = roll_across(0.2, 0.2 + core::f32::consts::PI);
        assert!(r.abs() < 1e-5, "{r}");
        let r = roll_across(0.0, 1.0);
        assert!((r + 1.0).abs() < 1e-6);
    }
}
