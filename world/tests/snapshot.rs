//! A world's state (docs/protocol.md): a world restored from it goes on bit for
//! bit as the one it was taken of — for every object, through a touch's
//! rest, a grasp and a hook — whatever world it is restored into; a state
//! of another object, truncated, corrupt or of another format is refused and
//! changes nothing.

use affordance_world::{
    Behavior, ObjectKind, Observation, StateError, TrueState, World, WorldConfig, parse_sequence,
};

fn seq(text: &str) -> Vec<Behavior> {
    parse_sequence(text).expect("sequence")
}

/// Runs `behaviors`; each one's observation and true state after it.
fn go_on(world: &mut World, behaviors: &[Behavior]) -> Vec<(Vec<f32>, TrueState, f64)> {
    behaviors
        .iter()
        .map(|&b| {
            world.step(b).expect("step");
            let o: Observation = world.observe();
            (o.flat(), world.truth(), world.sim_time())
        })
        .collect()
}

fn bits(runs: &[(Vec<f32>, TrueState, f64)]) -> Vec<(Vec<u32>, String, u64)> {
    runs.iter()
        .map(|(o, t, s)| {
            (
                o.iter().map(|v| v.to_bits()).collect(),
                format!("{t:?}"),
                s.to_bits(),
            )
        })
        .collect()
}

#[test]
fn a_restored_world_goes_on_bit_for_bit_for_every_object() {
    // Taken at a touch's rest, holding a grasp, and after an opening hook.
    let cases = [
        (
            "a rest",
            "rotate-arm(+20) reset-robot touch-object(0)",
            "close-gripper lift-arm(+20) rotate-arm(-20)",
        ),
        (
            "a grasp",
            "touch-object(+10) close-gripper",
            "lift-arm(+20) rotate-arm(+20) open-gripper",
        ),
        (
            "a hook",
            "touch-object(0) open-gripper",
            "rotate-arm(-20) pitch-wrist(+20) reset-robot",
        ),
    ];
    for kind in ObjectKind::ALL {
        for (name, before, after) in cases {
            let mut taken = World::new(WorldConfig::new(kind).seed(11).sample_every(10)).unwrap();
            go_on(&mut taken, &seq("rotate-wrist(+20) reset-robot"));
            // A second placement, drawn from the world's own stream.
            taken.reset(None, None, None).unwrap();
            go_on(&mut taken, &seq(before));
            let state = taken.snapshot().unwrap();

            // Restored into a world with another past, seed and placement.
            let mut restored =
                World::new(WorldConfig::new(kind).seed(99).sample_every(10)).unwrap();
            go_on(&mut restored, &seq("touch-object(-10) close-gripper"));
            restored.restore(&state).unwrap();
            assert_eq!(
                restored.snapshot().unwrap(),
                state,
                "{} {name}",
                kind.name()
            );
            assert_eq!(restored.sim_time().to_bits(), taken.sim_time().to_bits());

            let expected = bits(&go_on(&mut taken, &seq(after)));
            let got = bits(&go_on(&mut restored, &seq(after)));
            assert_eq!(got, expected, "{} after {name}", kind.name());
            // And the placements after: the random stream goes on alike.
            taken.reset(None, None, None).unwrap();
            restored.reset(None, None, None).unwrap();
            assert_eq!(
                restored.observe().flat(),
                taken.observe().flat(),
                "{} after {name}: the next placement",
                kind.name()
            );
        }
    }
}

#[test]
fn bad_states_are_refused_and_change_nothing() {
    let mut source =
        World::new(WorldConfig::new(ObjectKind::Stick).seed(5).sample_every(10)).unwrap();
    go_on(&mut source, &seq("touch-object(0) close-gripper"));
    let state = source.snapshot().unwrap();
    let mut world =
        World::new(WorldConfig::new(ObjectKind::Stick).seed(6).sample_every(10)).unwrap();
    go_on(&mut world, &seq("rotate-arm(+20)"));
    let before = world.snapshot().unwrap();

    let mut corrupt = state.clone();
    let i = corrupt.len() / 2;
    corrupt[i] ^= 0x01;
    let mut other_format = state.clone();
    other_format[0] = b'B';
    let text = String::from_utf8(state.clone()).unwrap();
    let extra = text.replacen("now ", "b 1 20.0\nnow ", 1);
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("empty", Vec::new()),
        ("truncated", state[..state.len() - 5].to_vec()),
        ("cut in half", state[..state.len() / 2].to_vec()),
        ("corrupt", corrupt),
        ("another format", other_format),
        ("not text", vec![0xff; 64]),
        // A behavior slipped in without the checksum knowing.
        ("edited", extra.into_bytes()),
        (
            "too large",
            vec![b'x'; affordance_world::MAX_STATE_BYTES + 1],
        ),
    ];
    for (name, bad) in cases {
        match world.restore(&bad) {
            Err(StateError::Invalid(_)) => {}
            other => panic!("{name}: {other:?}"),
        }
        assert_eq!(
            world.snapshot().unwrap(),
            before,
            "{name} changed the world"
        );
    }

    let mut mallet = World::new(
        WorldConfig::new(ObjectKind::Mallet)
            .seed(5)
            .sample_every(10),
    )
    .unwrap();
    let mallet_before = mallet.snapshot().unwrap();
    match mallet.restore(&state) {
        Err(StateError::OtherObject { state, world }) => {
            assert_eq!((state.as_str(), world.as_str()), ("stick", "mallet"));
        }
        other => panic!("another object: {other:?}"),
    }
    assert_eq!(mallet.snapshot().unwrap(), mallet_before);
}
