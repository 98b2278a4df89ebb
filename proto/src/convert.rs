//! The messages of `affordance.v1` and the world's types, both ways: the
//! one home of the numbering the proto gives behaviors and outcomes (the
//! world knows nothing of it). Behind the feature `world`, so that the
//! world stays free of gRPC and this crate of physics unless asked.

use affordance_world::{Behavior, BehaviorKind, Observation, Outcome, Placement};

use crate::v1;

impl From<BehaviorKind> for v1::BehaviorKind {
    fn from(k: BehaviorKind) -> Self {
        match k {
            BehaviorKind::ResetRobot => v1::BehaviorKind::ResetRobot,
            BehaviorKind::RotateArm => v1::BehaviorKind::RotateArm,
            BehaviorKind::RotateWrist => v1::BehaviorKind::RotateWrist,
            BehaviorKind::PitchWrist => v1::BehaviorKind::PitchWrist,
            BehaviorKind::TouchObject => v1::BehaviorKind::TouchObject,
            BehaviorKind::LiftArm => v1::BehaviorKind::LiftArm,
            BehaviorKind::LowerArm => v1::BehaviorKind::LowerArm,
            BehaviorKind::OpenGripper => v1::BehaviorKind::OpenGripper,
            BehaviorKind::CloseGripper => v1::BehaviorKind::CloseGripper,
        }
    }
}

/// The world's kind of a proto `BehaviorKind` number (`None`: unspecified
/// or unknown).
pub fn kind_of(value: i32) -> Option<BehaviorKind> {
    match v1::BehaviorKind::try_from(value).ok()? {
        v1::BehaviorKind::Unspecified => None,
        v1::BehaviorKind::ResetRobot => Some(BehaviorKind::ResetRobot),
        v1::BehaviorKind::RotateArm => Some(BehaviorKind::RotateArm),
        v1::BehaviorKind::RotateWrist => Some(BehaviorKind::RotateWrist),
        v1::BehaviorKind::PitchWrist => Some(BehaviorKind::PitchWrist),
        v1::BehaviorKind::TouchObject => Some(BehaviorKind::TouchObject),
        v1::BehaviorKind::LiftArm => Some(BehaviorKind::LiftArm),
        v1::BehaviorKind::LowerArm => Some(BehaviorKind::LowerArm),
        v1::BehaviorKind::OpenGripper => Some(BehaviorKind::OpenGripper),
        v1::BehaviorKind::CloseGripper => Some(BehaviorKind::CloseGripper),
    }
}

/// The proto number of a kind.
pub fn kind_number(k: BehaviorKind) -> i32 {
    v1::BehaviorKind::from(k) as i32
}

impl From<Behavior> for v1::Behavior {
    fn from(b: Behavior) -> Self {
        v1::Behavior {
            kind: kind_number(b.kind),
            parameter: b.parameter,
        }
    }
}

/// A behavior of a message, unchecked (`None`: its kind is unspecified or
/// unknown); [`Behavior::validate`] checks its parameter.
pub fn behavior_of(b: &v1::Behavior) -> Option<Behavior> {
    Some(Behavior {
        kind: kind_of(b.kind)?,
        parameter: b.parameter,
    })
}

/// A behavior as a Step's action: its discrete index when it is one of the
/// 14 actions, else its kind and parameter.
impl From<Behavior> for v1::step_request::Action {
    fn from(b: Behavior) -> Self {
        match b.action_index() {
            Some(i) => v1::step_request::Action::Discrete(i as u32),
            None => v1::step_request::Action::Behavior(b.into()),
        }
    }
}

impl From<Outcome> for v1::Outcome {
    fn from(o: Outcome) -> Self {
        match o {
            Outcome::Completed => v1::Outcome::Completed,
            Outcome::Touched => v1::Outcome::Touched,
            Outcome::TimedOut => v1::Outcome::TimedOut,
            Outcome::Blocked => v1::Outcome::Blocked,
        }
    }
}

/// The world's outcome of a proto `Outcome` number (`None`: unspecified or
/// unknown).
pub fn outcome_of(value: i32) -> Option<Outcome> {
    match v1::Outcome::try_from(value).ok()? {
        v1::Outcome::Unspecified => None,
        v1::Outcome::Completed => Some(Outcome::Completed),
        v1::Outcome::Touched => Some(Outcome::Touched),
        v1::Outcome::TimedOut => Some(Outcome::TimedOut),
        v1::Outcome::Blocked => Some(Outcome::Blocked),
    }
}

impl From<Placement> for v1::Placement {
    fn from(p: Placement) -> Self {
        v1::Placement {
            x: p.x,
            y: p.y,
            yaw: p.yaw,
        }
    }
}

impl From<v1::Placement> for Placement {
    fn from(p: v1::Placement) -> Self {
        Placement {
            x: p.x,
            y: p.y,
            yaw: p.yaw,
        }
    }
}

impl From<&Observation> for v1::Observation {
    fn from(o: &Observation) -> Self {
        v1::Observation {
            values: o.flat(),
            corner_count: o.corner_count as u32,
            sim_time: o.sim_time,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use affordance_world::ACTIONS;

    #[test]
    fn kinds_and_outcomes_round_trip_and_unspecified_is_none() {
        for k in BehaviorKind::ALL {
            assert_eq!(kind_of(kind_number(k)), Some(k));
        }
        assert_eq!(kind_of(0), None);
        assert_eq!(kind_of(99), None);
        for o in [
            Outcome::Completed,
            Outcome::Touched,
            Outcome::TimedOut,
            Outcome::Blocked,
        ] {
            assert_eq!(outcome_of(v1::Outcome::from(o) as i32), Some(o));
        }
        assert_eq!(outcome_of(0), None);
        assert_eq!(outcome_of(-3), None);
    }

    #[test]
    fn behaviors_and_placements_round_trip() {
        let b = Behavior {
            kind: BehaviorKind::TouchObject,
            parameter: -7.5,
        };
        assert_eq!(behavior_of(&v1::Behavior::from(b)), Some(b));
        // One of the 14 actions goes by its index, any other by its parameter.
        for (i, &a) in ACTIONS.iter().enumerate() {
            assert_eq!(
                v1::step_request::Action::from(a),
                v1::step_request::Action::Discrete(i as u32)
            );
        }
        assert_eq!(
            v1::step_request::Action::from(b),
            v1::step_request::Action::Behavior(b.into())
        );
        let p = Placement {
            x: 0.3,
            y: -0.1,
            yaw: 1.25,
        };
        assert_eq!(Placement::from(v1::Placement::from(p)), p);
    }
}
