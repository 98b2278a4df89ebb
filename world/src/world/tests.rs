use super::*;

/// The fingers' travel after one drive of the gripper in `grip`, from a
/// travel of 2 cm, with the faces' forces `now` after `before` (left
/// inner, left outer, right inner, right outer).
fn driven(grip: Grip, before: [f32; 4], now: [f32; 4]) -> f32 {
    let mut w = World::new(WorldConfig::new(ObjectKind::Stick).seed(1)).expect("a world");
    w.finger = 0.02;
    w.grip = grip;
    let [li, lo, ri, ro] = before;
    w.last_squeeze = [0.5 * (li + ri), 0.5 * (lo + ro)];
    let [li, lo, ri, ro] = now;
    w.touch.sensors = [0.0; 5];
    for (i, f) in [
        (LEFT_INNER, li),
        (LEFT_OUTER, lo),
        (RIGHT_INNER, ri),
        (RIGHT_OUTER, ro),
    ] {
        w.touch.sensors[i] = f;
    }
    w.drive_gripper();
    w.finger
}

#[test]
fn joints_driven_past_their_limits_stop_at_them() {
    for (joint, over) in [(robot::WAIST, 0.5), (robot::WRIST_ROLL, -0.5)] {
        let mut w = World::new(WorldConfig::new(ObjectKind::Stick).seed(1)).expect("a world");
        let [lo, hi] = JOINTS[joint].2;
        let limit = if over > 0.0 { hi } else { lo };
        w.cmd[joint] = limit + over;
        w.advance(600);
        assert_eq!(w.measured_joints()[joint], limit, "{}", JOINTS[joint].1);
        // And it leaves the limit again when driven back.
        w.cmd[joint] = 0.0;
        w.advance(600);
        assert!(w.measured_joints()[joint].abs() < 0.02);
    }
}

#[test]
fn the_servos_follow_their_targets_without_overshoot_and_pose_the_links() {
    // A 0.1 rad step: the critically damped response reaches it without
    // overshoot and rests there; the hand's body is where the closed-form
    // kinematics puts it.
    let mut w = World::new(WorldConfig::new(ObjectKind::Stick).seed(1)).expect("a world");
    let start = w.measured_joints();
    w.cmd[robot::ELBOW] += 0.1;
    let mut peak = 0.0f32;
    for _ in 0..200 {
        w.advance(1);
        peak = peak.max(w.measured_joints()[robot::ELBOW] - start[robot::ELBOW]);
    }
    assert!(peak <= 0.1 + 1e-6, "overshoot to {peak}");
    assert_eq!(w.measured_joints(), w.cmd);
    let hand = *w.bodies()[w.arm.body(Link::Hand)].position();
    let expected = scene::link_poses(&w.cmd)[Link::Hand as usize];
    assert!((hand.translation - expected.translation).length() < 1e-6);
}

#[test]
fn the_gripper_travels_pushes_squeezes_and_gives_way_as_its_law_says() {
    let step = scene::FINGER_SPEED * DT;
    let none = [0.0; 4];
    let close = |b, n| driven(Grip::Close, b, n) - 0.02;
    let open = |b, n| driven(Grip::Open, b, n) - 0.02;
    let hold = |b, n| driven(Grip::Hold(0.02), b, n) - 0.02;
    let near = |a: f32, b: f32| (a - b).abs() < 1e-7;
    // Free travel at full speed; one finger pushes along under the bound
    // and stops at it.
    assert!(near(close(none, none), -step));
    assert!(near(open(none, none), step));
    assert!(near(close(none, [10.0, 0.0, 0.0, 0.0]), -step));
    assert!(near(close(none, [31.0, 0.0, 0.0, 0.0]), 0.0));
    assert!(near(open(none, [0.0, 0.0, 0.0, 31.0]), 0.0));
    // Both faces on: the squeeze goes a fifth of the way to 26 N, after
    // undoing the last step's growth; at 26 N and steady it stays put.
    let growth = World::new(WorldConfig::new(ObjectKind::Stick).seed(1))
        .expect("a world")
        .grip_growth();
    let squeeze = 6.0 * scene::GRIP_RESPONSE / growth;
    let both = |f: f32| [f, 0.0, f, 0.0];
    assert!(near(close(both(20.0), both(20.0)), -squeeze));
    assert!(near(close(both(26.0), both(26.0)), 0.0));
    assert!(close(both(20.0), both(24.0)) > -squeeze, "growth is undone");
    // Holding still, a push within the bound is borne; past it, the
    // gripper gives way in the direction of the push, in both modes.
    let outer = |f: f32| [0.0, f, 0.0, f];
    assert!(near(hold(outer(25.0), outer(25.0)), 0.0));
    let give = 10.0 * scene::GRIP_RESPONSE / growth;
    assert!(near(hold(outer(40.0), outer(40.0)), -give));
    assert!(near(hold(both(40.0), both(40.0)), give));
    // Closing or opening, a finger pushed alone past 60 N (where the
    // mode itself would stand still, at its bound) gives way too.
    assert!(close(none, [70.0, 0.0, 0.0, 0.0]) > 0.0);
    assert!(open(none, [0.0, 70.0, 0.0, 0.0]) < 0.0);
    // One finger pushed alone counts half: 60 N is the bound's mean.
    assert!(near(hold(none, [0.0, 55.0, 0.0, 0.0]), 0.0));
    assert!(hold(none, [0.0, 70.0, 0.0, 0.0]) < 0.0);
    // A closed gripper has nowhere to give way to.
    let mut w = World::new(WorldConfig::new(ObjectKind::Stick).seed(1)).expect("a world");
    w.finger = 0.0;
    w.grip = Grip::Hold(0.0);
    w.touch.sensors[LEFT_OUTER] = 100.0;
    w.touch.sensors[RIGHT_OUTER] = 100.0;
    w.drive_gripper();
    assert_eq!(w.finger, 0.0);
}

#[test]
fn level_objects_rest_level_and_the_mallet_tilts() {
    let p = Placement {
        x: 0.3,
        y: 0.0,
        yaw: 0.0,
    };
    for kind in ObjectKind::ALL {
        let pose = rest_pose(kind, p);
        let tilted = (pose.rotation.to_scaled_axis().length()) > 0.01;
        let expect = kind == ObjectKind::Mallet;
        assert_eq!(tilted, expect, "{kind}");
    }
}

#[test]
fn bad_placements_and_sampling_rates_are_refused() {
    let bad = [
        (f64::NAN, 0.0, 0.0),
        (0.9, 0.0, 0.0),
        (-0.3, 0.0, 0.0),
        (0.3, 0.0, f64::INFINITY),
    ];
    for (x, y, yaw) in bad {
        let err = World::new(
            WorldConfig::new(ObjectKind::Stick)
                .seed(1)
                .placement(Some(Placement { x, y, yaw })),
        );
        assert!(
            matches!(err, Err(WorldError::Placement { .. })),
            "{x} {y} {yaw}"
        );
    }
    assert!(matches!(
        World::new(
            WorldConfig::new(ObjectKind::Stick)
                .seed(1)
                .sample_every(5000)
        ),
        Err(WorldError::SampleEvery(5000))
    ));
}

#[test]
fn any_finite_yaw_is_a_turn_even_one_too_big_for_f32() {
    let at = |yaw: f64| {
        let w = World::new(WorldConfig::new(ObjectKind::Stick).seed(1).placement(Some(
            Placement {
                x: 0.3,
                y: 0.0,
                yaw,
            },
        )))
        .unwrap();
        w.observe().flat()
    };
    let huge = at(1e300);
    assert!(huge.iter().all(|v| v.is_finite()));
    assert_eq!(huge, at(1e300_f64.rem_euclid(std::f64::consts::TAU)));
    assert_eq!(at(0.5), at(0.5));
}
