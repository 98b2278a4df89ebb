//! The squeeze measured on a world: a close-gripper run as it stands and
//! held on, and whether the squeeze settled as the squeeze across masses
//! (docs/world.md) asks.

use crate::behavior::{Behavior, BehaviorKind};
use crate::robot::{LEFT_INNER, RIGHT_INNER};
use crate::scene;
use crate::world::{GRIP_THRESHOLD, Touch, World, WorldError};

/// How a close-gripper squeezed: what the squeeze across masses (docs/world.md) asks
/// of it (settled within 26 ± 2 N within 40 steps of the pinch, never over
/// the 30 N bound, the object never faster than 0.15 m/s while closing).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SqueezeMeasure {
    /// The largest squeeze from the pinch on (N).
    pub peak: f32,
    /// The step after the pinch from which the squeeze stays within
    /// [`SETTLE_BAND`] of [`scene::GRIP_FORCE`].
    pub settled_at: usize,
    /// The object's fastest speed while the fingers closed (m/s).
    pub fastest: f32,
}

/// How near the target a settled squeeze stays (N).
pub const SETTLE_BAND: f32 = 2.0;
/// The steps after the pinch within which the squeeze must settle.
pub const SETTLE_STEPS: usize = 40;
/// The fastest a squeezed object may move while the fingers close (m/s).
pub const CLOSING_SPEED_BOUND: f32 = 0.15;

impl SqueezeMeasure {
    /// Whether it is as the squeeze across masses asks.
    pub fn holds(&self) -> bool {
        self.peak <= scene::FINGER_MAX_FORCE
            && self.settled_at <= SETTLE_STEPS
            && self.fastest <= CLOSING_SPEED_BOUND
    }
}

/// The squeeze: the mean of the inner faces' forces (N).
fn squeeze(t: &Touch) -> f32 {
    0.5 * (t.sensors[LEFT_INNER] + t.sensors[RIGHT_INNER])
}

/// Runs close-gripper on `world` as it stands (a world sampling every step,
/// the hand around the object), holds on for 60 steps more, and measures the
/// squeeze. `None` if the faces never pinched.
pub fn measure_close(world: &mut World) -> Result<Option<SqueezeMeasure>, WorldError> {
    let close = world.step(Behavior::simple(BehaviorKind::CloseGripper))?;
    let mut forces: Vec<f32> = close
        .trajectory
        .iter()
        .map(|s| squeeze(&s.truth.touch))
        .collect();
    let Some(pinch) = close.trajectory.iter().position(|s| {
        s.truth.touch.sensors[LEFT_INNER] > GRIP_THRESHOLD
            && s.truth.touch.sensors[RIGHT_INNER] > GRIP_THRESHOLD
    }) else {
        return Ok(None);
    };
    let fastest = close
        .trajectory
        .windows(2)
        .map(|p| {
            let (a, b) = (p[0].truth.object_position, p[1].truth.object_position);
            let d: f32 = (0..3).map(|i| (b[i] - a[i]).powi(2)).sum();
            d.sqrt() / scene::DT
        })
        .fold(0.0, f32::max);
    for _ in 0..60 {
        world.advance(1);
        forces.push(squeeze(&world.touch()));
    }
    let after = &forces[pinch..];
    let peak = after.iter().copied().fold(0.0, f32::max);
    let settled_at = after
        .iter()
        .rposition(|f| (f - scene::GRIP_FORCE).abs() > SETTLE_BAND)
        .map_or(0, |i| i + 1);
    Ok(Some(SqueezeMeasure {
        peak,
        settled_at,
        fastest,
    }))
}
