//! Runs reset-robot and then a behavior sequence on one object, and prints
//! what each behavior did: what ended it, how long it took, where the object
//! went, the tactile forces, and the spread of the object's corners in the
//! hand frame (the invariant I1, from the simulator's own poses).
//!
//! `cargo run --release -p affordance-world --example sequence -- dumbbell 7 "touch-object(0) close-gripper lift-arm(+20)"`
//! (a fourth argument, an objects file, offers its objects too).

use std::process::ExitCode;

use affordance_world::{
    ACTIONS, ObjectKind, World, WorldConfig, hand_frame_spread, parse_sequence,
};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (object, seed, sequence, files) = match args.as_slice() {
        [o, s, q] => (o, s, q, &[][..]),
        [o, s, q, f] => (o, s, q, std::slice::from_ref(f)),
        _ => {
            eprintln!("usage: sequence <object> <seed> \"<sequence>\" [objects.toml]");
            return ExitCode::from(2);
        }
    };
    let catalogue = match affordance_world::load_objects_files(files) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let object: ObjectKind = match catalogue.find(object) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let Ok(seed) = seed.parse::<u64>() else {
        eprintln!("error: seed {seed:?} is not a whole number");
        return ExitCode::from(2);
    };
    let sequence = match parse_sequence(sequence) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let mut world = World::new(WorldConfig::new(object).seed(seed)).expect("a valid world");
    println!(
        "{:<20} {:<9} {:>5}  {:>22}  {:>34}  {:>9}",
        "behavior", "outcome", "steps", "object (m)", "touch: li lo ri ro palm (N)", "I1 hand"
    );
    for b in std::iter::once(ACTIONS[0]).chain(sequence) {
        let r = match world.step(b) {
            Ok(r) => r,
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(1);
            }
        };
        let t = r.last().truth;
        let p = t.object_position;
        let s = t.touch.sensors;
        println!(
            "{:<20} {:<9} {:>5}  ({:>6.3}, {:>6.3}, {:>5.3})  {:>6.1} {:>5.1} {:>5.1} {:>5.1} {:>5.1}  {:>6.2} cm{}",
            b.to_string(),
            format!("{:?}", r.outcome),
            r.steps,
            p[0],
            p[1],
            p[2],
            s[0],
            s[1],
            s[2],
            s[3],
            s[4],
            hand_frame_spread(&r.trajectory, object) * 100.0,
            if r.object_out_of_reach {
                "  (out of reach)"
            } else {
                ""
            }
        );
    }
    ExitCode::SUCCESS
}
