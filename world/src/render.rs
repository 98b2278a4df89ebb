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

/// Which camera draws a picture.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CameraView {
    /// The observation's camera: 1.5 m above the table, looking straight
    /// down, the robot's base at the bottom of the image and its left on the
    /// image's left.
    Overhead,
    /// From in front of the table and to the robot's right, looking down at
    /// the work area: shows the arm's posture and the gripper's height.
    Oblique,
}

impl CameraView {
    /// Both views.
    pub const ALL: [CameraView; 2] = [CameraView::Overhead, CameraView::Oblique];

    /// The name users type.
    pub fn name(self) -> &'static str {
        match self {
            CameraView::Overhead => "overhead",
            CameraView::Oblique => "oblique",
        }
    }
}

impl fmt::Display for CameraView {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for CameraView {
    type Err = RenderError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let wanted = s.trim().to_ascii_lowercase();
        CameraView::ALL
            .into_iter()
            .find(|v| v.name() == wanted)
            .ok_or_else(|| RenderError::UnknownView(crate::text::excerpt(s)))
    }
}

/// A picture the renderer cannot make.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum RenderError {
    /// A width or height outside [`SIZE_RANGE`].
    #[error(
        "image size {width}x{height} is invalid: width and height must be within {}..={} pixels",
        SIZE_RANGE.start(),
        SIZE_RANGE.end()
    )]
    Size {
        /// Given width.
        width: u32,
        /// Given height.
        height: u32,
    },
    /// A camera name that is not `overhead` or `oblique`.
    #[error("unknown camera view {0}: expected overhead or oblique")]
    UnknownView(String),
    /// The PNG encoder failed (it does not for a well-formed [`Image`]).
    #[error("PNG encoding failed: {0}")]
    Png(String),
}

fn check_size(width: u32, height: u32) -> Result<(), RenderError> {
    if SIZE_RANGE.contains(&width) && SIZE_RANGE.contains(&height) {
        Ok(())
    } else {
        Err(RenderError::Size { width, height })
    }
}

/// A pinhole camera for one image size. Camera coordinates: `x` to the
/// image's right, `y` down the image, `z` along the optical axis, from the
/// camera's position (m); for [`CameraView::Overhead`] they are exactly
/// [`world_to_camera`](crate::observation::world_to_camera)'s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    eye: Vector,
    right: Vector,
    down: Vector,
    forward: Vector,
    /// Focal length (pixels).
    focal: f32,
    width: u32,
    height: u32,
}

impl Camera {
    /// The camera of `view` for a `width` × `height` image.
    pub fn new(view: CameraView, width: u32, height: u32) -> Result<Self, RenderError> {
        check_size(width, height)?;
        let (eye, right, down, forward, fit) = match view {
            CameraView::Overhead => (
                Vector::from(CAMERA_POSITION),
                -Vector::Y,
                -Vector::X,
                -Vector::Z,
                OVERHEAD_FIT,
            ),
            CameraView::Oblique => {
                let eye = Vector::from(OBLIQUE_EYE);
                let forward = (Vector::from(OBLIQUE_TARGET) - eye).normalize();
                let right = forward.cross(Vector::Z).normalize();
                (eye, right, forward.cross(right), forward, OBLIQUE_FIT)
            }
        };
        let focal = (width as f32 / 2.0 / fit[0]).min(height as f32 / 2.0 / fit[1]);
        Ok(Camera {
            eye,
            right,
            down,
            forward,
            focal,
            width,
            height,
        })
    }

    /// Image width (pixels).
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Image height (pixels).
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The camera's position (world, m).
    pub fn position(&self) -> [f32; 3] {
        self.eye.into()
    }

    /// A world point in camera coordinates (m).
    pub fn to_camera(&self, p: [f32; 3]) -> [f32; 3] {
        self.camera_point(Vector::from(p)).into()
    }

    /// Where a world point lands in the image: `[x, y]` in pixels from the
    /// top-left corner (pixel `(i, j)` covers `[i, i+1) × [j, j+1)`), or
    /// `None` for a point behind the camera. The point may land outside
    /// the image.
    pub fn project(&self, p: [f32; 3]) -> Option<[f32; 2]> {
        let c = self.camera_point(Vector::from(p));
        (c.z >= NEAR).then(|| {
            let s = self.screen(c);
            [s.x, s.y]
        })
    }

    fn camera_point(&self, p: Vector) -> Vector {
        let d = p - self.eye;
        Vector::new(d.dot(self.right), d.dot(self.down), d.dot(self.forward))
    }

    /// Camera point → `(x, y, 1/z)` in pixels; `1/z` is what interpolates
    /// linearly across a triangle on screen, so the z-buffer holds it.
    fn screen(&self, c: Vector) -> Vector {
        let inv = 1.0 / c.z;
        Vector::new(
            self.width as f32 / 2.0 + self.focal * c.x * inv,
            self.height as f32 / 2.0 + self.focal * c.y * inv,
            inv,
        )
    }
}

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

/// A cuboid to draw: its pose, half extents and colour.
struct Solid {
    pose: Pose,
    half: Vector,
    color: [f32; 3],
    /// Whether it casts a shadow: the arm and the object do; the table
    /// and the floor would only shade the floor.
    casts_shadow: bool,
}

/// Every cuboid collider of the world, coloured by the part it belongs to.
fn solids(world: &World) -> Vec<Solid> {
    let sets = world.physics();
    let arm = world.arm_handles();
    let object = world.object_handles();
    let object_color = object.kind.spec().color;
    let mut out = Vec::with_capacity(sets.colliders.len());
    for (handle, collider) in sets.colliders.iter() {
        let Some(cuboid) = collider.shape().as_cuboid() else {
            continue;
        };
        let (Some(parent), Some(local)) = (collider.parent(), collider.position_wrt_parent())
        else {
            continue;
        };
        let Some(body) = sets.bodies.get(parent) else {
            continue;
        };
        // From the body rather than the collider's cached pose: the bodies
        // are what the observation reads, and they are current even before
        // the first physics step has synchronised the colliders.
        let pose = *body.position() * *local;
        if !(pose.is_finite() && cuboid.half_extents.is_finite()) {
            continue;
        }
        let (color, casts_shadow) = if parent == object.body {
            (object_color, true)
        } else if arm.finger_colliders.contains(&handle) {
            (FINGER_COLOR, true)
        } else if let Some(i) = arm.links.iter().position(|&l| l == parent) {
            (LINK_COLORS[i], true)
        } else if pose.translation.z < FLOOR_HEIGHT / 2.0 {
            // The fixed body carries both the table top and the floor.
            (FLOOR_COLOR, false)
        } else {
            (TABLE_COLOR, false)
        };
        out.push(Solid {
            pose,
            half: cuboid.half_extents,
            color,
            casts_shadow,
        });
    }
    out
}

/// The unit vector towards the light.
fn light() -> Vector {
    Vector::from(LIGHT_DIRECTION).normalize()
}

/// A colour scaled by a brightness, as bytes.
fn lit(color: [f32; 3], k: f32) -> [u8; 3] {
    color.map(|c| to_byte(c * k))
}

/// A colour on a face with outward unit normal `n`, out of shadow.
fn shade(color: [f32; 3], n: Vector) -> [u8; 3] {
    lit(color, AMBIENT + (1.0 - AMBIENT) * n.dot(light()).max(0.0))
}

fn to_byte(c: f32) -> u8 {
    (c.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// Fills a screen triangle (`x`, `y` in pixels, `z` any attribute that is
/// affine on screen), calling `plot(index, z)` at each covered pixel centre
/// of a `width` × `height` buffer.
fn fill(width: usize, height: usize, [a, b, c]: [Vector; 3], mut plot: impl FnMut(usize, f32)) {
    let area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    // Also refuses NaN, which a degenerate face can produce.
    if area.is_nan() || area.abs() <= 1e-6 {
        return;
    }
    // Edge functions as planes in pixel coordinates, normalised by the area
    // so that either winding gives the barycentric weights.
    let edge = |p: Vector, q: Vector| {
        let dx = (p.y - q.y) / area;
        let dy = (q.x - p.x) / area;
        (dx, dy, -(dx * p.x + dy * p.y))
    };
    let (e0, e1, e2) = (edge(b, c), edge(c, a), edge(a, b));
    let span = |lo: f32, hi: f32, max: usize| {
        let lo = (lo - 0.5).ceil().clamp(0.0, max as f32) as usize;
        let hi = ((hi - 0.5).floor() + 1.0).clamp(0.0, max as f32) as usize;
        (lo, hi)
    };
    let (x0, x1) = span(a.x.min(b.x).min(c.x), a.x.max(b.x).max(c.x), width);
    let (y0, y1) = span(a.y.min(b.y).min(c.y), a.y.max(b.y).max(c.y), height);
    for y in y0..y1 {
        let py = y as f32 + 0.5;
        let row = y * width;
        for x in x0..x1 {
            let px = x as f32 + 0.5;
            let w0 = e0.0 * px + e0.1 * py + e0.2;
            let w1 = e1.0 * px + e1.1 * py + e1.2;
            let w2 = e2.0 * px + e2.1 * py + e2.2;
            if w0 >= 0.0 && w1 >= 0.0 && w2 >= 0.0 {
                plot(row + x, w0 * a.z + w1 * b.z + w2 * c.z);
            }
        }
    }
}

/// The corners of a cuboid's face: the face whose outward normal is `sign`
/// along local `axis`, in order round the face; and that normal, in the
/// world frame.
fn face(solid: &Solid, axis: usize, sign: f32) -> ([Vector; 4], Vector) {
    let h = solid.half;
    let mut normal = Vector::ZERO;
    normal[axis] = sign;
    let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
    let corner = |su: f32, sv: f32| {
        let mut p = normal * h[axis];
        p[u] = su * h[u];
        p[v] = sv * h[v];
        solid.pose.transform_point(p)
    };
    let corners = [
        corner(-1.0, -1.0),
        corner(1.0, -1.0),
        corner(1.0, 1.0),
        corner(-1.0, 1.0),
    ];
    (corners, solid.pose.rotation * normal)
}

/// The six faces of a cuboid.
const FACES: [(usize, f32); 6] = [
    (0, -1.0),
    (0, 1.0),
    (1, -1.0),
    (1, 1.0),
    (2, -1.0),
    (2, 1.0),
];

/// How one visible face looks in the light and in shadow, and which way it
/// faces.
struct Look {
    lit: [u8; 3],
    shadowed: [u8; 3],
    normal: Vector,
}

/// No face covers a pixel.
const NO_FACE: u32 = u32::MAX;

/// The depth buffer and, per pixel, which face is nearest.
struct Raster {
    width: usize,
    height: usize,
    /// `1/z` of the nearest surface so far; 0 where there is none.
    depth: Vec<f32>,
    face: Vec<u32>,
    looks: Vec<Look>,
}

impl Raster {
    fn new(width: u32, height: u32) -> Self {
        let n = width as usize * height as usize;
        Raster {
            width: width as usize,
            height: height as usize,
            depth: vec![0.0; n],
            face: vec![NO_FACE; n],
            looks: Vec::new(),
        }
    }

    /// Draws the faces of a cuboid that look towards the camera.
    fn cuboid(&mut self, camera: &Camera, solid: &Solid) {
        for (axis, sign) in FACES {
            let (corners, normal) = face(solid, axis, sign);
            // Perspective back-face test: against the ray to the face, not
            // the optical axis.
            if normal.dot(camera.eye - corners[0]) <= 0.0 {
                continue;
            }
            let id = self.looks.len() as u32;
            self.looks.push(Look {
                lit: shade(solid.color, normal),
                shadowed: lit(solid.color, AMBIENT),
                normal,
            });
            self.polygon(camera, corners.map(|p| camera.camera_point(p)), id);
        }
    }

    /// Clips a quad (camera coordinates) at the near plane and fills it as
    /// a fan of triangles.
    fn polygon(&mut self, camera: &Camera, points: [Vector; 4], id: u32) {
        // One plane cuts a quad into at most five corners.
        let mut clipped = [Vector::ZERO; 5];
        let mut n = 0;
        for (i, &a) in points.iter().enumerate() {
            let b = points[(i + 1) % points.len()];
            if a.z >= NEAR {
                clipped[n] = a;
                n += 1;
            }
            if (a.z >= NEAR) != (b.z >= NEAR) {
                clipped[n] = a + (b - a) * ((NEAR - a.z) / (b.z - a.z));
                n += 1;
            }
        }
        let s = clipped.map(|c| camera.screen(c));
        let (depth, face) = (&mut self.depth, &mut self.face);
        for i in 1..n.saturating_sub(1) {
            fill(self.width, self.height, [s[0], s[i], s[i + 1]], |k, z| {
                if z > depth[k] {
                    depth[k] = z;
                    face[k] = id;
                }
            });
        }
    }

    /// The picture: each pixel's face, lit or in shadow, or the background.
    fn resolve(&self, camera: &Camera, shadows: Option<&ShadowMap>) -> Vec<u8> {
        let background = BACKGROUND_COLOR.map(to_byte);
        let (cx, cy) = (self.width as f32 / 2.0, self.height as f32 / 2.0);
        let mut rgb = Vec::with_capacity(3 * self.face.len());
        for (i, (&id, &inv_z)) in self.face.iter().zip(&self.depth).enumerate() {
            let Some(look) = self.looks.get(id as usize) else {
                rgb.extend_from_slice(&background);
                continue;
            };
            let mut color = look.lit;
            if let Some(map) = shadows
                && look.lit != look.shadowed
            {
                // The pixel's surface point, back from its depth.
                let (x, y) = ((i % self.width) as f32 + 0.5, (i / self.width) as f32 + 0.5);
                let z = 1.0 / inv_z;
                let ray = camera.right * ((x - cx) / camera.focal)
                    + camera.down * ((y - cy) / camera.focal)
                    + camera.forward;
                if map.shadowed(camera.eye + ray * z, look.normal) {
                    color = look.shadowed;
                }
            }
            rgb.extend_from_slice(&color);
        }
        rgb
    }
}

/// Heights towards the light of the shadow casters, seen along the light:
/// a point lies in shadow where a caster is higher.
struct ShadowMap {
    /// Map axes across the light, and the direction towards it.
    u: Vector,
    v: Vector,
    toward: Vector,
    origin: [f32; 2],
    /// Texels per metre.
    scale: f32,
    size: usize,
    height: Vec<f32>,
    /// How much higher a caster must be to shadow a point (m).
    bias: f32,
    /// How far off its face a point is looked up (m).
    offset: f32,
}

impl ShadowMap {
    /// The map of `casters`, `size` texels square, fitted round them.
    fn new(casters: &[&Solid], size: usize) -> Option<Self> {
        let toward = light();
        let (u, v) = toward.any_orthonormal_pair();
        let mut lo = [f32::MAX; 2];
        let mut hi = [f32::MIN; 2];
        for solid in casters {
            for (axis, sign) in FACES {
                for p in face(solid, axis, sign).0 {
                    for (k, d) in [p.dot(u), p.dot(v)].into_iter().enumerate() {
                        lo[k] = lo[k].min(d);
                        hi[k] = hi[k].max(d);
                    }
                }
            }
        }
        if !(lo[0] < hi[0] && lo[1] < hi[1]) {
            return None;
        }
        let margin = 0.01;
        let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]) + 2.0 * margin;
        let scale = size as f32 / extent;
        let mut map = ShadowMap {
            u,
            v,
            toward,
            origin: [lo[0] - margin, lo[1] - margin],
            scale,
            size,
            height: vec![f32::NEG_INFINITY; size * size],
            bias: (2.0 / scale).max(0.001),
            offset: 1.5 / scale,
        };
        for solid in casters {
            for (axis, sign) in FACES {
                let (corners, normal) = face(solid, axis, sign);
                // Only the faces turned away from the light: a lit face is
                // then never shadowed by its own box, which keeps shadow
                // speckle off every lit face without a large bias.
                if normal.dot(toward) >= 0.0 {
                    continue;
                }
                let t = corners.map(|p| map.texel(p));
                let (size, height) = (map.size, &mut map.height);
                for tri in [[t[0], t[1], t[2]], [t[0], t[2], t[3]]] {
                    fill(size, size, tri, |i, h| {
                        if h > height[i] {
                            height[i] = h;
                        }
                    });
                }
            }
        }
        Some(map)
    }

    /// A world point as `(column, row, height towards the light)`.
    fn texel(&self, p: Vector) -> Vector {
        Vector::new(
            (p.dot(self.u) - self.origin[0]) * self.scale,
            (p.dot(self.v) - self.origin[1]) * self.scale,
            p.dot(self.toward),
        )
    }

    /// Whether a point on a face with outward normal `n` is in shadow.
    fn shadowed(&self, p: Vector, n: Vector) -> bool {
        // Looked up a little off the face: a face lit at a grazing angle
        // spans a wide range of heights within one texel, where its own
        // box's far side would otherwise shadow it in streaks.
        let t = self.texel(p + n * self.offset);
        let inside = |c: f32| c >= 0.0 && c < self.size as f32;
        if !(inside(t.x) && inside(t.y)) {
            return false;
        }
        self.height[t.y as usize * self.size + t.x as usize] > t.z + self.bias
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

/// Most frames one behavior records (a 12 s behavior sampled every step
/// would otherwise make thousands).
pub const MAX_FRAMES: usize = 240;

/// Most bytes of raw frames one behavior holds: large pictures get fewer
/// frames (a 2048 × 2048 frame is 12.6 MB).
pub const MAX_FRAME_BYTES: usize = 96 << 20;

/// How many frames of `camera`'s size one behavior may hold: at most
/// [`MAX_FRAMES`], and at most [`MAX_FRAME_BYTES`] of them.
pub fn frame_capacity(camera: &Camera) -> usize {
    let bytes = camera.width as usize * camera.height as usize * 3;
    (MAX_FRAME_BYTES / bytes.max(1)).clamp(2, MAX_FRAMES)
}

/// Runs one behavior as [`World::step`] does, and draws a frame through
/// `camera` at its first sample, every `every` samples after it, and at its
/// last, each with the simulated time it shows. At most
/// [`frame_capacity`] frames: a longer behavior gets its frames spaced
/// wider. The recorder lives only for this call, so a behavior that fails
/// half-way leaves nothing drawing later samples.
pub fn step_with_frames(
    world: &mut World,
    behavior: Behavior,
    camera: &Camera,
    every: u32,
) -> Result<(StepResult, Vec<(f64, Image)>), WorldError> {
    let mut recorder = FrameRecorder::new(*camera, every);
    let result = world.step_sampled(behavior, &mut |w| recorder.sampled(w))?;
    recorder.finish(world);
    Ok((result, recorder.frames))
}

/// Frames drawn during one behavior, at its samples. When the frames fill
/// the capacity, every other one is dropped and the spacing doubles, so they
/// stay evenly spaced and the work stays bounded whatever the behavior's
/// length.
#[derive(Clone, Debug)]
struct FrameRecorder {
    camera: Camera,
    every: u32,
    capacity: usize,
    samples: u32,
    last_drawn: bool,
    /// Each frame with the simulated time of the state it shows.
    frames: Vec<(f64, Image)>,
}

impl FrameRecorder {
    fn new(camera: Camera, every: u32) -> Self {
        FrameRecorder {
            camera,
            every: every.max(1),
            // One slot is kept for the last sample.
            capacity: frame_capacity(&camera) - 1,
            samples: 0,
            last_drawn: false,
            frames: Vec::new(),
        }
    }

    fn draw(&mut self, world: &World) {
        self.frames
            .push((world.sim_time(), render_with(world, &self.camera)));
    }

    /// A sample was recorded.
    fn sampled(&mut self, world: &World) {
        self.last_drawn = self.samples.is_multiple_of(self.every);
        if self.last_drawn {
            if self.frames.len() >= self.capacity {
                // Frames sit at multiples of `every`: keeping the even ones
                // leaves the multiples of twice that.
                let mut k = 0;
                self.frames.retain(|_| {
                    k += 1;
                    k % 2 == 1
                });
                self.every = self.every.saturating_mul(2);
                self.last_drawn = self.samples.is_multiple_of(self.every);
            }
            if self.last_drawn {
                self.draw(world);
            }
        }
        self.samples += 1;
    }

    /// The behavior ended: its last sample has a frame.
    fn finish(&mut self, world: &World) {
        if !self.last_drawn {
            self.draw(world);
            self.last_drawn = true;
        }
    }
}

impl World {
    /// Draws the world from `view` as a `width` × `height` image (see
    /// [`render`]).
    pub fn render(&self, view: CameraView, width: u32, height: u32) -> Result<Image, RenderError> {
        render(self, view, width, height)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalogue::ObjectKind;
    use crate::observation::world_to_camera;
    use crate::robot::{Link, RIGHT_FINGER};
    use crate::world::Placement;

    /// The brightness `k` with `pixel ≈ k × color` (each channel within 3
    /// levels), if the pixel is a shade of `color`.
    fn shade_of(pixel: [u8; 3], color: [f32; 3]) -> Option<f32> {
        let p = pixel.map(|c| c as f32 / 255.0);
        let dot: f32 = p.iter().zip(color).map(|(a, b)| a * b).sum();
        let k = dot / color.iter().map(|c| c * c).sum::<f32>();
        let close = p
            .iter()
            .zip(color)
            .all(|(a, b)| (a - k * b).abs() <= 3.0 / 255.0);
        (close && k > 0.0).then_some(k)
    }

    fn world(kind: ObjectKind) -> World {
        let placement = Placement {
            x: 0.28,
            y: 0.18,
            yaw: 0.4,
        };
        World::new(kind, 5, 0, Some(placement)).unwrap()
    }

    fn pixel_at(image: &Image, camera: &Camera, p: [f32; 3]) -> [u8; 3] {
        let [x, y] = camera.project(p).expect("in front of the camera");
        image.pixel(x as u32, y as u32)
    }

    #[test]
    fn the_overhead_camera_is_the_observations() {
        let camera = Camera::new(CameraView::Overhead, 320, 240).unwrap();
        for p in [[0.45, 0.1, 0.0], [0.2, -0.3, 0.12], [-0.1, 0.5, -0.7]] {
            let (a, b) = (camera.to_camera(p), world_to_camera(p));
            assert!(
                a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-6),
                "{a:?} {b:?}"
            );
        }
        // Straight below the camera is the image centre; the robot's left
        // (+y) is the image's left, ahead (+x) is up.
        let centre = camera.project([0.35, 0.0, 0.0]).unwrap();
        assert!((centre[0] - 160.0).abs() < 1e-3 && (centre[1] - 120.0).abs() < 1e-3);
        let left_ahead = camera.project([0.5, 0.2, 0.0]).unwrap();
        assert!(left_ahead[0] < 160.0 && left_ahead[1] < 120.0);
    }

    /// The centre of a collider, from its body's pose.
    fn collider_centre(w: &World, handle: ColliderHandle) -> [f32; 3] {
        let sets = w.physics();
        let c = &sets.colliders[handle];
        let body = &sets.bodies[c.parent().unwrap()];
        (*body.position() * *c.position_wrt_parent().unwrap())
            .translation
            .into()
    }

    /// The centre of the object's first box (the frames' origin is in their
    /// hollow middle).
    fn first_box_centre(w: &World) -> [f32; 3] {
        let corners = &w.object_corners()[..8];
        [0, 1, 2].map(|k| corners.iter().map(|c| c[k]).sum::<f32>() / 8.0)
    }

    #[test]
    fn overhead_shows_the_object_in_its_colour_on_the_table() {
        let camera = Camera::new(CameraView::Overhead, 320, 240).unwrap();
        for kind in ObjectKind::ALL {
            let w = world(kind);
            let image = w.render(CameraView::Overhead, 320, 240).unwrap();
            let px = pixel_at(&image, &camera, first_box_centre(&w));
            let k = shade_of(px, kind.spec().color);
            assert!(k.is_some_and(|k| k > 0.8), "{kind}: {px:?}");
            // Far from the object and the arm and its shadow: the table's lit top.
            let table = pixel_at(&image, &camera, [0.6, -0.45, 0.0]);
            assert_eq!(table, shade(TABLE_COLOR, Vector::Z), "{kind}");
        }
        let w = world(ObjectKind::Stick);
        let image = w.render(CameraView::Overhead, 320, 240).unwrap();
        let red = pixel_at(&image, &camera, w.truth().object_position);
        assert!(red[0] > red[1] + 100 && red[0] > red[2] + 100, "{red:?}");
        // The hand's shadow, down the light onto the table, is the table
        // lit by the ambient term alone.
        let palm = Vector::from(collider_centre(&w, w.arm_handles().palm));
        let l = light();
        let shadow = palm - l * (palm.z / l.z);
        let dark = pixel_at(&image, &camera, shadow.into());
        assert_eq!(dark, lit(TABLE_COLOR, AMBIENT), "{shadow:?}");
    }

    #[test]
    fn the_oblique_view_shows_the_arm_and_the_object() {
        let w = world(ObjectKind::Dumbbell);
        let image = w.render(CameraView::Oblique, 320, 240).unwrap();
        let camera = Camera::new(CameraView::Oblique, 320, 240).unwrap();
        let arm = w.arm_handles();
        // The right finger faces this camera; the palm is above the fingers.
        let finger = pixel_at(
            &image,
            &camera,
            collider_centre(&w, arm.finger_colliders[RIGHT_FINGER]),
        );
        assert!(shade_of(finger, FINGER_COLOR).is_some(), "{finger:?}");
        let hand = pixel_at(&image, &camera, collider_centre(&w, arm.palm));
        assert!(
            shade_of(hand, LINK_COLORS[Link::Hand as usize]).is_some(),
            "{hand:?}"
        );
        let object = pixel_at(&image, &camera, w.truth().object_position);
        assert!(
            shade_of(object, ObjectKind::Dumbbell.spec().color).is_some(),
            "{object:?}"
        );
        // The base and the top of the shoulder are in the picture too.
        for p in [[0.0, 0.0, 0.0], [0.0, 0.0, 0.3], w.truth().grip_point] {
            let [x, y] = camera.project(p).unwrap();
            assert!(
                (0.0..320.0).contains(&x) && (0.0..240.0).contains(&y),
                "{p:?}"
            );
        }
    }

    #[test]
    fn moving_the_arm_changes_the_picture() {
        let still = world(ObjectKind::Stick);
        let mut moved = world(ObjectKind::Stick);
        moved.step_action(1).unwrap(); // rotate-arm(+20)
        for view in CameraView::ALL {
            let before = still.render(view, 320, 240).unwrap();
            let after = moved.render(view, 320, 240).unwrap();
            let changed = before
                .rgb
                .chunks(3)
                .zip(after.rgb.chunks(3))
                .filter(|(a, b)| a != b)
                .count();
            assert!(changed > 500, "{view}: {changed} pixels changed");
            // The same world draws the same picture.
            assert_eq!(still.render(view, 320, 240).unwrap(), before);
        }
    }

    #[test]
    fn the_png_decodes_to_the_same_picture() {
        let image = world(ObjectKind::Mallet)
            .render(CameraView::Oblique, 200, 150)
            .unwrap();
        let bytes = image.to_png().unwrap();
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes.as_slice()));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (200, 150));
        assert_eq!(info.color_type, png::ColorType::Rgb);
        assert_eq!(&buf[..info.buffer_size()], image.rgb.as_slice());
    }

    #[test]
    fn bad_sizes_and_views_are_refused() {
        let w = world(ObjectKind::Stick);
        for (width, height) in [(0, 240), (15, 240), (320, 2049), (u32::MAX, u32::MAX)] {
            assert_eq!(
                w.render(CameraView::Overhead, width, height),
                Err(RenderError::Size { width, height })
            );
        }
        for (width, height) in [(16, 16), (2048, 16)] {
            let image = w.render(CameraView::Oblique, width, height).unwrap();
            assert_eq!(image.rgb.len(), (width * height * 3) as usize);
        }
        assert_eq!("Oblique".parse::<CameraView>(), Ok(CameraView::Oblique));
        assert_eq!(" overhead".parse::<CameraView>(), Ok(CameraView::Overhead));
        assert!(matches!(
            "side".parse::<CameraView>(),
            Err(RenderError::UnknownView(_))
        ));
    }

    #[test]
    fn frames_of_a_long_behavior_stay_bounded_and_evenly_spaced() {
        let mut w = World::new(ObjectKind::Stick, 2, 1, None).unwrap();
        let camera = Camera::new(CameraView::Overhead, 32, 24).unwrap();
        // touch-object sampled every physics step: hundreds of samples.
        let b = Behavior::from_action(8).unwrap();
        let (r, frames) = step_with_frames(&mut w, b, &camera, 1).unwrap();
        assert!(
            r.trajectory.len() > MAX_FRAMES,
            "{} samples",
            r.trajectory.len()
        );
        assert!(
            frames.len() <= MAX_FRAMES && frames.len() > MAX_FRAMES / 4,
            "{}",
            frames.len()
        );
        let times: Vec<f64> = frames.iter().map(|(t, _)| *t).collect();
        assert_eq!(times[0], r.trajectory[0].observation.sim_time);
        assert_eq!(*times.last().unwrap(), w.sim_time());
        // Evenly spaced but for the last gap, which may be shorter.
        let gap = times[1] - times[0];
        for pair in times[..times.len() - 1].windows(2) {
            assert!(((pair[1] - pair[0]) - gap).abs() < 1e-9, "{times:?}");
        }
        // Wide spacing: the first and the last sample only.
        let (_, frames) =
            step_with_frames(&mut w, Behavior::from_action(1).unwrap(), &camera, 1000).unwrap();
        assert_eq!(frames.len(), 2, "the first and the last sample");
    }

    #[test]
    fn large_frames_get_fewer_slots() {
        let small = Camera::new(CameraView::Overhead, 320, 240).unwrap();
        let large = Camera::new(CameraView::Overhead, 2048, 2048).unwrap();
        assert_eq!(frame_capacity(&small), MAX_FRAMES);
        let n = frame_capacity(&large);
        assert!((2..MAX_FRAMES).contains(&n));
        assert!(n * 2048 * 2048 * 3 <= MAX_FRAME_BYTES);
    }
}
