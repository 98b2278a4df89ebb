//! The behaviors (docs/world.md): their table, parameter ranges, the discrete
//! action table, and the text syntax users type (`touch-object(0) b7 b0(+20)`).

use std::fmt;
use std::str::FromStr;

/// The kinds of behavior, in the order of the proto's `BehaviorKind` (1..=9).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum BehaviorKind {
    /// h0: back to the start posture, gripper to 4 cm (drops what it holds).
    ResetRobot,
    /// β0: waist yaw by a relative angle.
    RotateArm,
    /// β1: wrist roll by a relative angle.
    RotateWrist,
    /// β2: wrist pitch by a relative angle.
    PitchWrist,
    /// β3: move above a point of the object's main axis and descend to the
    /// first contact; on the object, rest on it with the touch force.
    TouchObject,
    /// β4: move the hand vertically to a grip-point height.
    LiftArm,
    /// β5: move the hand vertically down to a grip-point height, stopping at
    /// the table, or pressing on the object to the press bound and holding there.
    LowerArm,
    /// β6: open the gripper until fully open or an outer sensor fires.
    OpenGripper,
    /// β7: close the gripper until both inner sensors fire or it is fully closed.
    CloseGripper,
}

/// One row of the behavior table.
#[derive(Clone, Copy, Debug)]
pub struct BehaviorSpec {
    /// The behavior.
    pub kind: BehaviorKind,
    /// Canonical long name.
    pub name: &'static str,
    /// Short id (`h0`, `b0`..`b7`).
    pub short: &'static str,
    /// Unit of the parameter (`deg`, `cm`), or `None` for parameterless behaviors.
    pub unit: Option<&'static str>,
    /// Valid parameter range, inclusive, in `unit`.
    pub range: [f64; 2],
    /// The parameter values the paper used.
    pub paper_values: &'static [f64],
    /// What it does, in one sentence.
    pub summary: &'static str,
    /// Its time limit (physics steps of [`DT`](crate::scene::DT)): past
    /// it, the behavior ends timed out.
    pub time_limit: u32,
}

/// The behavior table, in [`BehaviorKind`] order.
pub const BEHAVIORS: [BehaviorSpec; 9] = [
    BehaviorSpec {
        kind: BehaviorKind::ResetRobot,
        name: "reset-robot",
        short: "h0",
        unit: None,
        range: [0.0, 0.0],
        paper_values: &[],
        summary: "return to the start posture (hand above the work area, pointing down), gripper to 4 cm",
        time_limit: 2400,
    },
    BehaviorSpec {
        kind: BehaviorKind::RotateArm,
        name: "rotate-arm",
        short: "b0",
        unit: Some("deg"),
        range: [-90.0, 90.0],
        paper_values: &[20.0, -20.0],
        summary: "waist yaw by the angle (positive: counter-clockwise seen from above)",
        time_limit: 1200,
    },
    BehaviorSpec {
        kind: BehaviorKind::RotateWrist,
        name: "rotate-wrist",
        short: "b1",
        unit: Some("deg"),
        range: [-90.0, 90.0],
        paper_values: &[20.0, -20.0],
        summary: "wrist roll by the angle",
        time_limit: 1200,
    },
    BehaviorSpec {
        kind: BehaviorKind::PitchWrist,
        name: "pitch-wrist",
        short: "b2",
        unit: Some("deg"),
        range: [-60.0, 60.0],
        paper_values: &[20.0, -20.0],
        summary: "wrist pitch by the angle (positive: the hand turns towards the robot's base)",
        time_limit: 1200,
    },
    BehaviorSpec {
        kind: BehaviorKind::TouchObject,
        name: "touch-object",
        short: "b3",
        unit: Some("cm"),
        range: [-15.0, 15.0],
        paper_values: &[-10.0, 0.0, 10.0],
        summary: "move the grip point above that point of the object's main axis, then descend slowly to the first contact; on the object, rest on it with the touch force through rotate-arm, open-gripper and close-gripper",
        time_limit: 2400,
    },
    BehaviorSpec {
        kind: BehaviorKind::LiftArm,
        name: "lift-arm",
        short: "b4",
        unit: Some("cm"),
        range: [0.0, 30.0],
        paper_values: &[20.0],
        summary: "move the hand vertically until the grip point is at that height above the table",
        time_limit: 1200,
    },
    BehaviorSpec {
        kind: BehaviorKind::LowerArm,
        name: "lower-arm",
        short: "b5",
        unit: Some("cm"),
        range: [0.0, 30.0],
        paper_values: &[0.0],
        summary: "move the hand vertically down to that grip-point height: on the table it stops at the contact; on the object it presses to the press bound and holds there",
        time_limit: 1200,
    },
    BehaviorSpec {
        kind: BehaviorKind::OpenGripper,
        name: "open-gripper",
        short: "b6",
        unit: None,
        range: [0.0, 0.0],
        paper_values: &[],
        summary: "open until fully open or an outer sensor fires, then keep pressing outward",
        time_limit: 400,
    },
    BehaviorSpec {
        kind: BehaviorKind::CloseGripper,
        name: "close-gripper",
        short: "b7",
        unit: None,
        range: [0.0, 0.0],
        paper_values: &[],
        summary: "close until both inner sensors fire (then keep squeezing) or fully closed",
        time_limit: 400,
    },
];

impl BehaviorKind {
    /// All kinds, in table order.
    pub const ALL: [BehaviorKind; 9] = [
        BehaviorKind::ResetRobot,
        BehaviorKind::RotateArm,
        BehaviorKind::RotateWrist,
        BehaviorKind::PitchWrist,
        BehaviorKind::TouchObject,
        BehaviorKind::LiftArm,
        BehaviorKind::LowerArm,
        BehaviorKind::OpenGripper,
        BehaviorKind::CloseGripper,
    ];

    /// The kind's row of the behavior table.
    pub fn spec(self) -> &'static BehaviorSpec {
        &BEHAVIORS[self as usize]
    }

    /// Whether the behavior takes a parameter.
    pub fn has_parameter(self) -> bool {
        self.spec().unit.is_some()
    }
}

/// A behavior with its parameter, in the paper's units (degrees, centimetres).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Behavior {
    /// Which behavior.
    pub kind: BehaviorKind,
    /// The parameter (ignored, but finite, for parameterless behaviors).
    pub parameter: f64,
}

/// A behavior that cannot run as asked.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BehaviorError {
    /// The parameter is NaN or infinite.
    #[error("{name}: parameter {} is not a finite number", crate::text::Short(*.value))]
    NotFinite {
        /// Behavior name.
        name: &'static str,
        /// What was given.
        value: f64,
    },
    /// The parameter is outside the valid range (never clamped).
    #[error("{name}: parameter {} {unit} is outside the valid range {min}..={max} {unit}", crate::text::Short(*.value))]
    OutOfRange {
        /// Behavior name.
        name: &'static str,
        /// What was given.
        value: f64,
        /// Its unit.
        unit: &'static str,
        /// Smallest valid value.
        min: f64,
        /// Largest valid value.
        max: f64,
    },
    /// A discrete action index past the table.
    #[error("discrete action {index} is outside 0..={max}")]
    UnknownAction {
        /// What was given.
        index: u32,
        /// The largest valid index.
        max: usize,
    },
}

impl Behavior {
    /// A behavior with a parameter, checked against its range.
    pub fn new(kind: BehaviorKind, parameter: f64) -> Result<Self, BehaviorError> {
        let b = Behavior { kind, parameter };
        b.validate()?;
        Ok(b)
    }

    /// A parameterless behavior (or one whose parameter is 0).
    pub fn simple(kind: BehaviorKind) -> Self {
        Behavior {
            kind,
            parameter: 0.0,
        }
    }

    /// Checks the parameter: finite always, and inside the range when the
    /// behavior takes one.
    pub fn validate(&self) -> Result<(), BehaviorError> {
        let spec = self.kind.spec();
        if !self.parameter.is_finite() {
            return Err(BehaviorError::NotFinite {
                name: spec.name,
                value: self.parameter,
            });
        }
        if let Some(unit) = spec.unit {
            let [min, max] = spec.range;
            if self.parameter < min || self.parameter > max {
                return Err(BehaviorError::OutOfRange {
                    name: spec.name,
                    value: self.parameter,
                    unit,
                    min,
                    max,
                });
            }
        }
        Ok(())
    }

    /// The behavior of a discrete action index (docs/world.md).
    pub fn from_action(index: u32) -> Result<Self, BehaviorError> {
        ACTIONS
            .get(index as usize)
            .copied()
            .ok_or(BehaviorError::UnknownAction {
                index,
                max: ACTIONS.len() - 1,
            })
    }

    /// The discrete action index of this behavior, if it is one of the 14.
    pub fn action_index(&self) -> Option<usize> {
        ACTIONS.iter().position(|a| a == self)
    }
}

/// Formats a parameter as the paper prints it: a sign always (`+20`,
/// `-10`), `0` without one, decimals only when needed (`+12.5`).
pub fn format_parameter(p: f64) -> String {
    if p == 0.0 {
        "0".to_string()
    } else if p > 0.0 {
        format!("+{p}")
    } else {
        format!("-{}", -p)
    }
}

impl fmt::Display for Behavior {
    /// The canonical long form: `touch-object(0)`, `close-gripper`, `rotate-arm(+20)`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let spec = self.kind.spec();
        if spec.unit.is_some() {
            write!(f, "{}({})", spec.name, format_parameter(self.parameter))
        } else {
            f.write_str(spec.name)
        }
    }
}

/// A benchmark's cycle of discrete actions (indices into [`ACTIONS`]),
/// run after a reset to the same seed: touch-object(0), close-gripper,
/// lift-arm(+20), rotate-arm(+20), rotate-wrist(+20), rotate-wrist(-20),
/// rotate-arm(-20), lower-arm, open-gripper. The object is held from the
/// lift to the lowering, most of the simulated time, and set down where it
/// was picked up. `sim-server`'s load example drives it through the API and
/// the world's steps example runs it in process, so that the two figures
/// are of the same work.
pub const HOLDING_CYCLE: [u32; 9] = [8, 13, 10, 1, 3, 4, 2, 11, 12];

/// The discrete action table (docs/world.md), index 0..=13.
pub const ACTIONS: [Behavior; 14] = [
    Behavior {
        kind: BehaviorKind::ResetRobot,
        parameter: 0.0,
    },
    Behavior {
        kind: BehaviorKind::RotateArm,
        parameter: 20.0,
    },
    Behavior {
        kind: BehaviorKind::RotateArm,
        parameter: -20.0,
    },
    Behavior {
        kind: BehaviorKind::RotateWrist,
        parameter: 20.0,
    },
    Behavior {
        kind: BehaviorKind::RotateWrist,
        parameter: -20.0,
    },
    Behavior {
        kind: BehaviorKind::PitchWrist,
        parameter: 20.0,
    },
    Behavior {
        kind: BehaviorKind::PitchWrist,
        parameter: -20.0,
    },
    Behavior {
        kind: BehaviorKind::TouchObject,
        parameter: -10.0,
    },
    Behavior {
        kind: BehaviorKind::TouchObject,
        parameter: 0.0,
    },
    Behavior {
        kind: BehaviorKind::TouchObject,
        parameter: 10.0,
    },
    Behavior {
        kind: BehaviorKind::LiftArm,
        parameter: 20.0,
    },
    Behavior {
        kind: BehaviorKind::LowerArm,
        parameter: 0.0,
    },
    Behavior {
        kind: BehaviorKind::OpenGripper,
        parameter: 0.0,
    },
    Behavior {
        kind: BehaviorKind::CloseGripper,
        parameter: 0.0,
    },
];

/// A sequence that does not parse; says where and why.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("behavior {position} ({token:?}): {reason}")]
pub struct SequenceError {
    /// 1-based position of the offending behavior in the sequence.
    pub position: usize,
    /// The text of that behavior.
    pub token: String,
    /// What is wrong and what is valid.
    pub reason: String,
}

impl FromStr for Behavior {
    type Err = SequenceError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        parse_token(s, 1)
    }
}

fn parse_token(token: &str, position: usize) -> Result<Behavior, SequenceError> {
    let fail = |reason: String| SequenceError {
        position,
        token: token.to_string(),
        reason,
    };
    let (name, arg) = match token.find('(') {
        Some(open) => {
            let Some(inner) = token[open + 1..].strip_suffix(')') else {
                return Err(fail("missing ')' at the end".to_string()));
            };
            (&token[..open], Some(inner.trim()))
        }
        None => (token, None),
    };
    let lower = name.to_ascii_lowercase();
    let short = lower.replace('β', "b");
    let Some(spec) = BEHAVIORS
        .iter()
        .find(|b| b.name == lower || b.short == short)
    else {
        let known: Vec<_> = BEHAVIORS.iter().map(|b| b.name).collect();
        return Err(fail(format!(
            "unknown behavior {name:?}: expected one of {} (or h0, b0..b7)",
            known.join(", ")
        )));
    };
    match (spec.unit, arg) {
        (None, None) => Ok(Behavior::simple(spec.kind)),
        (None, Some("")) => Ok(Behavior::simple(spec.kind)),
        (None, Some(_)) => Err(fail(format!("{} takes no parameter", spec.name))),
        (Some(unit), None | Some("")) => Err(fail(format!(
            "{} needs a parameter in {unit}, e.g. {}({})",
            spec.name,
            spec.name,
            format_parameter(spec.paper_values[0])
        ))),
        (Some(_), Some(text)) => {
            let value = parse_number(text).ok_or_else(|| {
                fail(format!(
                    "{text:?} is not a number (write e.g. +20, -10, 0 or 12.5)"
                ))
            })?;
            Behavior::new(spec.kind, value).map_err(|e| fail(e.to_string()))
        }
    }
}

/// A decimal number with an optional ASCII sign; no exponents, no `inf`/`nan`.
fn parse_number(text: &str) -> Option<f64> {
    let digits = text.strip_prefix(['+', '-']).unwrap_or(text);
    let ok = !digits.is_empty()
        && digits.chars().all(|c| c.is_ascii_digit() || c == '.')
        && digits.chars().filter(|&c| c == '.').count() <= 1
        && digits.chars().any(|c| c.is_ascii_digit());
    if ok { text.parse().ok() } else { None }
}

/// Parses a sequence of behaviors separated by whitespace (docs/world.md).
pub fn parse_sequence(text: &str) -> Result<Vec<Behavior>, SequenceError> {
    let seq: Vec<Behavior> = text
        .split_whitespace()
        .enumerate()
        .map(|(i, t)| parse_token(t, i + 1))
        .collect::<Result<_, _>>()?;
    if seq.is_empty() {
        return Err(SequenceError {
            position: 0,
            token: String::new(),
            reason:
                "the sequence is empty: give behaviors such as \"touch-object(0) close-gripper\""
                    .to_string(),
        });
    }
    Ok(seq)
}

/// Formats a sequence in the canonical long form, separated by spaces.
pub fn format_sequence(seq: &[Behavior]) -> String {
    seq.iter()
        .map(Behavior::to_string)
        .collect::<Vec<_>>()
        .join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_action_table_matches_the_spec() {
        let text: Vec<String> = ACTIONS.iter().map(|a| a.to_string()).collect();
        assert_eq!(
            text,
            [
                "reset-robot",
                "rotate-arm(+20)",
                "rotate-arm(-20)",
                "rotate-wrist(+20)",
                "rotate-wrist(-20)",
                "pitch-wrist(+20)",
                "pitch-wrist(-20)",
                "touch-object(-10)",
                "touch-object(0)",
                "touch-object(+10)",
                "lift-arm(+20)",
                "lower-arm(0)",
                "open-gripper",
                "close-gripper"
            ]
        );
        for (i, a) in ACTIONS.iter().enumerate() {
            a.validate().unwrap();
            assert_eq!(a.action_index(), Some(i));
            assert_eq!(Behavior::from_action(i as u32).unwrap(), *a);
        }
        let err = Behavior::from_action(14).unwrap_err();
        assert_eq!(err.to_string(), "discrete action 14 is outside 0..=13");
    }

    #[test]
    fn long_and_short_forms_parse_to_the_same_sequence() {
        let long = parse_sequence("touch-object(0) close-gripper rotate-arm(+20)").unwrap();
        let short = parse_sequence("b3(0)  b7 b0(20)").unwrap();
        assert_eq!(long, short);
        assert_eq!(
            format_sequence(&long),
            "touch-object(0) close-gripper rotate-arm(+20)"
        );
        let with_reset = parse_sequence("h0 reset-robot β2(-20) b6()").unwrap();
        assert_eq!(
            format_sequence(&with_reset),
            "reset-robot reset-robot pitch-wrist(-20) open-gripper"
        );
        assert_eq!(
            "rotate-arm(+12.5)".parse::<Behavior>().unwrap().parameter,
            12.5
        );
        assert_eq!(format_parameter(-0.0), "0");
        assert_eq!(format_parameter(-7.25), "-7.25");
    }

    #[test]
    fn bad_sequences_point_at_the_mistake() {
        let cases = [
            ("b3(0) grasp", 2, "unknown behavior"),
            ("rotate-arm", 1, "needs a parameter"),
            ("b0(+20) b7(3)", 2, "takes no parameter"),
            ("touch-object(40)", 1, "outside the valid range -15..=15 cm"),
            ("rotate-arm(1e3)", 1, "not a number"),
            ("rotate-arm(nan)", 1, "not a number"),
            ("lift-arm(+20", 1, "missing ')'"),
            ("   ", 0, "empty"),
        ];
        for (text, position, needle) in cases {
            let err = parse_sequence(text).unwrap_err();
            assert_eq!(err.position, position, "{text}: {err}");
            assert!(err.to_string().contains(needle), "{text}: {err}");
        }
    }

    #[test]
    fn parameters_are_refused_not_clamped() {
        assert!(Behavior::new(BehaviorKind::RotateArm, 90.0).is_ok());
        let err = Behavior::new(BehaviorKind::RotateArm, 90.5).unwrap_err();
        assert!(matches!(err, BehaviorError::OutOfRange { .. }));
        let err = Behavior::new(BehaviorKind::CloseGripper, f64::INFINITY).unwrap_err();
        assert!(matches!(err, BehaviorError::NotFinite { .. }));
        // Parameterless behaviors ignore any finite parameter.
        assert!(Behavior::new(BehaviorKind::CloseGripper, 1e9).is_ok());
    }
}
