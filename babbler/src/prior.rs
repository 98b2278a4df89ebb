//! Affordances carried over from familiar objects (the paper's future work:
//! "learn the affordances of a new object by relating them to the
//! affordances of familiar objects"). The reliable tables of familiar
//! objects, each with the shape its learner saw ([`crate::shape`]), are
//! ranked by how alike their objects are to the new one for the hand
//! ([`crate::likeness`]); each reliable entry is expected to bind on the
//! new object when the hand meets the same situation there at each of its
//! touch-objects (graspable, landed on, hookable from inside, ...) and the
//! entry acts through it ([`uses`]: it closes the gripper on what is
//! graspable, opens it in a gap it hooks, or rests on what it landed on);
//! an entry that binds some other way, or has no touch-object, is expected
//! to bind when the two objects are geometrically alike where it acts (or
//! along the whole main axis). Each prediction says why.

use std::path::Path;

use affordance_world::{Behavior, BehaviorKind, parse_sequence};
use serde::Serialize;

use crate::likeness::{Hand, Heft, Seen, Situation, likeness, likeness_at, reason, signed};
use crate::results::TableJson;
use crate::shape::Shape;

/// An entry without a touch-object, or one that does not act through what
/// its touch meets, is predicted to bind when the objects are at least
/// this alike geometrically (overall, or at the touch; 0..1;
/// [`crate::shape::section_similarity`]: 0.5 is a section that differs by
/// [`crate::shape::SECTION_SCALE_CM`] in all).
pub const PREDICT_THRESHOLD: f64 = 0.5;

/// A familiar object: its name, its shape, its reliable entries.
#[derive(Clone, Debug)]
pub struct Familiar {
    /// The object's name.
    pub object: String,
    /// The shape its learner saw.
    pub shape: Shape,
    /// Its reliable entries.
    pub entries: Vec<Vec<Behavior>>,
    /// Its heft, when the server publishes the object (see
    /// [`Familiar::with_hefts`]).
    pub heft: Option<Heft>,
}

impl Familiar {
    /// Fills in each object's heft from a server's `GetSpec` (left unknown
    /// for an object the server does not hold).
    pub fn with_hefts(familiar: &mut [Familiar], spec: &affordance_proto::v1::Spec) {
        for f in familiar {
            f.heft = Heft::from_spec(spec, &f.object);
        }
    }
}

/// The complete tables in `dir` (`<object>.json`, as `learn` writes them)
/// that record a shape, except `skip`'s. Tables without a shape (written
/// before tables held one) are listed in the second value.
pub fn read_prior(dir: &Path, skip: &str) -> Result<(Vec<Familiar>, Vec<String>), String> {
    let listing = std::fs::read_dir(dir).map_err(|e| format!("--prior {}: {e}", dir.display()))?;
    let mut paths: Vec<_> = listing
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    paths.sort();
    let (mut familiar, mut without) = (Vec::new(), Vec::new());
    for path in paths {
        let Ok(text) = std::fs::read_to_string(&path) else {
            continue;
        };
        // Other JSON files (summaries) are not tables: passed over.
        let Ok(t) = serde_json::from_str::<TableJson>(&text) else {
            continue;
        };
        if t.object == skip || !t.complete {
            continue;
        }
        let Some(shape) = t.shape.clone() else {
            without.push(t.object.clone());
            continue;
        };
        let entries = t
            .entries
            .iter()
            .map(|e| parse_sequence(&e.sequence.join(" ")).map_err(|err| err.to_string()))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| format!("{}: {e}", path.display()))?;
        familiar.push(Familiar {
            object: t.object,
            shape,
            entries,
            heft: None,
        });
    }
    if familiar.is_empty() {
        return Err(format!(
            "--prior {}: no complete table with a shape of another object (learn writes them)",
            dir.display()
        ));
    }
    Ok((familiar, without))
}

/// One entry expected to bind, and why.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Prediction {
    /// The sequence, without h0.
    pub sequence: Vec<String>,
    /// The familiar object whose table holds it.
    pub from: String,
    /// The property that made it carry over (`graspable`, `landed on`,
    /// `hookable from inside`, ...; `alike in shape where it acts` for an
    /// entry that does not act through what its touch meets; `alike along
    /// the axis` for an entry without a touch-object).
    pub property: String,
    /// Why, with the figures (for example "graspable: a 3.5 cm section
    /// between the fingers at the 4 cm opening, as on the stick").
    pub because: String,
    /// How alike the objects are for what the hand meets where the entry
    /// acts (0..1; [`crate::likeness::likeness_at`], the least of its
    /// touches), or overall for an entry without a touch.
    pub likeness: f64,
    /// How alike the objects are for what the hand meets along the whole
    /// main axis (0..1; [`crate::likeness::likeness`]).
    pub object_likeness: f64,
    /// The geometric likeness at the entry's first touch (0..1;
    /// [`Shape::similarity_at`]), the second, published measure.
    pub similarity: f64,
    /// The geometric likeness overall (0..1; [`Shape::similarity`]).
    pub object_similarity: f64,
    /// The offset of the entry's first touch-object (cm), if it has one.
    pub offset_cm: Option<f64>,
    /// The opening (cm) at that touch.
    pub opening_cm: Option<f64>,
}

/// The object to predict for: its shape and, when the server publishes
/// it, its heft.
pub struct NewObject<'a> {
    /// The shape its first observation shows.
    pub shape: &'a Shape,
    /// Its mass against the squeeze.
    pub heft: Option<Heft>,
}

/// How alike the objects are for an entry with a touch-object, and its
/// first touch (offset, opening): the least alike of its touches (the
/// same situation at every point the fingers cover, at the opening the
/// entry has there); 0 for an entry that closes the gripper when the
/// squeeze holds one object and not the other. `None` without a touch.
fn carries(hand: &Hand, new: &Seen, old: &Seen, seq: &[Behavior]) -> Option<(f64, f64, f64)> {
    let touches = hand.touches(seq);
    let &(opening, offset) = touches.first()?;
    let l = touches
        .iter()
        .map(|&(o, x)| likeness_at(hand, new, old, x, o))
        .fold(1.0, f64::min);
    let closes = closes_after_touch(seq);
    let hold_differs = match (new.heft, old.heft) {
        (Some(a), Some(b)) => a.held() != b.held(),
        _ => false,
    };
    Some(if closes && hold_differs { 0.0 } else { l }).map(|l| (l, offset, opening))
}

/// Whether a close-gripper follows the sequence's first touch-object (one
/// before it closes on nothing).
fn closes_after_touch(seq: &[Behavior]) -> bool {
    after_first_touch(seq, BehaviorKind::CloseGripper)
}

/// Whether a behavior of `kind` follows the sequence's first touch-object.
fn after_first_touch(seq: &[Behavior], kind: BehaviorKind) -> bool {
    seq.iter()
        .skip_while(|b| b.kind != BehaviorKind::TouchObject)
        .skip(1)
        .any(|b| b.kind == kind)
}

/// Whether `seq` acts through what its first touch-object meets: it closes
/// the gripper after touching a graspable section, opens it after entering
/// a gap the open fingers hook, or goes on from a landing on the object.
/// An entry that binds otherwise (a wrist turned between the open fingers,
/// an arm moved with the fingers around a bar) binds by something the
/// situation does not describe, so the situation cannot vouch for it.
pub fn uses(situation: &Situation, seq: &[Behavior]) -> bool {
    match situation {
        Situation::Graspable { .. } => after_first_touch(seq, BehaviorKind::CloseGripper),
        Situation::Gap { hookable: true, .. } => after_first_touch(seq, BehaviorKind::OpenGripper),
        Situation::LandsOn { .. } => true,
        _ => false,
    }
}

/// The entries of `familiar` expected to bind on `new`: the familiar
/// objects ranked by how alike they are for the hand along the main axis
/// (then geometrically); from each, every entry whose touch-objects each
/// meet the same situation at every point the fingers cover
/// ([`crate::likeness`]; the squeeze holding both objects or neither when
/// it closes the gripper) and that acts through what its first touch
/// meets ([`uses`]); every other such entry whose objects are
/// geometrically alike at its first touch by at least
/// [`PREDICT_THRESHOLD`]; and every entry without one whose objects are
/// geometrically alike overall by at least that. A
/// sequence found in several tables is predicted once, from the most
/// alike. Most alike first.
pub fn predict(hand: &Hand, new: &NewObject, familiar: &[Familiar]) -> Vec<Prediction> {
    let seen_new = Seen {
        shape: new.shape,
        heft: new.heft,
    };
    let mut ranked: Vec<(&Familiar, Seen, f64, f64)> = familiar
        .iter()
        .map(|f| {
            let old = Seen {
                shape: &f.shape,
                heft: f.heft,
            };
            let l = likeness(hand, &seen_new, &old);
            let g = new.shape.similarity(&f.shape);
            (f, old, l, g)
        })
        .collect();
    ranked.sort_by(|a, b| {
        b.2.total_cmp(&a.2)
            .then_with(|| b.3.total_cmp(&a.3))
            .then_with(|| a.0.object.cmp(&b.0.object))
    });
    let mut out: Vec<Prediction> = Vec::new();
    for (f, old, overall, geometric) in &ranked {
        for seq in &f.entries {
            let p = match carries(hand, &seen_new, old, seq) {
                Some((l, offset, opening)) => {
                    if l < 1.0 {
                        continue;
                    }
                    let similarity = new.shape.similarity_at(&f.shape, offset);
                    let met = seen_new.situation(hand, offset, opening);
                    let (property, because) = if !uses(&met, seq) {
                        // It binds by something the situation does not
                        // say: only the shapes' likeness there vouches.
                        if similarity < PREDICT_THRESHOLD {
                            continue;
                        }
                        (
                            "alike in shape where it acts".to_string(),
                            format!(
                                "{}, but the entry does not act through it; the sections at {} are {:.2} alike to the {}'s",
                                met.property(),
                                signed(offset),
                                similarity,
                                f.object
                            ),
                        )
                    } else {
                        let (property, mut because) =
                            reason(hand, &seen_new, &f.object, offset, opening);
                        if let (true, Some(h)) = (closes_after_touch(seq), new.heft) {
                            because.push_str(&format!(
                                "; {}: {:.2} kg, the squeeze holds {:.1} kg",
                                if h.held() { "held" } else { "not held" },
                                h.mass_kg,
                                h.holds_kg
                            ));
                        }
                        (property, because)
                    };
                    Prediction {
                        sequence: Vec::new(),
                        from: f.object.clone(),
                        property,
                        because,
                        likeness: l,
                        object_likeness: *overall,
                        similarity,
                        object_similarity: *geometric,
                        offset_cm: Some(offset),
                        opening_cm: Some(opening),
                    }
                }
                None => {
                    if *geometric < PREDICT_THRESHOLD {
                        continue;
                    }
                    Prediction {
                        sequence: Vec::new(),
                        from: f.object.clone(),
                        property: "alike along the axis".into(),
                        because: format!(
                            "no touch-object: the sections along the main axis {:.2} alike to the {}'s",
                            geometric, f.object
                        ),
                        likeness: *overall,
                        object_likeness: *overall,
                        similarity: *geometric,
                        object_similarity: *geometric,
                        offset_cm: None,
                        opening_cm: None,
                    }
                }
            };
            let text: Vec<String> = seq.iter().map(|b| b.to_string()).collect();
            let key = |p: &Prediction| (p.likeness, p.object_likeness, p.similarity);
            match out.iter_mut().find(|q| q.sequence == text) {
                Some(q) if key(q) >= key(&p) => {}
                Some(q) => {
                    *q = Prediction {
                        sequence: text,
                        ..p
                    }
                }
                None => out.push(Prediction {
                    sequence: text,
                    ..p
                }),
            }
        }
    }
    out.sort_by(|a, b| {
        b.likeness
            .total_cmp(&a.likeness)
            .then_with(|| b.object_likeness.total_cmp(&a.object_likeness))
            .then_with(|| b.similarity.total_cmp(&a.similarity))
            .then_with(|| a.sequence.cmp(&b.sequence))
    });
    let round = |x: &mut f64| *x = (*x * 1000.0).round() / 1000.0;
    for p in &mut out {
        round(&mut p.likeness);
        round(&mut p.object_likeness);
        round(&mut p.similarity);
        round(&mut p.object_similarity);
    }
    out
}

/// The predictions of `predict --json` as a table to verify: each predicted
/// sequence an entry, judged by the default thresholds.
pub fn prediction_table(text: &str) -> Option<TableJson> {
    let v: serde_json::Value = serde_json::from_str(text).ok()?;
    let entries: Vec<serde_json::Value> = v["predictions"]
        .as_array()?
        .iter()
        .map(|p| {
            serde_json::json!({
                "sequence": p["sequence"], "invariant_cm": {"arm": 0.0, "wrist": 0.0},
                "reproduction_rate": null, "retests": 0, "times_found": 0,
                "found_at_sim_seconds": 0.0, "from_prior": p["from"],
            })
        })
        .collect();
    let table = serde_json::json!({
        "object": v["object"].as_str()?, "seed": 0, "sim_seconds": 0.0,
        "retest_sim_seconds": 0.0, "behaviors_run": 0, "tests_run": 0, "restarts": 0,
        "complete": true, "entries": entries, "behavior_counts": {}, "shared_by_all": [],
        "wrist_frame_detects_all": false, "wrist_at_most_arm": 0,
        "provenance": {
            "version": env!("CARGO_PKG_VERSION"), "seed": 0, "base_seed": 0,
            "budget_sim_seconds": 0.0, "max_len": 4, "retests": 0,
            "min_reproduction": crate::table::DEFAULT_MIN_REPRODUCTION,
            "epsilon_cm": crate::perception::DEFAULT_EPSILON * 100.0,
            "moved_threshold_cm": crate::perception::DEFAULT_MOVED_THRESHOLD * 100.0,
            "sample_every": 10, "dt": 0.005, "solver": "", "servers": [],
        },
    });
    serde_json::from_value(table).ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::likeness::tests::HAND;

    fn familiar(object: &str, boxes: &[[f64; 6]], entries: &[&str]) -> Familiar {
        Familiar {
            object: object.into(),
            shape: Shape {
                boxes_cm: boxes.to_vec(),
            },
            entries: entries.iter().map(|e| parse_sequence(e).unwrap()).collect(),
            heft: None,
        }
    }

    const BAR: [f64; 6] = [-15.0, 15.0, -1.25, 1.25, -1.25, 1.25];

    fn fresh(shape: &Shape) -> NewObject<'_> {
        NewObject { shape, heft: None }
    }

    #[test]
    fn a_thick_stick_and_wider_legs_get_the_grasps_and_hooks_the_geometry_missed() {
        let stick = familiar(
            "stick",
            &[BAR],
            &["touch-object(0) close-gripper lift-arm(+20)"],
        );
        let h_frame = familiar(
            "h-frame",
            &[
                [-15.0, 15.0, 3.75, 6.25, -1.25, 1.25],
                [-15.0, 15.0, -6.25, -3.75, -1.25, 1.25],
                [-1.25, 1.25, -3.75, 3.75, -1.25, 1.25],
            ],
            &["touch-object(+10) open-gripper rotate-arm(+20)"],
        );
        let thick = Shape {
            boxes_cm: vec![[-15.0, 15.0, -1.75, 1.75, -1.75, 1.75]],
        };
        let p = predict(&HAND, &fresh(&thick), &[stick.clone(), h_frame.clone()]);
        assert_eq!(p.len(), 1, "{p:?}");
        assert_eq!(p[0].from, "stick");
        assert!(
            p[0].similarity < PREDICT_THRESHOLD,
            "the geometry alone says {}",
            p[0].similarity
        );
        assert!(
            p[0].because.starts_with("graspable: a 3.5 cm section"),
            "{}",
            p[0].because
        );
        // Legs 1 cm farther out: still within the open fingers' reach.
        let wider = Shape {
            boxes_cm: vec![
                [-15.0, 15.0, 4.75, 7.25, -1.25, 1.25],
                [-15.0, 15.0, -7.25, -4.75, -1.25, 1.25],
                [-1.25, 1.25, -4.75, 4.75, -1.25, 1.25],
            ],
        };
        let p = predict(&HAND, &fresh(&wider), &[stick.clone(), h_frame.clone()]);
        assert_eq!(p.len(), 1, "{p:?}");
        assert_eq!(
            (p[0].from.as_str(), p[0].property.as_str()),
            ("h-frame", "hookable from inside")
        );
        // A squeeze that holds the stick but not the new object: no grasp.
        let heavy = NewObject {
            shape: &thick,
            heft: Some(Heft {
                mass_kg: 5.0,
                holds_kg: 4.2,
            }),
        };
        let light = Familiar {
            heft: Some(Heft {
                mass_kg: 0.1,
                holds_kg: 4.2,
            }),
            ..stick
        };
        assert!(predict(&HAND, &heavy, &[light]).is_empty());
    }

    #[test]
    fn an_entry_that_does_not_act_through_its_touch_needs_the_shapes_alike_there() {
        // On the stick: a grasp, and a turn of the arm with the fingers
        // around the bar (no close-gripper).
        let stick = familiar(
            "stick",
            &[BAR],
            &[
                "touch-object(0) close-gripper lift-arm(+20)",
                "touch-object(0) rotate-arm(+20)",
            ],
        );
        // A thicker bar: graspable still, but only the grasp acts through it.
        let thick = Shape {
            boxes_cm: vec![[-15.0, 15.0, -1.75, 1.75, -1.75, 1.75]],
        };
        let p = predict(&HAND, &fresh(&thick), std::slice::from_ref(&stick));
        let seqs: Vec<String> = p.iter().map(|p| p.sequence.join(" ")).collect();
        assert_eq!(seqs, ["touch-object(0) close-gripper lift-arm(+20)"]);
        // The same bar: both, the turn by the shapes' likeness, saying so.
        let same = Shape {
            boxes_cm: vec![BAR],
        };
        let p = predict(&HAND, &fresh(&same), std::slice::from_ref(&stick));
        assert_eq!(p.len(), 2, "{p:?}");
        let turn = p
            .iter()
            .find(|p| p.sequence.join(" ") == "touch-object(0) rotate-arm(+20)")
            .unwrap();
        assert_eq!(turn.property, "alike in shape where it acts");
        assert!(
            turn.because.starts_with(
                "graspable, but the entry does not act through it; the sections at 0 are 1.00 alike"
            ),
            "{}",
            turn.because
        );
        // A hook needs the gripper opened after the touch.
        let frame = |gap: f64| {
            vec![
                [-15.0, 15.0, gap / 2.0, gap / 2.0 + 2.5, -1.25, 1.25],
                [-15.0, 15.0, -gap / 2.0 - 2.5, -gap / 2.0, -1.25, 1.25],
                [-1.25, 1.25, -gap / 2.0, gap / 2.0, -1.25, 1.25],
            ]
        };
        let h_frame = familiar(
            "h-frame",
            &frame(7.5),
            &[
                "touch-object(+10) open-gripper lift-arm(+20)",
                "touch-object(+10) rotate-arm(+20)",
            ],
        );
        let wider = Shape {
            boxes_cm: frame(9.5),
        };
        let p = predict(&HAND, &fresh(&wider), &[h_frame]);
        let seqs: Vec<String> = p.iter().map(|p| p.sequence.join(" ")).collect();
        assert_eq!(seqs, ["touch-object(+10) open-gripper lift-arm(+20)"]);
        assert_eq!(p[0].property, "hookable from inside");
        // A landing carries whatever follows: the fingers rest on a flange.
        let flange = [-1.0, 1.0, -4.5, 4.5, -4.5, 4.5];
        let spindle = familiar(
            "spindle",
            &[BAR, flange],
            &["touch-object(0) rotate-arm(+20)"],
        );
        let thicker = Shape {
            boxes_cm: vec![[-15.0, 15.0, -1.75, 1.75, -1.75, 1.75], flange],
        };
        let p = predict(&HAND, &fresh(&thicker), &[spindle]);
        assert_eq!(p.len(), 1, "{p:?}");
        assert_eq!(p[0].property, "landed on");
    }

    #[test]
    fn a_grasp_carries_over_where_the_sections_match_and_not_elsewhere() {
        let stick = familiar(
            "stick",
            &[BAR],
            &[
                "touch-object(-10) close-gripper",
                "touch-object(0) close-gripper",
                "touch-object(+10) close-gripper",
            ],
        );
        let spindle = familiar(
            "spindle",
            &[BAR, [-1.0, 1.0, -4.5, 4.5, -4.5, 4.5]],
            &["touch-object(+10) close-gripper"],
        );
        // A bar with a block at its +u end (a mallet-like object).
        let new = Shape {
            boxes_cm: vec![BAR, [9.0, 15.0, -4.5, 4.5, -3.0, 3.0]],
        };
        let p = predict(&HAND, &fresh(&new), &[stick, spindle]);
        let seqs: Vec<String> = p.iter().map(|p| p.sequence.join(" ")).collect();
        assert_eq!(
            seqs,
            [
                "touch-object(-10) close-gripper",
                "touch-object(0) close-gripper"
            ]
        );
        assert!(p.iter().all(|p| p.from == "stick" && p.similarity == 1.0));
        assert!(
            p.iter()
                .all(|p| p.property == "graspable" && p.likeness == 1.0)
        );
        assert_eq!(p[0].offset_cm, Some(-10.0));
        assert_eq!(p[0].opening_cm, Some(4.0));
    }

    #[test]
    fn an_entry_without_a_touch_needs_the_whole_objects_alike() {
        let beam = familiar(
            "beam",
            &[[-15.0, 15.0, -5.0, 5.0, -2.5, 2.5]],
            &["lower-arm(0)"],
        );
        let like = Shape {
            boxes_cm: vec![[-15.0, 15.0, -5.0, 5.0, -2.5, 2.6]],
        };
        assert_eq!(
            predict(&HAND, &fresh(&like), std::slice::from_ref(&beam)).len(),
            1
        );
        let bar = Shape {
            boxes_cm: vec![BAR],
        };
        assert!(predict(&HAND, &fresh(&bar), &[beam]).is_empty());
    }
}
