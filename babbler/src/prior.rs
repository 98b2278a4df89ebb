//! Affordances carried over from familiar objects (the paper's future work:
//! "learn the affordances of a new object by relating them to the
//! affordances of familiar objects"). The reliable tables of familiar
//! objects, each with the shape its learner saw ([`crate::shape`]), are
//! ranked by how alike their objects are to the new one; each reliable
//! entry is expected to bind on the new object when the two objects are
//! alike where the entry acts: around the offset of its touch-object, or
//! along the whole main axis for an entry without one.

use std::path::Path;

use affordance_world::{Behavior, BehaviorKind, parse_sequence};
use serde::Serialize;

use crate::results::TableJson;
use crate::shape::Shape;

/// An entry is predicted to bind when the objects are at least this alike
/// where it acts (0..1; [`crate::shape::section_similarity`]: 0.5 is a
/// section that differs by [`crate::shape::SECTION_SCALE_CM`] in all).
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
    /// How alike the objects are where the entry acts (0..1).
    pub similarity: f64,
    /// How alike the objects are overall (0..1).
    pub object_similarity: f64,
    /// The offset of the entry's touch-object (cm), if it has one.
    pub offset_cm: Option<f64>,
}

/// The touch-object offset of a sequence, if it has one (its last).
pub fn touch_offset(sequence: &[Behavior]) -> Option<f64> {
    sequence
        .iter()
        .rev()
        .find(|b| b.kind == BehaviorKind::TouchObject)
        .map(|b| b.parameter)
}

/// The entries of `familiar` expected to bind on an object of `shape`: the
/// familiar objects ranked by overall likeness, and from each the entries
/// whose likeness where they act reaches [`PREDICT_THRESHOLD`]; a sequence
/// found in several tables is predicted once, from the most alike. Most
/// alike first.
pub fn predict(shape: &Shape, familiar: &[Familiar]) -> Vec<Prediction> {
    let mut ranked: Vec<(&Familiar, f64)> = familiar
        .iter()
        .map(|f| (f, shape.similarity(&f.shape)))
        .collect();
    ranked.sort_by(|a, b| {
        b.1.total_cmp(&a.1)
            .then_with(|| a.0.object.cmp(&b.0.object))
    });
    let mut out: Vec<Prediction> = Vec::new();
    for (f, overall) in ranked {
        for seq in &f.entries {
            let offset = touch_offset(seq);
            let local = match offset {
                Some(x) => shape.similarity_at(&f.shape, x),
                None => overall,
            };
            if local < PREDICT_THRESHOLD {
                continue;
            }
            let text: Vec<String> = seq.iter().map(|b| b.to_string()).collect();
            match out.iter_mut().find(|p| p.sequence == text) {
                Some(p) if p.similarity >= local => {}
                Some(p) => {
                    p.from = f.object.clone();
                    p.similarity = local;
                    p.object_similarity = overall;
                }
                None => out.push(Prediction {
                    sequence: text,
                    from: f.object.clone(),
                    similarity: local,
                    object_similarity: overall,
                    offset_cm: offset,
                }),
            }
        }
    }
    out.sort_by(|a, b| {
        b.similarity
            .total_cmp(&a.similarity)
            .then_with(|| b.object_similarity.total_cmp(&a.object_similarity))
            .then_with(|| a.sequence.cmp(&b.sequence))
    });
    for p in &mut out {
        p.similarity = (p.similarity * 1000.0).round() / 1000.0;
        p.object_similarity = (p.object_similarity * 1000.0).round() / 1000.0;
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

    fn familiar(object: &str, boxes: &[[f64; 6]], entries: &[&str]) -> Familiar {
        Familiar {
            object: object.into(),
            shape: Shape {
                boxes_cm: boxes.to_vec(),
            },
            entries: entries.iter().map(|e| parse_sequence(e).unwrap()).collect(),
        }
    }

    const BAR: [f64; 6] = [-15.0, 15.0, -1.25, 1.25, -1.25, 1.25];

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
        let p = predict(&new, &[stick, spindle]);
        let seqs: Vec<String> = p.iter().map(|p| p.sequence.join(" ")).collect();
        assert_eq!(
            seqs,
            [
                "touch-object(-10) close-gripper",
                "touch-object(0) close-gripper"
            ]
        );
        assert!(p.iter().all(|p| p.from == "stick" && p.similarity == 1.0));
        assert_eq!(p[0].offset_cm, Some(-10.0));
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
        assert_eq!(predict(&like, std::slice::from_ref(&beam)).len(), 1);
        let bar = Shape {
            boxes_cm: vec![BAR],
        };
        assert!(predict(&bar, &[beam]).is_empty());
    }
}
