//! What a world reports: outcomes, placements, errors, touch, the true
//! state, samples and a behavior's result; the constants a sweep varies.

use super::*;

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
    pub(super) fn min_with(self, cause: Outcome) -> Outcome {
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
    pub(super) fn channels(&self) -> [f32; 8] {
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
