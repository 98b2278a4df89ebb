//! The two cameras, their projection, and the errors of a picture's size
//! or view.

use super::*;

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

pub(super) fn check_size(width: u32, height: u32) -> Result<(), RenderError> {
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
    pub(super) eye: Vector,
    pub(super) right: Vector,
    pub(super) down: Vector,
    pub(super) forward: Vector,
    /// Focal length (pixels).
    pub(super) focal: f32,
    pub(super) width: u32,
    pub(super) height: u32,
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

    pub(super) fn camera_point(&self, p: Vector) -> Vector {
        let d = p - self.eye;
        Vector::new(d.dot(self.right), d.dot(self.down), d.dot(self.forward))
    }

    /// Camera point → `(x, y, 1/z)` in pixels; `1/z` is what interpolates
    /// linearly across a triangle on screen, so the z-buffer holds it.
    pub(super) fn screen(&self, c: Vector) -> Vector {
        let inv = 1.0 / c.z;
        Vector::new(
            self.width as f32 / 2.0 + self.focal * c.x * inv,
            self.height as f32 / 2.0 + self.focal * c.y * inv,
            inv,
        )
    }
}
