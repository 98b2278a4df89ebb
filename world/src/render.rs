//! Pictures of a world, drawn on the CPU. This module owns the two cameras
//! ([`CameraView::Overhead`], the observation's, and [`CameraView::Oblique`]),
//! a z-buffered triangle rasteriser that draws every cuboid collider of the
//! scene (table, floor, arm links, fingers, the object's boxes) with flat
//! Lambert shading and the shadows the arm and the object cast, and the RGB
//! [`Image`] with its PNG encoding. It only reads the world.
//!
//! The rasteriser is written here rather than taken from a crate: the scene is
//! a dozen boxes, the servers have no GPU, and no maintained pure-Rust CPU 3-D
//! rasteriser fits; a flat-shaded z-buffer is shorter than any adapter to one.

use std::fmt;
use std::str::FromStr;

use rapier3d::prelude::*;

use crate::behavior::Behavior;
use crate::observation::CAMERA_POSITION;
use crate::scene::FLOOR_HEIGHT;
use crate::world::{StepResult, World, WorldError};

/// Default image width (pixels).
pub const DEFAULT_WIDTH: u32 = 320;
/// Default image height (pixels).
pub const DEFAULT_HEIGHT: u32 = 240;
/// Accepted widths and heights (pixels).
pub const SIZE_RANGE: std::ops::RangeInclusive<u32> = 16..=2048;

/// Colour of the table top, RGB 0..1 before shading.
pub const TABLE_COLOR: [f32; 3] = [0.80, 0.78, 0.72];
/// Colour of the floor.
pub const FLOOR_COLOR: [f32; 3] = [0.40, 0.38, 0.36];
/// Colour where no surface is hit.
pub const BACKGROUND_COLOR: [f32; 3] = [0.16, 0.18, 0.21];
/// Colours of the arm links: waist, upper arm, forearm, wrist, hand (in
/// [`Link`](crate::robot::Link) order).
pub const LINK_COLORS: [[f32; 3]; 5] = [
    [0.50, 0.52, 0.55],
    [0.62, 0.63, 0.66],
    [0.50, 0.52, 0.55],
    [0.38, 0.39, 0.42],
    [0.30, 0.31, 0.34],
];
/// Colour of both fingers.
pub const FINGER_COLOR: [f32; 3] = [0.18, 0.18, 0.20];

/// Direction towards the light (world frame, normalised when used): high,
/// from ahead of the robot and to its left, so that the faces that point
/// up, ahead and left each get their own shade.
pub const LIGHT_DIRECTION: [f32; 3] = [0.4, 0.3, 1.0];
/// Share of a colour that every face gets, lit or not.
pub const AMBIENT: f32 = 0.35;

/// Nearest depth drawn (m): faces are clipped there, so the floor that
/// reaches behind the oblique camera still draws.
const NEAR: f32 = 0.01;

/// The oblique camera's position and the point it looks at (world, m): in
/// front of the table and to the robot's right, above the work area.
const OBLIQUE_EYE: [f32; 3] = [0.85, -0.95, 0.65];
const OBLIQUE_TARGET: [f32; 3] = [0.22, 0.0, 0.18];

/// Half the field of view of each camera, as tangents `[across, down]`.
/// The focal length is the largest that keeps both in view, so any aspect
/// ratio shows at least that field. Overhead: ±0.73 m across and ±0.55 m
/// along x at the table, from 1.5 m up: the whole table top with its edges,
/// which holds every placement, the whole reachable zone and the base.
const OVERHEAD_FIT: [f32; 2] = [0.733 / 1.5, 0.55 / 1.5];
/// Oblique: about 52° × 40°, the arm in its start posture and the work area.
const OBLIQUE_FIT: [f32; 2] = [0.485, 0.364];

mod camera;
mod frames;
mod raster;

pub use camera::*;
pub use frames::*;
use raster::*;

/// An RGB image, 8 bits per channel, rows top to bottom.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    /// Width (pixels).
    pub width: u32,
    /// Height (pixels).
    pub height: u32,
    /// `width × height × 3` bytes: R, G, B of each pixel, row by row.
    pub rgb: Vec<u8>,
}

impl Image {
    /// The colour of pixel `(x, y)`, `x` from the left and `y` from the top.
    ///
    /// # Panics
    /// If the pixel is outside the image, as slice indexing does.
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        assert!(
            x < self.width && y < self.height,
            "pixel ({x}, {y}) is outside the image"
        );
        let i = 3 * (y as usize * self.width as usize + x as usize);
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// The image as a PNG file.
    pub fn to_png(&self) -> Result<Vec<u8>, RenderError> {
        let fail = |e: png::EncodingError| RenderError::Png(e.to_string());
        let mut out = Vec::new();
        let mut encoder = png::Encoder::new(&mut out, self.width, self.height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        // Flat-shaded pictures compress well even at the fast setting, which
        // keeps encoding a 320×240 frame near 0.13 ms, a tenth of drawing it.
        encoder.set_compression(png::Compression::Fast);
        let mut writer = encoder.write_header().map_err(fail)?;
        writer.write_image_data(&self.rgb).map_err(fail)?;
        writer.finish().map_err(fail)?;
        Ok(out)
    }
}

/// Draws `world` from `view` as a `width` × `height` image.
pub fn render(
    world: &World,
    view: CameraView,
    width: u32,
    height: u32,
) -> Result<Image, RenderError> {
    let camera = Camera::new(view, width, height)?;
    Ok(render_with(world, &camera))
}

/// Draws `world` through `camera`.
pub fn render_with(world: &World, camera: &Camera) -> Image {
    let solids = solids(world);
    let mut raster = Raster::new(camera.width, camera.height);
    for solid in &solids {
        raster.cuboid(camera, solid);
    }
    let casters: Vec<&Solid> = solids.iter().filter(|s| s.casts_shadow).collect();
    // About one texel per pixel of the picture's larger side.
    let size = camera.width.max(camera.height).clamp(256, 1024) as usize;
    let shadows = ShadowMap::new(&casters, size);
    Image {
        width: camera.width,
        height: camera.height,
        rgb: raster.resolve(camera, shadows.as_ref()),
    }
}

#[cfg(test)]
mod tests;
