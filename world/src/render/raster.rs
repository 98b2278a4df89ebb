//! The scene as solids, their shading, the z-buffered rasteriser and the
//! shadow map.

use super::*;

/// A cuboid to draw: its pose, half extents and colour.
pub(super) struct Solid {
    pub(super) pose: Pose,
    pub(super) half: Vector,
    pub(super) color: [f32; 3],
    /// Whether it casts a shadow: the arm and the object do; the table
    /// and the floor would only shade the floor.
    pub(super) casts_shadow: bool,
}

/// Every cuboid collider of the world, coloured by the part it belongs to.
pub(super) fn solids(world: &World) -> Vec<Solid> {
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
pub(super) fn light() -> Vector {
    Vector::from(LIGHT_DIRECTION).normalize()
}

/// A colour scaled by a brightness, as bytes.
pub(super) fn lit(color: [f32; 3], k: f32) -> [u8; 3] {
    color.map(|c| to_byte(c * k))
}

/// A colour on a face with outward unit normal `n`, out of shadow.
pub(super) fn shade(color: [f32; 3], n: Vector) -> [u8; 3] {
    lit(color, AMBIENT + (1.0 - AMBIENT) * n.dot(light()).max(0.0))
}

pub(super) fn to_byte(c: f32) -> u8 {
    (c.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// Fills a screen triangle (`x`, `y` in pixels, `z` any attribute that is
/// affine on screen), calling `plot(index, z)` at each covered pixel centre
/// of a `width` × `height` buffer.
pub(super) fn fill(
    width: usize,
    height: usize,
    [a, b, c]: [Vector; 3],
    mut plot: impl FnMut(usize, f32),
) {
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
pub(super) fn face(solid: &Solid, axis: usize, sign: f32) -> ([Vector; 4], Vector) {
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
pub(super) const FACES: [(usize, f32); 6] = [
    (0, -1.0),
    (0, 1.0),
    (1, -1.0),
    (1, 1.0),
    (2, -1.0),
    (2, 1.0),
];

/// How one visible face looks in the light and in shadow, and which way it
/// faces.
pub(super) struct Look {
    pub(super) lit: [u8; 3],
    pub(super) shadowed: [u8; 3],
    pub(super) normal: Vector,
}

/// No face covers a pixel.
pub(super) const NO_FACE: u32 = u32::MAX;

/// The depth buffer and, per pixel, which face is nearest.
pub(super) struct Raster {
    pub(super) width: usize,
    pub(super) height: usize,
    /// `1/z` of the nearest surface so far; 0 where there is none.
    pub(super) depth: Vec<f32>,
    pub(super) face: Vec<u32>,
    pub(super) looks: Vec<Look>,
}

impl Raster {
    pub(super) fn new(width: u32, height: u32) -> Self {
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
    pub(super) fn cuboid(&mut self, camera: &Camera, solid: &Solid) {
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
    pub(super) fn polygon(&mut self, camera: &Camera, points: [Vector; 4], id: u32) {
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
    pub(super) fn resolve(&self, camera: &Camera, shadows: Option<&ShadowMap>) -> Vec<u8> {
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
pub(super) struct ShadowMap {
    /// Map axes across the light, and the direction towards it.
    pub(super) u: Vector,
    pub(super) v: Vector,
    pub(super) toward: Vector,
    pub(super) origin: [f32; 2],
    /// Texels per metre.
    pub(super) scale: f32,
    pub(super) size: usize,
    pub(super) height: Vec<f32>,
    /// How much higher a caster must be to shadow a point (m).
    pub(super) bias: f32,
    /// How far off its face a point is looked up (m).
    pub(super) offset: f32,
}

impl ShadowMap {
    /// The map of `casters`, `size` texels square, fitted round them.
    pub(super) fn new(casters: &[&Solid], size: usize) -> Option<Self> {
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
    pub(super) fn texel(&self, p: Vector) -> Vector {
        Vector::new(
            (p.dot(self.u) - self.origin[0]) * self.scale,
            (p.dot(self.v) - self.origin[1]) * self.scale,
            p.dot(self.toward),
        )
    }

    /// Whether a point on a face with outward normal `n` is in shadow.
    pub(super) fn shadowed(&self, p: Vector, n: Vector) -> bool {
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
