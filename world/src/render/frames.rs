//! Frames drawn during a behavior, bounded in count and bytes.

use super::*;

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
pub(super) struct FrameRecorder {
    pub(super) camera: Camera,
    pub(super) every: u32,
    pub(super) capacity: usize,
    pub(super) samples: u32,
    pub(super) last_drawn: bool,
    /// Each frame with the simulated time of the state it shows.
    pub(super) frames: Vec<(f64, Image)>,
}

impl FrameRecorder {
    pub(super) fn new(camera: Camera, every: u32) -> Self {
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

    pub(super) fn draw(&mut self, world: &World) {
        self.frames
            .push((world.sim_time(), render_with(world, &self.camera)));
    }

    /// A sample was recorded.
    pub(super) fn sampled(&mut self, world: &World) {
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
    pub(super) fn finish(&mut self, world: &World) {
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
