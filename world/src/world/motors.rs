//! The motor schemas: joint moves, straight lines, guarded moves, settling
//! and the gripper's actuation.

use super::*;

impl World {
    /// Drives the joints to `target` along a smooth joint-space path, then
    /// lets them settle.
    pub(super) fn joint_move(
        &mut self,
        target: ArmPose,
        speed: f32,
        hook: &mut SampleHook<'_>,
    ) -> Outcome {
        let from = self.cmd;
        let span = from
            .iter()
            .zip(&target)
            .map(|(a, b)| (b - a).abs())
            .fold(0.0, f32::max);
        // A smoothstep path peaks at 1.5× its mean speed.
        let steps = ((1.5 * span / speed) / DT).ceil().max(1.0) as u32;
        for i in 1..=steps {
            let t = i as f32 / steps as f32;
            let s = t * t * (3.0 - 2.0 * t);
            for j in 0..5 {
                self.cmd[j] = from[j] + (target[j] - from[j]) * s;
            }
            if let Some(end) = self.guarded_step(None, hook) {
                return end;
            }
        }
        self.settle(None, hook)
    }

    /// Moves the grip point along a straight line to `goal`, keeping the
    /// hand's pitch and roll; with a guard, stops at a touch above it.
    pub(super) fn line(
        &mut self,
        goal: [f32; 3],
        speed: f32,
        guard: Option<&Guard>,
        hook: &mut SampleHook<'_>,
    ) -> Outcome {
        let pitch = robot::hand_pitch(&self.cmd);
        let roll = self.cmd[WRIST_ROLL];
        let from = robot::grip_point(&self.cmd);
        let d = ((goal[0] - from[0]).powi(2)
            + (goal[1] - from[1]).powi(2)
            + (goal[2] - from[2]).powi(2))
        .sqrt();
        let steps = (d / speed / DT).ceil().max(1.0) as u32;
        for i in 1..=steps {
            let t = i as f32 / steps as f32;
            let p = [
                from[0] + (goal[0] - from[0]) * t,
                from[1] + (goal[1] - from[1]) * t,
                from[2] + (goal[2] - from[2]) * t,
            ];
            match robot::solve_ik(p, pitch, roll) {
                Ok(q) => self.cmd = q,
                Err(IkFailure::OutOfReach | IkFailure::JointLimit(_)) => {
                    return self.settle(guard, hook).min_with(Outcome::Blocked);
                }
            }
            if let Some(end) = self.guarded_step(guard, hook) {
                return end;
            }
        }
        self.settle(guard, hook)
    }

    /// One physics step of a move: TimedOut past the time limit; Touched
    /// when the guard's trigger fires (a touch-object resting on the
    /// object, or backing off from anything else; a lower-arm backing off
    /// from the table); Blocked (stopped where it last pressed within the
    /// bound) when the hand presses past the press bound, except a
    /// lower-arm's press on the object, which holds there as Touched.
    pub(super) fn guarded_step(
        &mut self,
        guard: Option<&Guard>,
        hook: &mut SampleHook<'_>,
    ) -> Option<Outcome> {
        let press_before = self.press;
        if self.behavior_step(hook) {
            return Some(Outcome::TimedOut);
        }
        if let Some(g) = guard
            && self.touched(g)
        {
            self.hold_here(!g.lower, hook);
            return Some(Outcome::Touched);
        }
        self.peak_press = self.peak_press.max(self.press);
        if self.press > scene::PRESS_BOUND && self.press > press_before {
            if guard.is_some_and(|g| g.lower) && self.on_object > TOUCH_THRESHOLD {
                // lower-arm on the object: hold there, below the bound.
                self.back_within_the_bound();
                self.rest = Some(Rest {
                    depth: 0.0,
                    last: self.on_object,
                    force: scene::LOWER_HOLD,
                });
                // Until the hold has its force, as a move settles.
                for _ in 0..SETTLE_STEPS {
                    if self.behavior_step(hook) || (self.on_object - scene::LOWER_HOLD).abs() < 1.0
                    {
                        break;
                    }
                }
                return Some(Outcome::Touched);
            }
            self.stop_arm(hook);
            return Some(Outcome::Blocked);
        }
        None
    }

    /// Stops the arm where it last pressed within the bound and lets it
    /// rest there (a touch's rest on the object ends).
    pub(super) fn stop_arm(&mut self, hook: &mut SampleHook<'_>) {
        self.rest = None;
        self.back_within_the_bound();
        for _ in 0..CONTACT_SETTLE_STEPS {
            if self.behavior_step(hook) {
                break;
            }
        }
    }

    /// Puts the arm back, still, at the last pose where it pressed within the
    /// bound, and commands it to stay there.
    pub(super) fn back_within_the_bound(&mut self) {
        self.q = self.q_within;
        self.qd = [0.0; 5];
        self.cmd = self.q;
        self.pose_links();
    }

    /// A guard for a move starting now: lower-arm's (`lower`) or a touch's.
    pub(super) fn guard(&self, lower: bool) -> Guard {
        Guard {
            baseline: self.touch,
            lower,
            table_before: self.table_share(),
        }
    }

    /// Holds the targets until the joints settle; Blocked if they stay far
    /// from them.
    pub(super) fn settle(&mut self, guard: Option<&Guard>, hook: &mut SampleHook<'_>) -> Outcome {
        for _ in 0..SETTLE_STEPS {
            if self.tracking_error() < SETTLE_TOLERANCE {
                break;
            }
            if let Some(end) = self.guarded_step(guard, hook) {
                return end;
            }
        }
        if self.tracking_error() > BLOCKED_ERROR {
            Outcome::Blocked
        } else {
            Outcome::Completed
        }
    }

    /// Drives the fingers; Close ends when both inner sensors fire, Open when
    /// an outer one fires, each after a short squeeze; either ends when the
    /// fingers reach their limit.
    pub(super) fn actuate(&mut self, grip: Grip, hook: &mut SampleHook<'_>) -> Outcome {
        self.grip = grip;
        let limit = MAX_OPENING / 2.0;
        let mut fired: Option<u32> = None;
        loop {
            if self.behavior_step(hook) {
                return Outcome::TimedOut;
            }
            let [l, r] = self.finger_travel();
            let s = self.touch.sensors;
            if let Some(n) = fired.as_mut() {
                *n += 1;
                if *n >= GRIP_SETTLE_STEPS {
                    return Outcome::Touched;
                }
                continue;
            }
            match grip {
                Grip::Close => {
                    if s[LEFT_INNER] > GRIP_THRESHOLD && s[RIGHT_INNER] > GRIP_THRESHOLD {
                        fired = Some(0);
                    } else if l + r < 0.002 {
                        return Outcome::Completed;
                    }
                }
                Grip::Open => {
                    if s[LEFT_OUTER] > GRIP_THRESHOLD || s[RIGHT_OUTER] > GRIP_THRESHOLD {
                        fired = Some(0);
                    } else if l > limit - 0.001 && r > limit - 0.001 {
                        return Outcome::Completed;
                    }
                }
                Grip::Hold(at) => {
                    if (l - at).abs() < 0.002 && (r - at).abs() < 0.002 {
                        return Outcome::Completed;
                    }
                }
            }
        }
    }
}
