//! The gripper's squeeze loop: how far the coupled fingers press into what
//! they squeeze each step so that the squeeze settles on its target without
//! passing the gripper's force bound, whatever the object weighs.
//!
//! The plant. Against a kinematic finger, rapier's soft contact corrects a
//! penetration a little each step and warm-starts from the last step's
//! impulse, so a finger held pressed in makes the contact force *grow* each
//! step, by an amount proportional to how far it is pressed in; a finger
//! that stops pressing leaves the force where it is. The squeeze's rise per
//! step is therefore the integral of the press: pressing `p` more changes
//! the rise by `gain × p`. The gain depends on the object's effective mass
//! and on where and how the faces touch it (measured: about 5,500 N/m a
//! step per kilogram on a light bar, nearer 48,000 on a heavy one), so the
//! loop does not trust one constant. It starts from the mass law
//! ([`crate::scene::GRIP_GROWTH_PER_KG`]) and refits the gain every step by
//! least squares from the rise's changes against the presses it made: an
//! adaptive controller of the self-tuning kind (Åström & Wittenmark,
//! *Adaptive Control*, 2nd ed., 1995, ch. 3).
//!
//! The law. The rise it asks for is a fixed share of the gap to the target
//! ([`crate::scene::GRIP_RESPONSE`]), but never more than the fingers can
//! stop before the target: a finger moves at most `max_step` a step, so the
//! rise can fall by at most `gain × max_step` a step, and a rise `r` takes
//! `r² / (2 gain max_step)` of squeeze to stop (the braking distance of a
//! bounded deceleration). Below the target the rise asked for is the smaller
//! of the two; above it, the loop backs off by the share.

pub mod measure;

/// A press whose effect on the rise is not used to refit the gain (m): below
/// it the rise's change is mostly the contact's own noise.
const MIN_FIT_PRESS: f32 = 1.0e-6;
/// How much the mass law's gain weighs in the fit, as the press it counts
/// for (m): the fit trusts its own presses once they add up to more.
const PRIOR_PRESS: f32 = 2.0e-5;
/// The fitted gain never falls below this share of the mass law's: a fit
/// thrown off by a contact that changed (a face sliding onto a flange)
/// would otherwise ask for presses the fingers cannot make.
const MIN_GAIN_SHARE: f32 = 0.05;

/// The loop's state between steps, from the pinch on.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SqueezeLoop {
    active: bool,
    /// The squeeze's rise over the last step (N).
    rise: f32,
    /// The press made the last step (m, positive into what is squeezed).
    pressed: f32,
    /// Least-squares sums: the rise's change times the press, the press
    /// squared.
    sum_change_press: f32,
    sum_press_press: f32,
}

impl SqueezeLoop {
    /// Forgets the fit: the faces let go, or the gripper changed mode.
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// The gain the loop believes (N a step per m), from the mass law's
    /// `prior`, refitted by the presses made since the pinch.
    pub fn gain(&self, prior: f32) -> f32 {
        let w = PRIOR_PRESS * PRIOR_PRESS;
        let fit = (prior * w + self.sum_change_press) / (w + self.sum_press_press);
        fit.max(prior * MIN_GAIN_SHARE)
    }

    /// The press for the next step (m, positive into what is squeezed), from
    /// the squeeze `now` and a step `before` (N), towards `target`, with the
    /// mass law's gain `prior` and the fingers' largest move a step.
    /// [`SqueezeLoop::pressed`] must then be told the press that was made.
    pub fn press(
        &mut self,
        now: f32,
        before: f32,
        target: f32,
        response: f32,
        prior: f32,
        max_step: f32,
    ) -> f32 {
        let rise = now - before;
        if self.active && self.pressed.abs() > MIN_FIT_PRESS {
            self.sum_change_press += (rise - self.rise) * self.pressed;
            self.sum_press_press += self.pressed * self.pressed;
        }
        self.active = true;
        self.rise = rise;
        let gain = self.gain(prior);
        let gap = target - now;
        let wanted = if gap > 0.0 {
            (response * gap).min((2.0 * gain * max_step * gap).sqrt())
        } else {
            response * gap
        };
        ((wanted - rise) / gain).clamp(-max_step, max_step)
    }

    /// Records the press the fingers made (m, positive into what is
    /// squeezed), after the gripper's other limits.
    pub fn pressed(&mut self, press: f32) {
        self.pressed = press;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs the loop against an integrating plant of `gain` (the rise
    /// changes by gain × press), from a squeeze of `start` rising by `rise`.
    fn settle(gain: f32, prior: f32, start: f32, rise: f32, steps: usize) -> Vec<f32> {
        let mut l = SqueezeLoop::default();
        let (mut before, mut now, mut r) = (start - rise, start, rise);
        let mut out = vec![now];
        for _ in 0..steps {
            let p = l.press(now, before, 26.0, 0.2, prior, 5.0e-4);
            l.pressed(p);
            r += gain * p;
            before = now;
            now += r;
            out.push(now);
        }
        out
    }

    #[test]
    fn the_loop_settles_without_passing_the_bound_whether_its_prior_is_high_or_low() {
        for (gain, prior) in [
            (600.0, 5_280.0),
            (5_280.0, 5_280.0),
            (96_000.0, 96_000.0),
            (40_000.0, 96_000.0),
            (96_000.0, 40_000.0),
        ] {
            let f = settle(gain, prior, 2.0, 2.0, 60);
            let peak = f.iter().copied().fold(0.0, f32::max);
            assert!(
                peak <= 28.0,
                "gain {gain} prior {prior}: peak {peak} ({f:?})"
            );
            assert!(
                f[40..].iter().all(|x| (x - 26.0).abs() <= 2.0),
                "gain {gain} prior {prior}: {f:?}"
            );
        }
    }

    #[test]
    fn the_fit_finds_the_plants_gain() {
        let mut l = SqueezeLoop::default();
        let (mut before, mut now, mut r) = (0.0, 1.0, 1.0);
        for _ in 0..20 {
            let p = l.press(now, before, 26.0, 0.2, 5_000.0, 5.0e-4);
            l.pressed(p);
            r += 800.0 * p;
            before = now;
            now += r;
        }
        let g = l.gain(5_000.0);
        assert!((g - 800.0).abs() < 80.0, "{g}");
    }
}
