//! An object's shape as the learner sees it: from the corners of the first
//! observation alone (docs/world.md: 8 corners per box, box by box, each box's
//! corners in a published order), never from a catalogue. The first box's
//! corners give the object's axes (`u` along its main axis, `v` across it,
//! `w` up) and its centre the origin; every box becomes its extent in that
//! frame. What a behavior meets at a point of the main axis is the object's
//! *section* there: the intervals across `v` that it fills, and its height.
//! Two objects are alike at an offset when their sections around it are;
//! alike overall when their sections are along the whole axis.

use serde::{Deserialize, Serialize};

use crate::perception::Layout;

/// Half the span (cm) along the main axis that a touch at an offset meets:
/// a finger is 2 cm wide, and a placement moves the object a little.
pub const TOUCH_HALF_SPAN_CM: f64 = 1.5;
/// Differences in a section (cm, summed over its edges and height) at which
/// two sections count as half alike.
pub const SECTION_SCALE_CM: f64 = 1.0;
/// Sections are compared every this many cm.
const STEP_CM: f64 = 0.5;

/// An object's boxes in its own frame, as seen.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Shape {
    /// Each box's `[u_min, u_max, v_min, v_max, w_min, w_max]` (cm), in the
    /// frame of the first box, whose centre is the origin.
    pub boxes_cm: Vec<[f64; 6]>,
}

/// What the object fills across its main axis at one point of it.
#[derive(Clone, Debug, PartialEq)]
pub struct Section {
    /// Filled intervals across `v` (cm), merged, in order.
    pub intervals: Vec<(f64, f64)>,
    /// Height: the top of what is there (cm above the first box's centre).
    pub top: f64,
}

impl Shape {
    /// The shape in an observation with `corner_count` corners (`None` when
    /// it has no whole box, or its first box has no extent).
    pub fn from_observation(layout: &Layout, values: &[f32], corner_count: usize) -> Option<Shape> {
        let boxes = corner_count / 8;
        if boxes == 0 || values.len() < layout.corners_offset + 3 * corner_count {
            return None;
        }
        let c = |i: usize| layout.corner(values, i);
        let origin = (0..8).map(c).sum::<nalgebra::Vector3<f64>>() / 8.0;
        let axis = |to: usize| (c(to) - c(0)).try_normalize(1e-9);
        let (u, v, w) = (axis(1)?, axis(3)?, axis(4)?);
        let boxes_cm = (0..boxes)
            .map(|b| {
                let mut e = [f64::MAX, f64::MIN, f64::MAX, f64::MIN, f64::MAX, f64::MIN];
                for k in 0..8 {
                    let p = c(8 * b + k) - origin;
                    for (a, dir) in [u, v, w].iter().enumerate() {
                        // To the half millimetre.
                        let x = (p.dot(dir) * 2000.0).round() / 20.0;
                        e[2 * a] = e[2 * a].min(x);
                        e[2 * a + 1] = e[2 * a + 1].max(x);
                    }
                }
                e
            })
            .collect();
        Some(Shape { boxes_cm })
    }

    /// The section at `u` (cm).
    pub fn section(&self, u: f64) -> Section {
        let mut spans: Vec<(f64, f64)> = Vec::new();
        let mut top = f64::MIN;
        for b in &self.boxes_cm {
            if b[0] <= u && u <= b[1] {
                spans.push((b[2], b[3]));
                top = top.max(b[5]);
            }
        }
        spans.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut intervals: Vec<(f64, f64)> = Vec::new();
        for (lo, hi) in spans {
            match intervals.last_mut() {
                Some(last) if lo <= last.1 + 1e-6 => last.1 = last.1.max(hi),
                _ => intervals.push((lo, hi)),
            }
        }
        Section {
            intervals,
            top: if top == f64::MIN { 0.0 } else { top },
        }
    }

    /// The extent along the main axis (cm).
    pub fn u_range(&self) -> (f64, f64) {
        self.boxes_cm
            .iter()
            .fold((f64::MAX, f64::MIN), |(lo, hi), b| {
                (lo.min(b[0]), hi.max(b[1]))
            })
    }

    /// How alike the two objects are where a touch at `offset_cm` lands:
    /// the least alike of their sections within [`TOUCH_HALF_SPAN_CM`]
    /// of it, 0 (nothing alike) to 1 (the same).
    pub fn similarity_at(&self, other: &Shape, offset_cm: f64) -> f64 {
        let n = (2.0 * TOUCH_HALF_SPAN_CM / STEP_CM).round() as i32;
        (0..=n)
            .map(|i| offset_cm - TOUCH_HALF_SPAN_CM + f64::from(i) * STEP_CM)
            .map(|u| section_similarity(&self.section(u), &other.section(u)))
            .fold(1.0, f64::min)
    }

    /// How alike the two objects are along their whole main axis: the mean
    /// likeness of their sections over the span either fills.
    pub fn similarity(&self, other: &Shape) -> f64 {
        let (a, b) = (self.u_range(), other.u_range());
        let (lo, hi) = (a.0.min(b.0), a.1.max(b.1));
        let n = ((hi - lo) / STEP_CM).floor() as i32;
        if n < 1 {
            return 0.0;
        }
        let sum: f64 = (0..=n)
            .map(|i| lo + f64::from(i) * STEP_CM)
            .map(|u| section_similarity(&self.section(u), &other.section(u)))
            .sum();
        sum / f64::from(n + 1)
    }

    /// Boxes seen.
    pub fn box_count(&self) -> usize {
        self.boxes_cm.len()
    }
}

/// 1 for the same section, falling with the differences of its edges and
/// height ([`SECTION_SCALE_CM`] of them halve it); 0 when one is empty and
/// the other not, or they fill a different number of intervals (a bar
/// against two legs with a gap between them).
pub fn section_similarity(a: &Section, b: &Section) -> f64 {
    if a.intervals.len() != b.intervals.len() {
        return 0.0;
    }
    if a.intervals.is_empty() {
        return 1.0;
    }
    let edges: f64 = a
        .intervals
        .iter()
        .zip(&b.intervals)
        .map(|(x, y)| (x.0 - y.0).abs() + (x.1 - y.1).abs())
        .sum();
    let d = edges + (a.top - b.top).abs();
    0.5f64.powf(d / SECTION_SCALE_CM)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bar() -> [f64; 6] {
        [-15.0, 15.0, -1.25, 1.25, -1.25, 1.25]
    }

    fn shape(boxes: &[[f64; 6]]) -> Shape {
        Shape {
            boxes_cm: boxes.to_vec(),
        }
    }

    #[test]
    fn sections_merge_overlapping_boxes_and_keep_gaps() {
        let spindle = shape(&[bar(), [-1.0, 1.0, -4.5, 4.5, -4.5, 4.5]]);
        assert_eq!(spindle.section(0.0).intervals, vec![(-4.5, 4.5)]);
        assert_eq!(spindle.section(10.0).intervals, vec![(-1.25, 1.25)]);
        let legs = shape(&[
            [-15.0, 15.0, 3.75, 6.25, -1.25, 1.25],
            [-15.0, 15.0, -6.25, -3.75, -1.25, 1.25],
        ]);
        assert_eq!(legs.section(0.0).intervals.len(), 2);
        assert!(legs.section(20.0).intervals.is_empty());
    }

    #[test]
    fn a_stick_is_like_a_spindle_away_from_its_flange_and_not_at_it() {
        let stick = shape(&[bar()]);
        let spindle = shape(&[bar(), [-1.0, 1.0, -4.5, 4.5, -4.5, 4.5]]);
        assert_eq!(stick.similarity_at(&spindle, 10.0), 1.0);
        assert!(stick.similarity_at(&spindle, 0.0) < 0.01);
        let s = stick.similarity(&spindle);
        assert!(s > 0.8 && s < 1.0, "{s}");
        assert_eq!(stick.similarity(&stick), 1.0);
        // A thicker bar is somewhat alike everywhere.
        let thick = shape(&[[-15.0, 15.0, -2.0, 2.0, -2.0, 2.0]]);
        let t = stick.similarity_at(&thick, 0.0);
        assert!(t > 0.1 && t < 0.5, "{t}");
    }

    #[test]
    fn the_shape_is_read_from_the_corners_in_any_pose() {
        // A 30 × 2.5 × 2.5 cm bar and a block at u 9..15, turned 30° about
        // the vertical and shifted, as corners of an observation.
        let layout = Layout {
            markers_offset: 0,
            corners_offset: 0,
            touch: None,
            frames: Vec::new(),
        };
        let (s, c) = (0.5f64, 0.75f64.sqrt());
        let mut values = Vec::new();
        for (centre, size) in [
            ([0.0, 0.0, 0.0], [0.3, 0.025, 0.025]),
            ([0.12, 0.0, 0.0], [0.06, 0.09, 0.06]),
        ] {
            // The published corner order.
            for g in affordance_world::catalogue::BOX_CORNER_SIGNS {
                let p: [f64; 3] =
                    std::array::from_fn(|k| centre[k] + f64::from(g[k]) * size[k] / 2.0);
                let world = [
                    c * p[0] - s * p[1] + 0.3,
                    s * p[0] + c * p[1] - 0.1,
                    p[2] + 0.5,
                ];
                values.extend(world.map(|x| x as f32));
            }
        }
        let shape = Shape::from_observation(&layout, &values, 16).unwrap();
        let close = |a: [f64; 6], b: [f64; 6]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 0.05);
        assert!(close(shape.boxes_cm[0], bar()), "{:?}", shape.boxes_cm);
        assert!(
            close(shape.boxes_cm[1], [9.0, 15.0, -4.5, 4.5, -3.0, 3.0]),
            "{:?}",
            shape.boxes_cm
        );
    }
}
