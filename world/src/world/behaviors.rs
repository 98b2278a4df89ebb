//! The behaviors of the table, each as the motor schemas it runs.

use super::*;

impl World {
    pub(super) fn reset_robot(&mut self, hook: &mut SampleHook<'_>) -> Outcome {
        // Let go first: open away from what the inner faces hold, or close
        // away from what the outer faces press on (a frame's legs); with
        // nothing in the fingers, keep the opening until clear of the object.
        let [l, r] = self.finger_travel();
        let mean = 0.5 * (l + r);
        let s = self.touch.sensors;
        let release = if s[LEFT_INNER] > GRIP_THRESHOLD || s[RIGHT_INNER] > GRIP_THRESHOLD {
            MAX_OPENING / 2.0
        } else if s[LEFT_OUTER] > GRIP_THRESHOLD || s[RIGHT_OUTER] > GRIP_THRESHOLD {
            (mean - RELEASE_CLEARANCE).clamp(0.0, START_OPENING / 2.0)
        } else {
            mean
        };
        let mut end = self.actuate_within(Grip::Hold(release), RELEASE_STEPS, hook);
        // Then rise clear of the object, go home, and set the start opening
        // there, where nothing is in the way.
        let start = robot::start_pose();
        let here = robot::grip_point(&self.cmd);
        let home = robot::grip_point(&start);
        if end != Outcome::TimedOut && here[2] < home[2] - 0.01 {
            end = self.line([here[0], here[1], home[2]], RESET_LIFT_SPEED, None, hook);
        }
        if end != Outcome::TimedOut {
            end = self.joint_move(start, RESET_JOINT_SPEED, hook);
        }
        if end != Outcome::TimedOut {
            end = self.actuate_within(Grip::Hold(START_OPENING / 2.0), RELEASE_STEPS, hook);
        }
        self.roll_offset = 0.0;
        self.pitch_offset = 0.0;
        if end == Outcome::TimedOut {
            return Outcome::TimedOut;
        }
        // At home the hand is high above the table: anything it still
        // touches is the object, which it failed to let go of.
        let [l, r] = self.finger_travel();
        let opening_ok =
            (l - START_OPENING / 2.0).abs() < 0.003 && (r - START_OPENING / 2.0).abs() < 0.003;
        let free = self.touch.channels().iter().all(|&f| f <= TOUCH_THRESHOLD);
        if self.tracking_error() > HOME_ERROR || !opening_ok || !free {
            Outcome::Blocked
        } else {
            Outcome::Completed
        }
    }

    pub(super) fn rotate_joint(
        &mut self,
        joint: usize,
        delta: f32,
        hook: &mut SampleHook<'_>,
    ) -> Outcome {
        let [lo, hi] = JOINTS[joint].2;
        let wanted = self.cmd[joint] + delta;
        let mut target = self.cmd;
        target[joint] = wanted.clamp(lo, hi);
        let end = self.joint_move(target, JOINT_SPEED, hook);
        if end == Outcome::Completed && target[joint] != wanted {
            Outcome::Blocked
        } else {
            end
        }
    }

    pub(super) fn touch_object(&mut self, offset: f32, hook: &mut SampleHook<'_>) -> Outcome {
        let pose = *self.bodies()[self.object.body].position();
        let axis = pose.transform_vector(Vector::X);
        let axis_yaw = atan2(axis.y, axis.x);
        let horizontal = Vector::new(cos(axis_yaw), sin(axis_yaw), 0.0);
        let point = pose.translation + horizontal * offset;
        let top = self
            .object_corners()
            .iter()
            .map(|c| c[2])
            .fold(f32::MIN, f32::max);
        let waist = atan2(point.y, point.x);
        let roll = wrap_angle(robot::roll_across(waist, axis_yaw) + self.roll_offset);
        let pitch = core::f32::consts::FRAC_PI_2 + self.pitch_offset;
        let above = top + APPROACH_CLEARANCE;
        // Rise clear of the object before moving across it.
        let here = robot::grip_point(&self.cmd);
        if here[2] < above {
            let end = self.line([here[0], here[1], above], LIFT_SPEED, None, hook);
            if end != Outcome::Completed {
                return end;
            }
        }
        let Ok(target) = robot::solve_ik([point.x, point.y, above], pitch, roll) else {
            return Outcome::Blocked;
        };
        let end = self.joint_move(target, JOINT_SPEED, hook);
        if end != Outcome::Completed {
            return end;
        }
        // Descend: quickly to just above the top, then slowly to the first
        // contact, or until the arm can go no lower.
        let guard = self.guard(false);
        let end = self.line(
            [point.x, point.y, top + SLOW_ZONE],
            APPROACH_SPEED,
            Some(&guard),
            hook,
        );
        if end != Outcome::Completed {
            return end;
        }
        match self.line([point.x, point.y, -0.02], CONTACT_SPEED, Some(&guard), hook) {
            // Reaching below the table top without a touch means the arm was
            // held back by something no sensor felt.
            Outcome::Completed => Outcome::Blocked,
            other => other,
        }
    }

    pub(super) fn vertical(
        &mut self,
        height: f32,
        guarded: bool,
        hook: &mut SampleHook<'_>,
    ) -> Outcome {
        let here = robot::grip_point(&self.cmd);
        let goal = [here[0], here[1], height];
        if guarded {
            let guard = self.guard(true);
            self.line(goal, APPROACH_SPEED, Some(&guard), hook)
        } else {
            self.line(goal, LIFT_SPEED, None, hook)
        }
    }

    /// Drives the fingers to a held opening for at most `steps` steps: Completed
    /// when they reach it or the steps run out (the caller checks where
    /// they are), TimedOut only past the behavior's time limit.
    pub(super) fn actuate_within(
        &mut self,
        grip: Grip,
        steps: u32,
        hook: &mut SampleHook<'_>,
    ) -> Outcome {
        let deadline = self.step_deadline;
        self.step_deadline = deadline.min(self.steps_in_behavior + steps);
        self.actuate(grip, hook);
        let timed_out = self.steps_in_behavior >= deadline;
        self.step_deadline = deadline;
        if timed_out {
            Outcome::TimedOut
        } else {
            Outcome::Completed
        }
    }
}
