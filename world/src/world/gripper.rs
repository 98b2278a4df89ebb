//! The coupled gripper: the fingers' travel, push, squeeze and give.

use super::*;

impl World {
    /// Moves the coupled fingers for the next step, from the forces of the
    /// last: at [`scene::FINGER_SPEED`] with nothing in the way (or one
    /// finger pushing under the force bound); with both faces on what they
    /// squeeze, so that the squeeze approaches [`scene::GRIP_FORCE`]; holding
    /// an opening, towards it without passing the force bound; and, in every
    /// mode, giving way to a push along the travel past the force bound.
    pub(super) fn drive_gripper(&mut self) {
        let s = self.touch.sensors;
        let inner = 0.5 * (s[LEFT_INNER] + s[RIGHT_INNER]);
        let outer = 0.5 * (s[LEFT_OUTER] + s[RIGHT_OUTER]);
        let [last_in, last_out] = std::mem::replace(&mut self.last_squeeze, [inner, outer]);
        // Closing (opening) squeezes once both inner (outer) faces touch;
        // until then the finger that touches pushes what it touches along,
        // as far as the force bound lets it.
        let both = |a: f32, b: f32| a > 0.0 && b > 0.0;
        let pinched = both(s[LEFT_INNER], s[RIGHT_INNER]);
        let spread = both(s[LEFT_OUTER], s[RIGHT_OUTER]);
        let pushing_in = s[LEFT_INNER].max(s[RIGHT_INNER]);
        let pushing_out = s[LEFT_OUTER].max(s[RIGHT_OUTER]);
        let step = scene::FINGER_SPEED * DT;
        // How much further to press (m) for the squeeze to go from `now`
        // towards `target` by a fixed share a step: the contact force of a
        // finger pressed in grows with how far it is pressed in (and stops
        // where it is not), so first undo the last step's growth.
        let growth = self.grip_growth();
        let press = |now: f32, before: f32, target: f32| {
            ((target - now) * scene::GRIP_RESPONSE - (now - before)) / growth
        };
        // Squeezing, the loop presses towards the squeeze's target (its
        // sign: which way is into what is squeezed, positive opens).
        let squeezing = match self.grip {
            Grip::Close if pinched => Some((inner, last_in, -1.0)),
            Grip::Open if spread => Some((outer, last_out, 1.0)),
            _ => None,
        };
        if squeezing.is_none() {
            self.squeeze_loop.reset();
        }
        // Positive opens.
        let dx = match self.grip {
            _ if squeezing.is_some() => {
                let (now, before, into) = squeezing.unwrap_or_default();
                let p = self.squeeze_loop.press(
                    now,
                    before,
                    scene::GRIP_FORCE,
                    scene::GRIP_RESPONSE,
                    growth,
                    step,
                );
                into * p
            }
            Grip::Close if pushing_in < scene::FINGER_MAX_FORCE => -step,
            Grip::Open if pushing_out < scene::FINGER_MAX_FORCE => step,
            Grip::Close | Grip::Open => 0.0,
            Grip::Hold(at) => {
                let mut dx = (at - self.finger).clamp(-step, step);
                if dx < 0.0 && inner > 0.0 {
                    dx = dx.max(-press(inner, last_in, scene::FINGER_MAX_FORCE));
                }
                if dx > 0.0 && outer > 0.0 {
                    dx = dx.min(press(outer, last_out, scene::FINGER_MAX_FORCE));
                }
                dx
            }
        };
        // Whatever the fingers are doing, the gripper gives way to a push
        // along its travel (the arm pressing a finger into something) once
        // it passes the force bound: the push, per finger, is the mean of the
        // inner faces' forces less that of the outer faces' (positive opens).
        let push = inner - outer;
        let push_before = last_in - last_out;
        let dx = if push > scene::FINGER_MAX_FORCE {
            dx.max(-press(push, push_before, scene::FINGER_MAX_FORCE))
        } else if push < -scene::FINGER_MAX_FORCE {
            dx.min(press(-push, -push_before, scene::FINGER_MAX_FORCE))
        } else {
            dx
        };
        // A finger driven into the table stalls at the force bound, as
        // against anything else.
        let [l, r] = self.table_against_opening;
        let stalled = (dx > 0.0 && l.max(r) >= scene::FINGER_MAX_FORCE)
            || (dx < 0.0 && (-l).max(-r) >= scene::FINGER_MAX_FORCE);
        let dx = if stalled { 0.0 } else { dx };
        let dx = if dx.abs() < scene::FINGER_STILL {
            0.0
        } else {
            dx.clamp(-step, step)
        };
        let travel = (self.finger + dx).clamp(0.0, MAX_OPENING / 2.0);
        if let Some((_, _, into)) = squeezing {
            self.squeeze_loop.pressed(into * (travel - self.finger));
        }
        if travel != self.finger {
            self.finger = travel;
            for (i, &fc) in self.arm.finger_colliders.iter().enumerate() {
                self.sets.colliders[fc].set_position_wrt_parent(scene::finger_pose(i, travel));
            }
        }
    }
}
