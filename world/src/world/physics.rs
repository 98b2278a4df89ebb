//! A physics step and what drives it: the servos that pose the links, the
//! touch's rest, the samples.

use super::*;

impl World {
    /// One physics step with the current joint targets.
    pub(super) fn physics_step(&mut self) {
        self.drive_arm();
        self.drive_gripper();
        self.sets
            .step(&mut self.pipeline, &self.params, &self.hooks);
        self.steps += 1;
        let (touch, press, against_opening, [contact, on_object]) = self.read_touch();
        self.touch = touch;
        self.on_object = on_object;
        self.object_contact = contact;
        self.drive_rest();
        self.table_against_opening = against_opening;
        // The press through the force sensing's low-pass filter.
        self.press += (press - self.press) * DT / (PRESS_FILTER + DT);
        if press <= scene::PRESS_BOUND {
            self.q_within = self.q;
        }
    }

    /// One physics step of the running behavior; records a sample when
    /// due. Returns true when the behavior's time limit has passed.
    pub(super) fn behavior_step(&mut self, hook: &mut SampleHook<'_>) -> bool {
        self.physics_step();
        self.steps_in_behavior += 1;
        self.since_sample += 1;
        if self.since_sample >= self.sample_every {
            self.since_sample = 0;
            self.push_sample(hook);
        }
        self.steps_in_behavior >= self.step_deadline
    }

    /// Records a sample of the running behavior and shows it to `hook`.
    pub(super) fn push_sample(&mut self, hook: &mut SampleHook<'_>) {
        let s = self.sample();
        self.recording.push(s);
        hook(self);
    }

    /// Advances the joints one step along the servos' response to their
    /// targets (see [`scene::SERVO_FREQUENCY`]; implicit Euler, stable at any
    /// step), stopping each at its limits, and poses the links there for
    /// the coming step.
    pub(super) fn drive_arm(&mut self) {
        let w = scene::SERVO_FREQUENCY;
        let (k, c) = (w * w, 2.0 * w);
        self.q_before = self.q;
        self.target = self.rest_target();
        for (j, (_, _, [lo, hi])) in JOINTS.iter().enumerate() {
            let error = self.target[j] - self.q[j];
            if error.abs() < SERVO_STILL && self.qd[j].abs() < SERVO_STILL_SPEED {
                self.q[j] = self.target[j].clamp(*lo, *hi);
                self.qd[j] = 0.0;
                continue;
            }
            let v = (self.qd[j] + DT * k * error) / (1.0 + DT * c + DT * DT * k);
            let q = self.q[j] + DT * v;
            let limited = q.clamp(*lo, *hi);
            self.qd[j] = if limited == q { v } else { 0.0 };
            self.q[j] = limited;
        }
        if self.q != self.q_before {
            self.pose_links();
        }
    }

    /// The servos' target: the commanded pose, lowered by a rest's depth
    /// (the hand's pitch and roll kept).
    pub(super) fn rest_target(&self) -> ArmPose {
        match self.rest {
            Some(r) if r.depth != 0.0 => {
                let p = robot::grip_point(&self.cmd);
                robot::solve_ik(
                    [p[0], p[1], p[2] - r.depth],
                    self.cmd_pitch(),
                    self.cmd[WRIST_ROLL],
                )
                .unwrap_or(self.cmd)
            }
            _ => self.cmd,
        }
    }

    /// Adjusts a rest's depth for the next step so that the hand's press
    /// on the object approaches the rest's force, by the squeeze's law
    /// (the force of a contact pressed in grows with how far it is pressed,
    /// [`World::grip_growth`] a metre, so first undo the last step's
    /// growth, then close a fixed share of the gap), at most the slow
    /// descent's speed a step, within [`scene::REST_REACH`] below where the
    /// touch stopped and never further down while a hand part is on the
    /// table.
    pub(super) fn drive_rest(&mut self) {
        let Some(mut r) = self.rest else {
            return;
        };
        // (A rest's descent is the schema's, not a move: it is never
        // stopped, only bounded by its reach and the table.)
        let now = self.on_object;
        let press = ((r.force - now) * scene::GRIP_RESPONSE - (now - r.last)) / self.grip_growth();
        let step = CONTACT_SPEED * DT;
        let mut depth = r.depth + press.clamp(-step, step);
        if self.table_share() > TOUCH_THRESHOLD {
            // The table bears on the hand: no deeper.
            depth = depth.min(r.depth);
        }
        r.depth = depth.clamp(-BACK_OFF, scene::REST_REACH);
        r.last = now;
        self.rest = Some(r);
    }

    /// What the table bears on the hand (N): its contacts beyond the object's.
    pub(super) fn table_share(&self) -> f32 {
        (self.touch.total() - self.object_contact).max(0.0)
    }

    /// Ends a rest, the hand staying where the rest had it.
    pub(super) fn end_rest(&mut self) {
        if self.rest.take().is_some() {
            self.cmd = self.q;
            self.target = self.q;
        }
    }

    /// Sets the links' next kinematic poses from the joints.
    pub(super) fn pose_links(&mut self) {
        for (h, pose) in self.arm.links.iter().zip(scene::link_poses(&self.q)) {
            self.sets.bodies[*h].set_next_kinematic_position(pose);
        }
    }

    /// How fast the contact force on a finger pressed into the object grows
    /// per metre pressed, per step (N/m): proportional to the object's mass
    /// ([`scene::GRIP_GROWTH_PER_KG`]).
    pub(super) fn grip_growth(&self) -> f32 {
        scene::GRIP_GROWTH_PER_KG * self.bodies()[self.object.body].mass()
    }
}
