//! Pins the physics the paper depends on: which offsets of which objects a
//! grasp lifts, binding by opening the gripper inside the frames, a held stick
//! staying in the hand, touches that stop at the first contact. Every case
//! runs over several random placements (seeds) and at the corners of the
//! placement band, and judges the object's motion in the world and relative
//! to the hand (I1 in the hand frame, from the simulator's own poses).

use affordance_world::{
    ObjectKind, Outcome, Placement, StepResult, World, WorldConfig, hand_frame_spread,
    parse_sequence, scene,
};

const SEEDS: [u64; 4] = [1, 2, 3, 4];

/// Every starting condition a case runs from: random seeds, then the band's corners.
fn placements() -> Vec<(u64, Option<Placement>)> {
    let mut all: Vec<_> = SEEDS.iter().map(|&s| (s, None)).collect();
    all.extend(Placement::band_corners().into_iter().map(|p| (0, Some(p))));
    all
}

/// Runs h0 and then `sequence`; returns the results of the sequence's behaviors.
fn run(object: ObjectKind, start: (u64, Option<Placement>), sequence: &str) -> Vec<StepResult> {
    let mut world =
        World::new(WorldConfig::new(object).seed(start.0).placement(start.1)).expect("world");
    world.step_action(0).expect("h0");
    parse_sequence(sequence)
        .expect("sequence")
        .into_iter()
        .map(|b| world.step(b).expect("step"))
        .collect()
}

fn spread(r: &StepResult, object: ObjectKind) -> f32 {
    hand_frame_spread(&r.trajectory, object)
}

/// Touch at `offset`, close, lift from every starting condition: for each,
/// the start, how far the object rose and its hand-frame spread (m).
fn grasp_and_lift(object: ObjectKind, offset: &str) -> Vec<((u64, Option<Placement>), f32, f32)> {
    let seq = format!("touch-object({offset}) close-gripper lift-arm(+20)");
    placements()
        .into_iter()
        .map(|start| {
            let lift = &run(object, start, &seq)[2];
            (start, lift.object_rise(), spread(lift, object))
        })
        .collect()
}

/// Asserts that the grasp raises the object at least 15 cm and keeps it in
/// the hand, from every starting condition.
fn assert_lifted(object: ObjectKind, offset: &str) {
    for (start, h, s) in grasp_and_lift(object, offset) {
        assert!(
            h >= 0.15 && s < 0.02,
            "{object} at {offset} from {start:?}: rose {h:.3} m, hand-frame spread {s:.4} m"
        );
    }
}

/// Asserts that the grasp leaves the object on the table.
fn assert_not_lifted(object: ObjectKind, offset: &str) {
    for (start, h, _) in grasp_and_lift(object, offset) {
        assert!(
            h < 0.02,
            "{object} at {offset} from {start:?}: rose {h:.3} m"
        );
    }
}

#[test]
fn the_stick_is_lifted_at_every_offset() {
    for offset in ["-10", "0", "+10"] {
        assert_lifted(ObjectKind::Stick, offset);
    }
}

#[test]
fn the_dumbbell_is_lifted_at_its_middle_only() {
    assert_lifted(ObjectKind::Dumbbell, "0");
    assert_not_lifted(ObjectKind::Dumbbell, "-10");
    assert_not_lifted(ObjectKind::Dumbbell, "+10");
}

#[test]
fn the_spindle_is_lifted_beside_its_flange_not_on_it() {
    assert_lifted(ObjectKind::Spindle, "-10");
    assert_lifted(ObjectKind::Spindle, "+10");
    assert_not_lifted(ObjectKind::Spindle, "0");
}

#[test]
fn the_mallet_is_lifted_by_its_handle_not_by_its_head() {
    assert_lifted(ObjectKind::Mallet, "0");
    assert_not_lifted(ObjectKind::Mallet, "+10");
    // Held at its handle's far end (−10, 17–22 cm from the centre of mass)
    // the 26 N grip still holds it level: the mallet does not turn in the hand.
    assert_lifted(ObjectKind::Mallet, "-10");
}

#[test]
fn no_offset_lifts_the_beam() {
    for offset in ["-10", "0", "+10"] {
        assert_not_lifted(ObjectKind::Beam, offset);
    }
}

#[test]
fn the_beam_is_pushed_along_by_a_finger_beside_it() {
    // touch-object(±10) lands the fingertips on the beam's top near one end;
    // a first rotate-arm drags them off its top, and rotate-arm back pushes
    // the beam with a finger's outer face. Which way works depends on how
    // the beam lies, so every placement gets the four variants.
    let mut variants = Vec::new();
    for offset in ["+10", "-10"] {
        for (away, back) in [("-20", "+20"), ("+20", "-20")] {
            variants.push(format!(
                "touch-object({offset}) rotate-arm({away}) rotate-arm({back})"
            ));
            variants.push(format!(
                "touch-object({offset}) rotate-arm({away}) lower-arm(0) rotate-arm({back})"
            ));
        }
    }
    for start in placements() {
        let mut best = 0.0f32;
        for seq in &variants {
            let r = run(ObjectKind::Beam, start, seq);
            let push = r.last().unwrap();
            assert!(push.object_rise() < 0.02, "the beam rose from {start:?}");
            // Pushed, not held: the beam follows the wrist loosely (its
            // corners spread 2–3.5 cm in the hand frame, about the paper's
            // ε), so it does not count as bound every time.
            if spread(push, ObjectKind::Beam) < 0.035 {
                best = best.max(push.object_slide());
            }
        }
        assert!(
            best > 0.05,
            "no variant pushed the beam along from {start:?} (best {best:.3} m)"
        );
    }
}

/// Touch between the legs, open, rotate: the frame moves with the wrist.
fn assert_binds_by_opening(object: ObjectKind, offset: &str) {
    for start in placements() {
        for turn in ["+20", "-20"] {
            let seq = format!("touch-object({offset}) open-gripper rotate-arm({turn})");
            let r = run(object, start, &seq);
            assert_eq!(
                r[1].outcome,
                Outcome::Touched,
                "{object}: open-gripper met no leg"
            );
            let (d, s) = (r[2].object_slide(), spread(&r[2], object));
            assert!(
                d > 0.05 && s < 0.02,
                "{object} at {offset}, rotate-arm({turn}) from {start:?}: moved {d:.3} m, spread {s:.4} m"
            );
        }
    }
}

#[test]
fn the_h_frame_binds_by_opening_between_its_legs() {
    assert_binds_by_opening(ObjectKind::HFrame, "-10");
    assert_binds_by_opening(ObjectKind::HFrame, "+10");
}

#[test]
fn the_pi_frame_binds_by_opening_between_its_legs() {
    assert_binds_by_opening(ObjectKind::PiFrame, "-10");
}

#[test]
fn a_held_stick_stays_in_the_hand_until_reset_robot_drops_it() {
    for start in placements() {
        let r = run(
            ObjectKind::Stick,
            start,
            "touch-object(0) close-gripper lift-arm(+20) rotate-arm(+20) rotate-wrist(+20) \
             pitch-wrist(-20) rotate-arm(-20) rotate-wrist(-20) pitch-wrist(+20) reset-robot",
        );
        for step in &r[3..9] {
            let s = spread(step, ObjectKind::Stick);
            assert!(
                s < 0.01,
                "{} from {start:?}: spread {s:.4} m",
                step.behavior
            );
            assert!(
                step.last().truth.object_position[2] > 0.15,
                "{} dropped it",
                step.behavior
            );
        }
        let dropped = r[9].last().truth.object_position[2];
        assert!(
            dropped < 0.03,
            "reset-robot left the stick at {dropped:.3} m from {start:?}"
        );
    }
}

#[test]
fn the_squeeze_settles_under_the_bound_for_the_lightest_and_heaviest_user_boxes() {
    // The objects file's extremes: 0.05 kg (density 100, a tall bar) and
    // 2 kg (density 5000), both inside the start opening, at every start.
    for (size, density) in [([30.0, 3.5, 4.8], 100.0), ([30.0, 3.5, 3.8], 5000.0)] {
        let text = format!(
            "[[object]]\nname = \"box\"\ncolor = [0.5, 0.5, 0.5]\ndensity = {density}\n\
             [[object.box]]\nsize = [{}, {}, {}]\nat = [0, 0]\n",
            size[0], size[1], size[2]
        );
        let kind = affordance_world::parse_objects(&text, "extremes", &[]).expect("a box")[0];
        for start in placements() {
            let mut world = World::new(
                WorldConfig::new(kind)
                    .seed(start.0)
                    .sample_every(1)
                    .placement(start.1),
            )
            .expect("world");
            world.step_action(0).expect("h0");
            world
                .step(parse_sequence("touch-object(0)").unwrap()[0])
                .expect("touch");
            let m = affordance_world::squeeze::measure::measure_close(&mut world)
                .expect("close")
                .unwrap_or_else(|| panic!("density {density} from {start:?}: never pinched"));
            assert!(m.holds(), "density {density} from {start:?}: {m:?}");
        }
    }
}

/// Within this of `scene::TOUCH_FORCE` a rest holds (N).
const REST_TOLERANCE: f32 = 1.5;

#[test]
fn touch_object_rests_on_the_object_with_the_touch_force_and_stops_at_the_table() {
    // (object, offset, whether the first contact is the object's top: the
    // stick's fingers straddle the bar and meet the table.)
    let cases = [
        (ObjectKind::Stick, "0", false),
        (ObjectKind::Dumbbell, "+10", true),
        (ObjectKind::Beam, "0", true),
        (ObjectKind::Spindle, "0", true),
        (ObjectKind::HFrame, "0", true),
    ];
    for (object, offset, on_object) in cases {
        for start in placements() {
            let r = run(object, start, &format!("touch-object({offset})"));
            let touch = &r[0];
            assert_eq!(touch.outcome, Outcome::Touched, "{object} from {start:?}");
            let end = touch.last().truth;
            let hand_force = end.touch.total();
            if on_object {
                assert!(
                    (hand_force - scene::TOUCH_FORCE).abs() < REST_TOLERANCE,
                    "{object} at {offset} from {start:?}: resting with {hand_force:.1} N"
                );
            } else {
                assert!(
                    hand_force < 0.5,
                    "{object} at {offset} from {start:?}: {hand_force:.1} N after touching the table"
                );
            }
            // Nothing sinks into the table: the fingertips stay above it.
            assert!(
                end.grip_point[2] > -0.002,
                "{object}: grip point at {:?}",
                end.grip_point
            );
            assert!(
                touch.object_rise().abs() < 0.01,
                "{object}: the touch moved the object"
            );
        }
    }
}

#[test]
fn a_rest_persists_through_the_gripper_and_is_ended_by_a_lift() {
    for start in placements() {
        let r = run(
            ObjectKind::Dumbbell,
            start,
            "touch-object(+10) close-gripper open-gripper lift-arm(+20)",
        );
        for (i, what) in [(1, "close-gripper"), (2, "open-gripper")] {
            let f = r[i].last().truth.touch.total();
            assert!(
                (f - scene::TOUCH_FORCE).abs() < REST_TOLERANCE,
                "{what} from {start:?}: the rest reads {f:.1} N"
            );
        }
        let lifted = r[3].last().truth.touch.total();
        assert!(
            lifted < 0.5,
            "still pressing {lifted:.1} N after lift-arm from {start:?}"
        );
        assert!(
            r[3].object_rise().abs() < 0.01,
            "the lift took the dumbbell along"
        );
    }
}

#[test]
fn lower_arm_presses_on_the_object_up_to_the_press_bound_and_holds_there() {
    // From the start posture the hand goes straight down; on the beam (a
    // placement under the hand) it presses to the bound, on the table it
    // stops at the contact.
    let mut pressed = 0;
    for seed in 1..=12 {
        let r = run(ObjectKind::Beam, (seed, None), "lower-arm(0)");
        let lower = &r[0];
        let f = lower.last().truth.touch.total();
        if lower.outcome == Outcome::Touched && f > scene::TOUCH_FORCE {
            pressed += 1;
            assert!(
                (f - scene::LOWER_HOLD).abs() < 2.0 * REST_TOLERANCE && f <= scene::PRESS_BOUND,
                "seed {seed}: holding with {f:.1} N"
            );
            assert!(lower.object_rise().abs() < 0.005);
        } else {
            assert!(
                matches!(lower.outcome, Outcome::Touched | Outcome::Completed),
                "seed {seed}: {:?}",
                lower.outcome
            );
            assert!(
                f < 0.5,
                "seed {seed}: {f:.1} N without the beam under the hand"
            );
        }
    }
    assert!(pressed > 0, "no seed put the beam under the hand");
}

#[test]
fn wrist_behaviors_before_touch_object_change_the_approach() {
    use affordance_world::robot::hand_pitch;
    let start = (3, None);
    let plain = run(ObjectKind::Stick, start, "touch-object(0)");
    let pitched = run(ObjectKind::Stick, start, "pitch-wrist(+20) touch-object(0)");
    let rolled = run(
        ObjectKind::Stick,
        start,
        "rotate-wrist(+20) touch-object(0)",
    );
    let q = |r: &StepResult| r.last().truth.joints;
    let p0 = hand_pitch(&q(&plain[0]));
    let p1 = hand_pitch(&q(&pitched[1]));
    assert!(
        ((p1 - p0).to_degrees() - 20.0).abs() < 1.5,
        "pitch {:.1}° vs {:.1}°",
        p1.to_degrees(),
        p0.to_degrees()
    );
    let r0 = q(&plain[0])[4];
    let r1 = q(&rolled[1])[4];
    assert!(
        ((r1 - r0).to_degrees() - 20.0).abs() < 1.5,
        "roll {r0} vs {r1}"
    );
    for r in [&pitched[1], &rolled[1]] {
        assert_eq!(r.outcome, Outcome::Touched, "{}", r.behavior);
    }
}

#[test]
fn trajectories_start_before_the_first_step_and_end_with_the_final_state() {
    let mut world = World::new(
        WorldConfig::new(ObjectKind::Dumbbell)
            .seed(9)
            .sample_every(7),
    )
    .unwrap();
    let before = world.observe();
    let r = world.step_action(8).unwrap();
    let t = &r.trajectory;
    assert_eq!(t[0].observation, before);
    assert_eq!(t.last().unwrap().observation, world.observe());
    let dt = affordance_world::scene::DT as f64;
    for pair in t.windows(2).take(t.len() - 2) {
        let gap = pair[1].observation.sim_time - pair[0].observation.sim_time;
        assert!((gap - 7.0 * dt).abs() < 1e-9, "gap {gap}");
    }
    let expected = r.steps as usize / 7 + 1 + usize::from(!r.steps.is_multiple_of(7));
    assert_eq!(t.len(), expected);
}

#[test]
fn observations_have_the_spec_layout_and_stay_in_bounds() {
    let (low, high) = affordance_world::observation::flat_bounds();
    for object in ObjectKind::ALL {
        let mut world = World::new(WorldConfig::new(object).seed(5)).unwrap();
        assert!(!world.object_out_of_reach(), "{object} starts out of reach");
        for action in 0..14 {
            let r = world.step_action(action).unwrap();
            for s in &r.trajectory {
                let flat = s.observation.flat();
                assert_eq!(flat.len(), 149);
                assert_eq!(s.observation.corner_count, object.corner_count());
                assert!(
                    flat[77 + 3 * object.corner_count()..]
                        .iter()
                        .all(|&v| v == 0.0)
                );
                assert_eq!(&flat[74..77], &object.spec().color);
                for (i, v) in flat.iter().enumerate() {
                    assert!(*v >= low[i] && *v <= high[i], "{object}: float {i} = {v}");
                }
            }
        }
    }
}

/// FNV-1a over the bits of every float of every observation.
fn digest(values: impl Iterator<Item = f32>) -> u64 {
    values.fold(0xcbf2_9ce4_8422_2325u64, |h, v| {
        v.to_bits().to_le_bytes().iter().fold(h, |h, b| {
            (h ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01b3)
        })
    })
}

fn rollout_digest() -> u64 {
    let mut world = World::new(WorldConfig::new(ObjectKind::Dumbbell).seed(42)).unwrap();
    let mut flat = world.observe().flat();
    for action in [0, 8, 13, 10, 1, 3, 5, 0, 9, 12, 2] {
        for s in world.step_action(action).unwrap().trajectory {
            flat.extend(s.observation.flat());
        }
    }
    digest(flat.into_iter())
}

#[test]
fn the_same_seed_and_actions_give_bit_identical_observations() {
    let a = rollout_digest();
    assert_eq!(a, rollout_digest());
    // The golden digest: the same on every x86-64 machine (rapier's
    // enhanced-determinism and libm for the world's own maths). A change to
    // the scene, the behaviors or the solver settings changes it on purpose;
    // then update it here and say so in the commit.
    assert_eq!(a, GOLDEN_DIGEST, "digest {a:#018x}");
    let other = World::new(WorldConfig::new(ObjectKind::Dumbbell).seed(43))
        .unwrap()
        .observe();
    let first = World::new(WorldConfig::new(ObjectKind::Dumbbell).seed(42))
        .unwrap()
        .observe();
    assert_ne!(
        other.corners, first.corners,
        "different seeds, same placement"
    );
}

const GOLDEN_DIGEST: u64 = 0x6ec7_5c92_20e7_ed49;

#[test]
fn a_parameter_out_of_range_is_refused_and_nothing_runs() {
    let mut world = World::new(WorldConfig::new(ObjectKind::Stick).seed(1)).unwrap();
    let t = world.sim_time();
    let bad = affordance_world::Behavior {
        kind: affordance_world::BehaviorKind::RotateArm,
        parameter: 120.0,
    };
    let err = world.step(bad).unwrap_err();
    assert!(err.to_string().contains("-90..=90 deg"), "{err}");
    assert!(world.step_action(14).is_err());
    assert_eq!(world.sim_time(), t);
}

#[test]
fn objects_settle_as_the_spec_describes() {
    for object in ObjectKind::ALL {
        for seed in SEEDS {
            let world = World::new(WorldConfig::new(object).seed(seed)).unwrap();
            let corners = world.object_corners();
            let low = corners.iter().map(|c| c[2]).fold(f32::MAX, f32::min);
            assert!(low.abs() < 0.003, "{object}: lowest corner at {low}");
            // The −u end of the mallet's handle (the first box's first
            // corners) rests on the table; the others lie level (the
            // spindle on its flange).
            let end = corners[0][2].min(corners[3][2]);
            let tilted = corners[4][2] - corners[5][2];
            if object.spec().rests_on_end {
                assert!(end < 0.003, "{object}: its end is at {end}");
                assert!(tilted.abs() > 0.005, "{object} lies level");
            } else {
                assert!(tilted.abs() < 0.002, "{object} tilts by {tilted}");
            }
        }
    }
}

#[test]
fn an_object_carried_behind_the_robot_is_out_of_reach() {
    let r = run(
        ObjectKind::Stick,
        (2, None),
        "touch-object(0) close-gripper lift-arm(+20) rotate-arm(+90) rotate-arm(+90) reset-robot",
    );
    assert!(
        !r[2].object_out_of_reach,
        "a lifted stick in front is in reach"
    );
    let p = r[5].last().truth.object_position;
    let bearing = p[1].atan2(p[0]).to_degrees();
    assert!(
        bearing.abs() > 100.0,
        "the stick was dropped at bearing {bearing:.0}°"
    );
    assert!(
        r[5].object_out_of_reach,
        "dropped at bearing {bearing:.0}°, still in reach"
    );
}

/// The contact force on the whole hand at the end of a behavior (N).
fn hand_force(r: &StepResult) -> f32 {
    r.last().truth.touch.total()
}

/// Asserts that h0 let go and went home: COMPLETED, the start posture and
/// opening, nothing touching the hand, the object back down on the table.
/// With `holding`, first that the sequence left the object held or hooked
/// (pressed by the hand with more than 5 N), so that there was something
/// to let go of.
fn assert_let_go(
    object: ObjectKind,
    start: (u64, Option<Placement>),
    sequence: &str,
    holding: bool,
) {
    let r = run(object, start, &format!("{sequence} reset-robot"));
    let h0 = r.last().unwrap();
    let what = format!("{object}: {sequence} from {start:?}");
    if holding {
        let before = &r[r.len() - 2];
        assert!(
            hand_force(before) > 5.0,
            "{what}: nothing held before h0 ({:.1} N)",
            hand_force(before)
        );
    }
    assert_eq!(h0.outcome, Outcome::Completed, "{what}");
    let t = h0.last().truth;
    let home = affordance_world::robot::start_pose();
    for (q, h) in t.joints.iter().zip(home) {
        assert!((q - h).abs() < 0.02, "{what}: joints {:?}", t.joints);
    }
    let half = affordance_world::robot::START_OPENING / 2.0;
    assert!(
        t.fingers.iter().all(|f| (f - half).abs() < 0.003),
        "{what}: fingers at {:?}",
        t.fingers
    );
    let on_hand = hand_force(h0);
    assert!(on_hand < 0.3, "{what}: {on_hand:.1} N still on the hand");
    assert!(
        t.object_position[2] < 0.08,
        "{what}: the object is {:.3} m up",
        t.object_position[2]
    );
}

#[test]
fn reset_robot_lets_go_of_every_grasp_and_hook() {
    let held = "touch-object(0) close-gripper lift-arm(+20)";
    let cases = [
        (ObjectKind::Stick, held),
        (
            ObjectKind::Stick,
            "touch-object(-10) close-gripper lift-arm(+20)",
        ),
        (
            ObjectKind::Stick,
            "touch-object(+10) close-gripper rotate-arm(-20)",
        ),
        (
            ObjectKind::Spindle,
            "touch-object(+10) close-gripper lift-arm(+20)",
        ),
        (
            ObjectKind::Spindle,
            "touch-object(-10) close-gripper rotate-arm(+20)",
        ),
        (ObjectKind::Mallet, held),
        (ObjectKind::Dumbbell, held),
        // Held tipped in the hand.
        (
            ObjectKind::Mallet,
            "touch-object(0) close-gripper lift-arm(+20) pitch-wrist(-20) rotate-wrist(+20)",
        ),
        // Hooked from inside, pressing outward on the legs.
        (
            ObjectKind::HFrame,
            "touch-object(-10) open-gripper rotate-arm(+20)",
        ),
        (
            ObjectKind::HFrame,
            "touch-object(+10) open-gripper rotate-arm(-20)",
        ),
        (
            ObjectKind::PiFrame,
            "touch-object(-10) open-gripper lift-arm(+20)",
        ),
    ];
    for (object, sequence) in cases {
        for start in placements() {
            assert_let_go(object, start, sequence, true);
        }
    }
}

#[test]
fn reset_robot_leaves_the_states_it_once_timed_out_in() {
    // States in which h0 used to squeeze until its time limit and stay
    // holding the object (found by `examples/h0_probe.rs`): the fingers
    // wedged on something wider than the start opening.
    let cases = [
        (
            ObjectKind::Mallet,
            10,
            "touch-object(0) touch-object(+10) pitch-wrist(-20)",
        ),
        (
            ObjectKind::Dumbbell,
            27,
            "rotate-wrist(-20) lower-arm(0) lower-arm(0) pitch-wrist(-20) rotate-wrist(+20)",
        ),
        (
            ObjectKind::Beam,
            38,
            "pitch-wrist(-20) close-gripper touch-object(0) rotate-wrist(+20)",
        ),
        (
            ObjectKind::Beam,
            49,
            "rotate-wrist(+20) touch-object(0) pitch-wrist(+20) pitch-wrist(-20) close-gripper",
        ),
        (
            ObjectKind::HFrame,
            3,
            "open-gripper lift-arm(+20) touch-object(0) touch-object(0) pitch-wrist(-20) lower-arm(0)",
        ),
    ];
    for (object, seed, sequence) in cases {
        assert_let_go(object, (seed, None), sequence, false);
    }
}

/// A move the press bound stops rests where the hand pressed within the
/// bound, so the moves after it are not stopped by a press left behind: on
/// the pi-frame, a pitch-wrist after a touch drives a fingertip into the
/// table and is stopped; the rotate-arm after it then drags the frame.
#[test]
fn a_move_stopped_by_the_press_bound_rests_within_it() {
    let mut world = World::new(WorldConfig::new(ObjectKind::PiFrame).seed(1002)).expect("world");
    world.step_action(0).expect("h0");
    let mut results = parse_sequence("touch-object(-10) pitch-wrist(+20)")
        .expect("sequence")
        .into_iter()
        .map(|b| world.step(b).expect("step"));
    assert_eq!(results.next().map(|r| r.outcome), Some(Outcome::Touched));
    assert_eq!(results.next().map(|r| r.outcome), Some(Outcome::Blocked));
    let t = world.touch();
    let hardest = t
        .sensors
        .iter()
        .chain(&t.tips)
        .chain([&t.edges])
        .fold(0.0f32, |a, &b| a.max(b));
    assert!(
        hardest <= affordance_world::scene::PRESS_BOUND,
        "rests pressing {hardest} N"
    );
    let turn = world
        .step(parse_sequence("rotate-arm(+20)").expect("sequence")[0])
        .expect("step");
    assert_eq!(turn.outcome, Outcome::Completed);
}
