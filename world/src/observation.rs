//! The observation of docs/world.md: 23 body markers, 5 tactile activations, the
//! object's colour and up to 24 object corners, in camera coordinates; as a
//! struct and as the flat 149 floats, with the bounds the flat form keeps.

use crate::catalogue::MAX_CORNERS;
use crate::robot::{MARKERS, TACTILE_CAP, TACTILE_SENSORS};

/// Camera position, world frame (m).
pub const CAMERA_POSITION: [f32; 3] = [0.35, 0.0, 1.5];

/// Number of floats in the flat observation.
pub const FLAT_LEN: usize = MARKERS.len() * 3 + TACTILE_SENSORS.len() + 3 + MAX_CORNERS * 3;

/// World point → camera coordinates. The camera looks straight down:
/// `x_c = −y` (image right), `y_c = −x` (image down), `z_c = −z` (optical axis),
/// measured from the camera.
pub fn world_to_camera(p: [f32; 3]) -> [f32; 3] {
    [
        -(p[1] - CAMERA_POSITION[1]),
        -(p[0] - CAMERA_POSITION[0]),
        -(p[2] - CAMERA_POSITION[2]),
    ]
}

/// Camera coordinates → world point (the inverse of [`world_to_camera`]).
pub fn camera_to_world(c: [f32; 3]) -> [f32; 3] {
    [
        CAMERA_POSITION[0] - c[1],
        CAMERA_POSITION[1] - c[0],
        CAMERA_POSITION[2] - c[2],
    ]
}

/// One observation.
#[derive(Clone, Debug, PartialEq)]
pub struct Observation {
    /// Body markers, camera coordinates (m), in [`MARKERS`] order.
    pub markers: [[f32; 3]; 23],
    /// Tactile activations (N), in [`TACTILE_SENSORS`] order, capped at 200 N.
    pub touch: [f32; 5],
    /// The object's colour, RGB 0..1.
    pub color: [f32; 3],
    /// Object corners, camera coordinates (m); only the first
    /// `corner_count` are used, the rest are zero.
    pub corners: [[f32; 3]; MAX_CORNERS],
    /// How many corner slots are used.
    pub corner_count: usize,
    /// Simulated seconds since the world was created.
    pub sim_time: f64,
}

impl Observation {
    /// The flat layout: markers (69), touch (5), colour (3), corners (72).
    pub fn flat(&self) -> Vec<f32> {
        let mut v = Vec::with_capacity(FLAT_LEN);
        self.write_flat(&mut v);
        v
    }

    /// Appends the flat layout to `out`.
    pub fn write_flat(&self, out: &mut Vec<f32>) {
        out.extend(self.markers.iter().flatten());
        out.extend(self.touch);
        out.extend(self.color);
        out.extend(self.corners.iter().flatten());
    }

    /// The used corners.
    pub fn used_corners(&self) -> &[[f32; 3]] {
        &self.corners[..self.corner_count]
    }
}

/// One named block of the flat layout.
#[derive(Clone, Copy, Debug)]
pub struct LayoutBlock {
    /// Block name.
    pub name: &'static str,
    /// Offset of the first float.
    pub offset: usize,
    /// Number of floats.
    pub len: usize,
    /// Unit of every float.
    pub unit: &'static str,
    /// Smallest value any float of the block takes.
    pub low: f32,
    /// Largest value any float of the block takes.
    pub high: f32,
}

/// Bound on |x_c| and |y_c| (m): the floor under the table is 8 m square.
pub const PLANAR_BOUND: f32 = 5.0;
/// Bounds on z_c (m): nothing rises above the camera; the floor is 0.75 m
/// below the table.
pub const DEPTH_BOUNDS: [f32; 2] = [0.0, 2.5];

/// The flat layout, block by block, with its bounds.
pub const LAYOUT: [LayoutBlock; 4] = [
    LayoutBlock {
        name: "markers",
        offset: 0,
        len: 69,
        unit: "m",
        low: -PLANAR_BOUND,
        high: PLANAR_BOUND,
    },
    LayoutBlock {
        name: "touch",
        offset: 69,
        len: 5,
        unit: "N",
        low: 0.0,
        high: TACTILE_CAP,
    },
    LayoutBlock {
        name: "color",
        offset: 74,
        len: 3,
        unit: "1",
        low: 0.0,
        high: 1.0,
    },
    LayoutBlock {
        name: "corners",
        offset: 77,
        len: 72,
        unit: "m",
        low: -PLANAR_BOUND,
        high: PLANAR_BOUND,
    },
];

/// Per-float bounds of the flat observation, `(low, high)`. Positions are
/// bounded per axis (x_c, y_c: ±[`PLANAR_BOUND`]; z_c: [`DEPTH_BOUNDS`]).
/// The world keeps every observation inside them: a point that would leave
/// them (an object fallen off the floor) is clamped, and the object is then
/// out of reach anyway.
pub fn flat_bounds() -> (Vec<f32>, Vec<f32>) {
    let mut low = Vec::with_capacity(FLAT_LEN);
    let mut high = Vec::with_capacity(FLAT_LEN);
    for block in LAYOUT {
        for i in 0..block.len {
            let (lo, hi) = if block.unit == "m" && i % 3 == 2 {
                (DEPTH_BOUNDS[0], DEPTH_BOUNDS[1])
            } else {
                (block.low, block.high)
            };
            low.push(lo);
            high.push(hi);
        }
    }
    (low, high)
}

/// Clamps a camera-frame point into the published bounds.
pub fn clamp_camera_point(c: [f32; 3]) -> [f32; 3] {
    [
        c[0].clamp(-PLANAR_BOUND, PLANAR_BOUND),
        c[1].clamp(-PLANAR_BOUND, PLANAR_BOUND),
        c[2].clamp(DEPTH_BOUNDS[0], DEPTH_BOUNDS[1]),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_flat_layout_has_149_floats_in_spec_order() {
        assert_eq!(FLAT_LEN, 149);
        let mut end = 0;
        for b in LAYOUT {
            assert_eq!(b.offset, end, "{}", b.name);
            end += b.len;
        }
        assert_eq!(end, FLAT_LEN);
        let (lo, hi) = flat_bounds();
        assert_eq!(lo.len(), 149);
        assert!(
            lo.iter()
                .zip(&hi)
                .all(|(l, h)| l < h && l.is_finite() && h.is_finite())
        );
    }

    #[test]
    fn the_camera_looks_down_with_image_axes_as_specified() {
        // A point ahead of the camera's foot (larger x) is up in the image (−y_c);
        // a point to the robot's left (+y) is left in the image (−x_c).
        let c = world_to_camera([0.45, 0.1, 0.0]);
        assert!((c[0] + 0.1).abs() < 1e-6);
        assert!((c[1] + 0.1).abs() < 1e-6);
        assert!((c[2] - 1.5).abs() < 1e-6);
        let back = camera_to_world(c);
        assert!((back[0] - 0.45).abs() < 1e-6 && (back[1] - 0.1).abs() < 1e-6);
    }
}
