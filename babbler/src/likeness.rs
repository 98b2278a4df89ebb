//! The affordance-aware likeness: two objects compared by what the hand and
//! its behaviors meet at each point of the main axis, not by raw edges.
//!
//! A touch-object at an offset brings the hand down on the line through the
//! middle of the object's extent across its main axis (where touch-object
//! aims for every object symmetric across it: the seven and the held-out
//! ones), its fingers across the axis at the opening it has then. What the
//! descending fingers meet there is a [`Situation`], read against the hand's
//! published figures ([`Hand`], from `GetSpec`): a section between the
//! fingers is graspable; one under a finger is landed on; parts outside both
//! fingers leave a gap the hand enters, hookable from inside when the fully
//! open fingers' outer faces reach both sides. Two objects are alike at an
//! offset when the same opening meets the same situation at every point the
//! fingers cover (the finger's width along the axis); and a grasp carries
//! over only between objects that the squeeze both holds, or both does not
//! ([`Heft::held`]). No threshold here is fitted: each is one of the hand's
//! figures.

use affordance_world::{Behavior, BehaviorKind};
use serde::Serialize;

use crate::shape::{Section, Shape};

/// Sections are compared every this many cm along the finger's width.
const STEP_CM: f64 = 0.5;
/// Standard gravity, m/s².
const GRAVITY: f64 = 9.806_65;

/// The hand's published figures the likeness reads (`GetSpec`'s `hand`), cm.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Hand {
    /// A finger's thickness across the opening.
    pub finger_thickness_cm: f64,
    /// A finger's width along the object's main axis.
    pub finger_width_cm: f64,
    /// The gap between the inner faces: fully closed, fully open, at the start.
    pub closed_cm: f64,
    /// See [`Hand::closed_cm`].
    pub open_cm: f64,
    /// See [`Hand::closed_cm`].
    pub start_cm: f64,
}

impl Hand {
    /// The figures of a server's `GetSpec`.
    pub fn from_spec(spec: &affordance_proto::v1::Spec) -> Result<Hand, String> {
        let h = spec.hand.as_ref().ok_or("GetSpec has no hand figures")?;
        let hand = Hand {
            finger_thickness_cm: h.finger_thickness_m * 100.0,
            finger_width_cm: h.finger_width_m * 100.0,
            closed_cm: h.min_opening_m * 100.0,
            open_cm: h.max_opening_m * 100.0,
            start_cm: h.start_opening_m * 100.0,
        };
        let sane = [hand.finger_thickness_cm, hand.finger_width_cm]
            .iter()
            .all(|x| x.is_finite() && *x > 0.0)
            && hand.closed_cm >= 0.0
            && hand.closed_cm <= hand.start_cm
            && hand.start_cm <= hand.open_cm
            && hand.open_cm.is_finite();
        if !sane {
            return Err(format!(
                "GetSpec's hand figures do not describe a gripper: {hand:?}"
            ));
        }
        Ok(hand)
    }

    /// Each touch-object of the sequence: the opening the fingers have then
    /// and the touch's offset, in order. The opening is the start opening
    /// after h0, fully open after an open-gripper and fully closed after a
    /// close-gripper: as they end in the air; at the object they stop where
    /// they meet it, which this does not model.
    pub fn touches(&self, sequence: &[Behavior]) -> Vec<(f64, f64)> {
        let mut opening = self.start_cm;
        let mut out = Vec::new();
        for b in sequence {
            match b.kind {
                BehaviorKind::ResetRobot => opening = self.start_cm,
                BehaviorKind::OpenGripper => opening = self.open_cm,
                BehaviorKind::CloseGripper => opening = self.closed_cm,
                BehaviorKind::TouchObject => out.push((opening, b.parameter)),
                _ => {}
            }
        }
        out
    }
}

/// What fingers descending at one point of the main axis meet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Situation {
    /// Nothing: the hand goes down to the table.
    Nothing,
    /// Material between the fingers and none under them: a close-gripper
    /// grasps it.
    Graspable {
        /// The section's width between the fingers (cm).
        width_cm: f64,
    },
    /// Material under a finger: the fingertips land on it.
    LandsOn {
        /// The width of what is under the fingers (cm).
        width_cm: f64,
    },
    /// Material outside both fingers and none between or under them: the
    /// hand goes down in a gap.
    Gap {
        /// Between the nearest edges on either side (cm).
        width_cm: f64,
        /// Whether the fully open fingers' outer faces reach both sides.
        hookable: bool,
    },
    /// Material outside one finger only.
    Beside {
        /// Whether the fully open fingers' outer face reaches it.
        reachable: bool,
    },
}

impl Situation {
    /// Whether the same behaviors meet the same situation: the kind, and a
    /// gap's or a side's reach (widths only explain).
    pub fn same(&self, other: &Situation) -> bool {
        use Situation::*;
        match (self, other) {
            (Nothing, Nothing) | (Graspable { .. }, Graspable { .. }) => true,
            (LandsOn { .. }, LandsOn { .. }) => true,
            (Gap { hookable: a, .. }, Gap { hookable: b, .. }) => a == b,
            (Beside { reachable: a }, Beside { reachable: b }) => a == b,
            _ => false,
        }
    }

    /// The property's one word, as predictions name it.
    pub fn property(&self) -> &'static str {
        match self {
            Situation::Nothing => "nothing there",
            Situation::Graspable { .. } => "graspable",
            Situation::LandsOn { .. } => "landed on",
            Situation::Gap { hookable: true, .. } => "hookable from inside",
            Situation::Gap { .. } => "a gap too wide to hook",
            Situation::Beside { reachable: true } => "one side within reach",
            Situation::Beside { .. } => "one side beyond reach",
        }
    }
}

/// What the fingers at opening `opening_cm` meet in `section`, whose `v`
/// is measured from the line the hand descends on.
pub fn situation(hand: &Hand, section: &Section, opening_cm: f64) -> Situation {
    let inner = opening_cm / 2.0;
    let outer = inner + hand.finger_thickness_cm;
    let overlaps = |(lo, hi): (f64, f64), a: f64, b: f64| lo < b - 1e-9 && hi > a + 1e-9;
    let iv = &section.intervals;
    if iv.is_empty() {
        return Situation::Nothing;
    }
    let width = |sel: &[&(f64, f64)]| {
        let lo = sel.iter().map(|i| i.0).fold(f64::MAX, f64::min);
        let hi = sel.iter().map(|i| i.1).fold(f64::MIN, f64::max);
        hi - lo
    };
    let under: Vec<&(f64, f64)> = iv
        .iter()
        .filter(|&&i| overlaps(i, inner, outer) || overlaps(i, -outer, -inner))
        .collect();
    if !under.is_empty() {
        return Situation::LandsOn {
            width_cm: width(&under),
        };
    }
    let between: Vec<&(f64, f64)> = iv.iter().filter(|&&i| overlaps(i, -inner, inner)).collect();
    if !between.is_empty() {
        return Situation::Graspable {
            width_cm: width(&between),
        };
    }
    // Everything lies outside the fingers: the nearest edge on each side.
    let right = iv
        .iter()
        .filter(|i| i.0 >= outer - 1e-9)
        .map(|i| i.0)
        .fold(f64::MAX, f64::min);
    let left = iv
        .iter()
        .filter(|i| i.1 <= -outer + 1e-9)
        .map(|i| i.1)
        .fold(f64::MIN, f64::max);
    let reach = hand.open_cm / 2.0 + hand.finger_thickness_cm + 1e-9;
    match (left > f64::MIN, right < f64::MAX) {
        (true, true) => Situation::Gap {
            width_cm: right - left,
            hookable: -left <= reach && right <= reach,
        },
        (true, false) => Situation::Beside {
            reachable: -left <= reach,
        },
        (false, true) => Situation::Beside {
            reachable: right <= reach,
        },
        // Nothing of extent (a degenerate interval): nothing there.
        (false, false) => Situation::Nothing,
    }
}

/// An object's mass against what the squeeze holds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Heft {
    /// Its mass (kg): its boxes' volumes at its published density.
    pub mass_kg: f64,
    /// The heaviest object of its material the squeeze holds against its
    /// weight (kg): the two pads' friction, 2 μ F, over g. (The torque of a
    /// grasp away from the centre of mass is not counted.)
    pub holds_kg: f64,
}

impl Heft {
    /// Whether the squeeze holds it.
    pub fn held(&self) -> bool {
        self.mass_kg <= self.holds_kg
    }

    /// The heft of the object named `name` in a server's `GetSpec` (its
    /// boxes, density and material; the squeeze; the pads' friction on
    /// that material); `None` when the server does not hold the object.
    pub fn from_spec(spec: &affordance_proto::v1::Spec, name: &str) -> Option<Heft> {
        let o = spec.objects.iter().find(|o| o.name == name)?;
        let pair = |surface: &str| {
            spec.materials
                .iter()
                .find(|m| m.material == o.material && m.surface == surface)
                .map(|m| m.coefficient)
        };
        // An object's own friction, when its objects file gives one, scales
        // the published pair as the world combines them (`Spec.friction_rule`).
        let own = pair("self")?;
        let pad = if o.friction > 0.0 && o.friction != own {
            pair("pad")? * (o.friction / own).sqrt()
        } else {
            pair("pad")?
        };
        let grip = spec.arm.as_ref()?.grip_force_n;
        let boxes = o
            .boxes
            .iter()
            .map(|b| <[f64; 3]>::try_from(b.size_cm.as_slice()).ok())
            .collect::<Option<Vec<[f64; 3]>>>()?;
        let heft = Heft {
            mass_kg: mass_kg(&boxes, o.density),
            holds_kg: 2.0 * pad * grip / GRAVITY,
        };
        (heft.mass_kg.is_finite() && heft.holds_kg.is_finite()).then_some(heft)
    }
}

/// An object as the likeness sees it: its shape (whence the line the hand
/// descends on) and its heft when known.
#[derive(Clone, Debug)]
pub struct Seen<'a> {
    /// The shape its learner saw.
    pub shape: &'a Shape,
    /// Its heft, when the server publishes it.
    pub heft: Option<Heft>,
}

impl Seen<'_> {
    /// The section at `u`, `v` measured from the line the hand descends on
    /// (the middle of the object's extent across its main axis).
    pub fn section(&self, u: f64) -> Section {
        let (lo, hi) = self
            .shape
            .boxes_cm
            .iter()
            .fold((f64::MAX, f64::MIN), |(lo, hi), b| {
                (lo.min(b[2]), hi.max(b[3]))
            });
        let mid = if lo <= hi { (lo + hi) / 2.0 } else { 0.0 };
        let mut s = self.shape.section(u);
        for i in &mut s.intervals {
            *i = (i.0 - mid, i.1 - mid);
        }
        s
    }

    /// What the fingers at `opening_cm` meet at `u`.
    pub fn situation(&self, hand: &Hand, u: f64, opening_cm: f64) -> Situation {
        situation(hand, &self.section(u), opening_cm)
    }
}

/// The points the fingers cover around `offset_cm` (their width along the axis).
fn covered(hand: &Hand, offset_cm: f64) -> impl Iterator<Item = f64> {
    let half = hand.finger_width_cm / 2.0;
    let n = (2.0 * half / STEP_CM).round().max(0.0) as i32;
    (0..=n).map(move |i| offset_cm - half + f64::from(i) * STEP_CM)
}

/// How alike two objects are for a touch at `offset_cm` with the fingers
/// at `opening_cm`: the share of the points the fingers cover at which
/// they meet the same situation on both (1: every point).
pub fn likeness_at(hand: &Hand, a: &Seen, b: &Seen, offset_cm: f64, opening_cm: f64) -> f64 {
    let (mut same, mut all) = (0u32, 0u32);
    for u in covered(hand, offset_cm) {
        all += 1;
        if a.situation(hand, u, opening_cm)
            .same(&b.situation(hand, u, opening_cm))
        {
            same += 1;
        }
    }
    if all == 0 {
        0.0
    } else {
        f64::from(same) / f64::from(all)
    }
}

/// How alike two objects are along their whole main axis: the share of
/// the points of the span either fills (every 0.5 cm) at which
/// fingers at the start opening meet the same situation on both.
pub fn likeness(hand: &Hand, a: &Seen, b: &Seen) -> f64 {
    let (ra, rb) = (a.shape.u_range(), b.shape.u_range());
    let (lo, hi) = (ra.0.min(rb.0), ra.1.max(rb.1));
    let n = ((hi - lo) / STEP_CM).floor() as i32;
    if n < 1 {
        return 0.0;
    }
    let same = (0..=n)
        .map(|i| lo + f64::from(i) * STEP_CM)
        .filter(|&u| {
            a.situation(hand, u, hand.start_cm)
                .same(&b.situation(hand, u, hand.start_cm))
        })
        .count();
    same as f64 / f64::from(n + 1)
}

/// Why an entry acting at `offset_cm` with `opening_cm` carries over from
/// `from` to `new`: the property and a sentence with the figures.
pub fn reason(
    hand: &Hand,
    new: &Seen,
    from: &str,
    offset_cm: f64,
    opening_cm: f64,
) -> (String, String) {
    let s = new.situation(hand, offset_cm, opening_cm);
    let o = short(opening_cm);
    let why = match s {
        Situation::Nothing => format!(
            "nothing under the hand at {}, as on the {from}",
            signed(offset_cm)
        ),
        Situation::Graspable { width_cm } => format!(
            "graspable: a {} cm section between the fingers at the {o} cm opening, as on the {from}",
            short(width_cm)
        ),
        Situation::LandsOn { width_cm } => format!(
            "landed on: a {} cm section under the fingertips at the {o} cm opening, as on the {from}",
            short(width_cm)
        ),
        Situation::Gap {
            width_cm,
            hookable: true,
        } => format!(
            "hookable from inside: a {} cm gap that the {o} cm opening enters and the open fingers' outer faces ({} cm) span, as on the {from}",
            short(width_cm),
            short(hand.open_cm + 2.0 * hand.finger_thickness_cm)
        ),
        Situation::Gap {
            width_cm,
            hookable: false,
        } => format!(
            "a {} cm gap, wider than the open fingers' outer faces ({} cm), as on the {from}",
            short(width_cm),
            short(hand.open_cm + 2.0 * hand.finger_thickness_cm)
        ),
        Situation::Beside { reachable } => format!(
            "one side {} the open fingers' reach, as on the {from}",
            if reachable { "within" } else { "beyond" }
        ),
    };
    (s.property().to_string(), why)
}

/// `x` to the millimetre, without a trailing `.0`.
fn short(x: f64) -> String {
    let r = (x * 10.0).round() / 10.0;
    if r == r.trunc() {
        format!("{r:.0}")
    } else {
        format!("{r:.1}")
    }
}

/// An offset as behaviors write it (`+10`, `0`, `-10`).
pub fn signed(x: f64) -> String {
    if x > 0.0 {
        format!("+{}", short(x))
    } else {
        short(x)
    }
}

/// The mass (kg) of an object of these boxes (cm) at `density` (kg/m³),
/// each box counted whole, as the world's colliders are.
pub fn mass_kg(boxes_cm: &[[f64; 3]], density: f64) -> f64 {
    boxes_cm
        .iter()
        .map(|s| s[0] * s[1] * s[2] * 1e-6)
        .sum::<f64>()
        * density
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The published hand (docs/world.md): fingers 1 cm thick and 2 cm
    /// wide, opening 0–8 cm, 4 cm at the start; 26 N; wood on the pads 0.8.
    pub(crate) const HAND: Hand = Hand {
        finger_thickness_cm: 1.0,
        finger_width_cm: 2.0,
        closed_cm: 0.0,
        open_cm: 8.0,
        start_cm: 4.0,
    };

    fn bar(across: f64) -> [f64; 6] {
        let h = across / 2.0;
        [-15.0, 15.0, -h, h, -h, h]
    }

    fn shape(boxes: &[[f64; 6]]) -> Shape {
        Shape {
            boxes_cm: boxes.to_vec(),
        }
    }

    fn seen(s: &Shape) -> Seen<'_> {
        Seen {
            shape: s,
            heft: None,
        }
    }

    /// Two legs `gap` apart (inner faces), 2.5 cm each, joined by a crossbar
    /// at u = 0; the first box is a leg, as the h-frame's is.
    fn frame(gap: f64) -> Shape {
        let c = gap / 2.0 + 1.25;
        shape(&[
            [-15.0, 15.0, c - 1.25, c + 1.25, -1.25, 1.25],
            [-15.0, 15.0, -c - 1.25, -c + 1.25, -1.25, 1.25],
            [-1.25, 1.25, -c, c, -1.25, 1.25],
        ])
    }

    #[test]
    fn a_thicker_bar_inside_the_start_opening_is_alike_for_grasping() {
        let (stick, thick) = (shape(&[bar(2.5)]), shape(&[bar(3.5)]));
        for x in [-10.0, 0.0, 10.0] {
            assert_eq!(
                likeness_at(&HAND, &seen(&stick), &seen(&thick), x, 4.0),
                1.0
            );
        }
        assert!(matches!(
            seen(&thick).situation(&HAND, 0.0, 4.0),
            Situation::Graspable { width_cm } if (width_cm - 3.5).abs() < 1e-9
        ));
        assert_eq!(likeness(&HAND, &seen(&stick), &seen(&thick)), 1.0);
    }

    #[test]
    fn a_bar_wider_than_the_opening_is_not_alike_for_grasping() {
        let (stick, wide) = (shape(&[bar(2.5)]), shape(&[bar(4.5)]));
        assert_eq!(
            likeness_at(&HAND, &seen(&stick), &seen(&wide), 0.0, 4.0),
            0.0
        );
        assert!(matches!(
            seen(&wide).situation(&HAND, 0.0, 4.0),
            Situation::LandsOn { .. }
        ));
        // Wider than the fully open hand: landed on at any opening.
        let beam = shape(&[bar(10.0)]);
        for o in [0.0, 4.0, 8.0] {
            assert!(matches!(
                seen(&beam).situation(&HAND, 0.0, o),
                Situation::LandsOn { .. }
            ));
        }
        // Opened first, a 6 cm section fits between the fingers.
        let six = shape(&[bar(6.0)]);
        assert!(matches!(
            seen(&six).situation(&HAND, 0.0, 8.0),
            Situation::Graspable { .. }
        ));
    }

    #[test]
    fn wider_legs_are_hookable_while_the_open_fingers_reach_them() {
        let h = frame(7.5);
        let wider = frame(9.5);
        let widest = frame(10.5);
        assert!(matches!(
            seen(&h).situation(&HAND, 10.0, 4.0),
            Situation::Gap { hookable: true, width_cm } if (width_cm - 7.5).abs() < 1e-9
        ));
        assert_eq!(likeness_at(&HAND, &seen(&h), &seen(&wider), 10.0, 4.0), 1.0);
        // The open fingers' outer faces span 10 cm: a 10.5 cm gap is not hooked.
        assert!(matches!(
            seen(&widest).situation(&HAND, 10.0, 4.0),
            Situation::Gap {
                hookable: false,
                ..
            }
        ));
        assert_eq!(
            likeness_at(&HAND, &seen(&h), &seen(&widest), 10.0, 4.0),
            0.0
        );
        // Legs closer than the start opening's outer faces (6 cm) are landed on.
        assert!(matches!(
            seen(&frame(5.5)).situation(&HAND, 10.0, 4.0),
            Situation::LandsOn { .. }
        ));
        // At the crossbar, every frame is landed on.
        assert_eq!(likeness_at(&HAND, &seen(&h), &seen(&widest), 0.0, 4.0), 1.0);
    }

    #[test]
    fn alike_at_an_offset_means_at_every_point_the_fingers_cover() {
        let stick = shape(&[bar(2.5)]);
        // A block 9..15 (the mallet's head): a touch at +10 meets it under
        // the whole finger, one at +8 at one point of five (u = 9).
        let mallet = shape(&[bar(2.5), [9.0, 15.0, -4.5, 4.5, -3.0, 3.0]]);
        assert_eq!(
            likeness_at(&HAND, &seen(&stick), &seen(&mallet), 10.0, 4.0),
            0.0
        );
        assert_eq!(
            likeness_at(&HAND, &seen(&stick), &seen(&mallet), 8.0, 4.0),
            0.8
        );
        assert_eq!(
            likeness_at(&HAND, &seen(&stick), &seen(&mallet), 0.0, 4.0),
            1.0
        );
    }

    #[test]
    fn the_opening_at_the_touch_follows_the_gripper_behaviors() {
        let seq = |s: &str| affordance_world::parse_sequence(s).unwrap();
        assert_eq!(
            HAND.touches(&seq("touch-object(+10) close-gripper")),
            [(4.0, 10.0)]
        );
        assert_eq!(
            HAND.touches(&seq("open-gripper touch-object(0)")),
            [(8.0, 0.0)]
        );
        assert_eq!(
            HAND.touches(&seq(
                "touch-object(-10) close-gripper touch-object(0) open-gripper"
            )),
            [(4.0, -10.0), (0.0, 0.0)]
        );
        assert!(
            HAND.touches(&seq("lower-arm(0) rotate-arm(+20)"))
                .is_empty()
        );
    }

    #[test]
    fn the_squeeze_holds_what_its_friction_carries() {
        use affordance_proto::v1;
        let spec = v1::Spec {
            arm: Some(v1::ArmSpec {
                grip_force_n: 26.0,
                ..Default::default()
            }),
            materials: vec![
                v1::MaterialPair {
                    material: "wood".into(),
                    surface: "pad".into(),
                    coefficient: 0.8,
                    ..Default::default()
                },
                v1::MaterialPair {
                    material: "wood".into(),
                    surface: "self".into(),
                    coefficient: 0.375,
                    ..Default::default()
                },
            ],
            objects: vec![v1::ObjectSpec {
                name: "stick".into(),
                material: "wood".into(),
                density: 500.0,
                boxes: vec![v1::ObjectBox {
                    size_cm: vec![30.0, 2.5, 2.5],
                    at_cm: vec![0.0, 0.0, 0.0],
                }],
                ..Default::default()
            }],
            ..Default::default()
        };
        let h = Heft::from_spec(&spec, "stick").unwrap();
        // A wooden stick, 30 × 2.5 × 2.5 cm at 500 kg/m³: 94 g; 2 × 0.8 ×
        // 26 N / g = 4.24 kg.
        assert!((h.mass_kg - 0.09375).abs() < 1e-9);
        assert!((h.holds_kg - 4.242).abs() < 0.01, "{}", h.holds_kg);
        assert!(h.held());
        assert!(!Heft { mass_kg: 5.0, ..h }.held());
        assert_eq!(Heft::from_spec(&spec, "mallet"), None);
        // An object's own friction four times its material's doubles the pair.
        let mut rough = spec.clone();
        rough.objects[0].friction = 1.5;
        let r = Heft::from_spec(&rough, "stick").unwrap();
        assert!((r.holds_kg - 2.0 * h.holds_kg).abs() < 1e-9, "{r:?}");
    }

    #[test]
    fn reasons_name_the_property_and_its_figures() {
        let thick = shape(&[bar(3.5)]);
        let (p, why) = reason(&HAND, &seen(&thick), "stick", 10.0, 4.0);
        assert_eq!(p, "graspable");
        assert_eq!(
            why,
            "graspable: a 3.5 cm section between the fingers at the 4 cm opening, as on the stick"
        );
        let (p, why) = reason(&HAND, &seen(&frame(9.5)), "h-frame", -10.0, 4.0);
        assert_eq!(p, "hookable from inside");
        assert!(
            why.contains("9.5 cm gap") && why.contains("(10 cm)"),
            "{why}"
        );
    }
}
