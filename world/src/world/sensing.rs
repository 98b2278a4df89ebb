//! Sensing and the world's own readings: touch from contact impulses and
//! the table's depth, the samples, the measured joints, placement draws.

use super::*;

impl World {
    /// The pose of `link`'s frame in the world (a finger's: the hand's moved
    /// by the finger's travel).
    pub(super) fn link_pose(&self, link: Link) -> Pose {
        let body = *self.bodies()[self.arm.body(link)].position();
        match link {
            Link::LeftFinger => body * scene::finger_frame(LEFT_FINGER, self.finger),
            Link::RightFinger => body * scene::finger_frame(robot::RIGHT_FINGER, self.finger),
            _ => body,
        }
    }

    /// The hand's contact forces after a step, and the press on it: the
    /// object's contacts from the solver's impulses, the table's from the
    /// hand colliders' depth below the table top ([`scene::TABLE_STIFFNESS`]).
    /// The press is the largest force on any part of the hand but the faces
    /// the gripper squeezes with (the inner faces closing, the outer ones
    /// opening), and, while the hand touches the object, how much more than
    /// its weight the object bears on the table.
    pub(super) fn read_touch(&self) -> (Touch, f32, [f32; 2], [f32; 2]) {
        let mut t = Touch::default();
        let hand = *self.bodies()[self.arm.body(Link::Hand)].position();
        let y = hand.transform_vector(Vector::Y);
        let x = hand.transform_vector(Vector::X);
        let np = &self.sets.narrow_phase;
        // Where a force on finger `i` along `n` (from the finger to what it
        // touches, world frame) is felt.
        let feel = |t: &mut Touch, i: usize, n: Vector, f: f32| {
            // Inner faces look towards the other finger.
            let inner = if i == LEFT_FINGER { -y } else { y };
            let along = n.dot(inner);
            if along > 0.5 {
                t.sensors[INNER_SENSORS[i]] += f;
            } else if along < -0.5 {
                t.sensors[OUTER_SENSORS[i]] += f;
            } else if n.dot(x) > 0.5 {
                t.tips[i] += f;
            } else {
                t.edges += f;
            }
        };
        for (i, &fc) in self.arm.finger_colliders.iter().enumerate() {
            for pair in np.contact_pairs_with(fc) {
                for m in pair.solver_manifolds() {
                    let impulse: f32 = m.points.iter().map(|p| p.data.impulse).sum();
                    if impulse <= 0.0 {
                        continue;
                    }
                    // The manifold normal points from collider 1 to collider 2;
                    // turn it to point from the finger to what it touches.
                    let n = if pair.collider1 == fc {
                        m.data.normal
                    } else {
                        -m.data.normal
                    };
                    feel(&mut t, i, n, impulse / DT);
                }
            }
        }
        for pair in np.contact_pairs_with(self.arm.palm) {
            for m in pair.solver_manifolds() {
                let impulse: f32 = m.points.iter().map(|p| p.data.impulse).sum();
                t.sensors[PALM] += impulse.max(0.0) / DT;
            }
        }
        let object_force = t.total();
        let object_press = t.sensors[PALM] + t.tips[0] + t.tips[1] + t.edges;
        let on_object = object_force > 0.0;
        // The table, where a hand collider reaches below its top; and how
        // hard it resists each finger opening (negative: closing).
        let mut against_opening = [0.0; 2];
        if hand.translation.z < TABLE_REACH {
            let down = Vector::NEG_Z;
            let [fl, ft, fw] = robot::FINGER_SIZE;
            for i in [LEFT_FINGER, robot::RIGHT_FINGER] {
                let pose = hand * scene::finger_pose(i, self.finger);
                let depth = depth_below_table(pose, [fl / 2.0, ft / 2.0, fw / 2.0]);
                if depth > 0.0 {
                    let f = scene::TABLE_STIFFNESS * depth;
                    feel(&mut t, i, down, f);
                    // The table resists a finger that travels into it with
                    // the normal force's share along the travel and the
                    // friction of sliding along its top.
                    let outward = if i == LEFT_FINGER { y } else { -y };
                    let c = down.dot(outward);
                    let friction = self.hooks.table.hand_on_table * (1.0 - c * c).max(0.0).sqrt();
                    against_opening[i] = f * (c + c.signum() * friction);
                }
            }
            let palm = hand * Pose::from_translation(Vector::from(scene::PALM_CENTRE));
            t.sensors[PALM] += scene::TABLE_STIFFNESS * depth_below_table(palm, scene::PALM_HALF);
        }
        // The press.
        let s = t.sensors;
        let (inner, outer) = match self.grip {
            Grip::Close => (0.0, s[LEFT_OUTER].max(s[RIGHT_OUTER])),
            Grip::Open => (s[LEFT_INNER].max(s[RIGHT_INNER]), 0.0),
            Grip::Hold(_) => (
                s[LEFT_INNER].max(s[RIGHT_INNER]),
                s[LEFT_OUTER].max(s[RIGHT_OUTER]),
            ),
        };
        let mut press = [s[PALM], t.tips[0], t.tips[1], t.edges, inner, outer]
            .into_iter()
            .fold(0.0, f32::max);
        if on_object {
            let body = &self.bodies()[self.object.body];
            let weight = body.mass() * scene::GRAVITY;
            let mut on_table = 0.0;
            for pair in np.contact_pairs_with(self.arm.table) {
                for m in pair.solver_manifolds() {
                    let impulse: f32 = m.points.iter().map(|p| p.data.impulse).sum();
                    on_table += impulse.max(0.0) / DT;
                }
            }
            press = press.max(on_table - weight);
        }
        (t, press, against_opening, [object_force, object_press])
    }

    /// Whether the guard's trigger fires: some hand contact rose above its
    /// level at the start of the move; for a lower-arm's guard, only while
    /// the hand touches nothing but the table (on the object it goes on
    /// pressing, up to the press bound).
    pub(super) fn touched(&self, guard: &Guard) -> bool {
        if guard.lower {
            return self.table_share() > TOUCH_THRESHOLD + 1.25 * guard.table_before;
        }
        self.touch
            .channels()
            .iter()
            .zip(guard.baseline.channels())
            .any(|(now, before)| *now > TOUCH_THRESHOLD + 1.25 * before)
    }

    /// Stops at a contact; with `rest` and a press on the object, rests on
    /// it with the touch force from the measured pose; otherwise the targets
    /// become the measured pose raised by [`BACK_OFF`] (off the table, or
    /// what a lower-arm met). Then lets the arm settle there.
    pub(super) fn hold_here(&mut self, rest: bool, hook: &mut SampleHook<'_>) {
        let q = self.measured_joints();
        if rest && self.on_object > TOUCH_THRESHOLD {
            // On the object: rest on it where the touch stopped.
            self.cmd = q;
            self.rest = Some(Rest {
                depth: 0.0,
                last: self.on_object,
                force: self.touch_force,
            });
        } else {
            let p = robot::grip_point(&q);
            self.cmd = robot::solve_ik(
                [p[0], p[1], p[2] + BACK_OFF],
                self.cmd_pitch(),
                self.cmd[WRIST_ROLL],
            )
            .unwrap_or(q);
        }
        for _ in 0..CONTACT_SETTLE_STEPS {
            if self.behavior_step(hook) {
                break;
            }
        }
    }

    pub(super) fn cmd_pitch(&self) -> f32 {
        robot::hand_pitch(&self.cmd)
    }

    pub(super) fn sample(&self) -> Sample {
        Sample {
            observation: self.observe(),
            truth: self.truth(),
        }
    }

    pub(super) fn tracking_error(&self) -> f32 {
        self.measured_joints()
            .iter()
            .zip(self.target)
            .map(|(q, c)| (q - c).abs())
            .fold(0.0, f32::max)
    }

    /// Arm joint positions (rad), where the servos hold them.
    pub fn measured_joints(&self) -> ArmPose {
        self.q
    }

    pub(super) fn finger_travel(&self) -> [f32; 2] {
        [self.finger; 2]
    }

    /// The object's speed: linear (m/s) plus a tenth of angular (rad/s).
    pub fn object_speed(&self) -> f32 {
        let b = &self.bodies()[self.object.body];
        b.linvel().length() + 0.1 * b.angvel().length()
    }

    pub(super) fn check_finite(&mut self) {
        let finite = self
            .sets
            .bodies
            .iter()
            .all(|(_, b)| b.translation().is_finite() && b.rotation().is_finite());
        if !finite {
            self.diverged = true;
        }
    }

    pub(super) fn bodies(&self) -> &RigidBodySet {
        &self.sets.bodies
    }

    pub(super) fn random_placement(&mut self) -> Placement {
        let [r0, r1] = PLACEMENT_DISTANCE;
        let r = r0 as f64 + (r1 - r0) as f64 * self.rng.random::<f64>();
        let bearing = PLACEMENT_BEARING as f64 * (2.0 * self.rng.random::<f64>() - 1.0);
        let yaw = core::f64::consts::PI * (2.0 * self.rng.random::<f64>() - 1.0);
        let (b, r) = (bearing as f32, r as f32);
        Placement {
            x: (r * cos(b)) as f64,
            y: (r * sin(b)) as f64,
            yaw,
        }
    }
}
