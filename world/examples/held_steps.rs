//! Sets a world up (idle at the start pose, or holding an object after h0,
//! touch-object(0), close-gripper and lift-arm(+20)), then runs a given
//! number of physics steps more, and prints how far above where it rested
//! the object ended (exit 1 if a held object is not 10 cm up). Run
//! under an instruction counter twice, with 0 steps and with N, the
//! difference over N is what one step costs, free of the machine's noise:
//! `bench/instructions.sh` does that.
//!
//! `cargo run --release -p affordance-world --example held_steps -- stick 4000`
//! (`idle` instead of an object: the arm alone at its start pose, the stick
//! on the table.)

use std::process::ExitCode;

use affordance_world::{ObjectKind, World, WorldConfig, parse_sequence};

const USAGE: &str = "usage: held_steps <idle|OBJECT> <STEPS> (STEPS from 0 to 10000000)";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [case, steps] = args.as_slice() else {
        eprintln!("{USAGE}");
        return ExitCode::from(2);
    };
    let Some(steps) = steps.parse::<u32>().ok().filter(|&n| n <= 10_000_000) else {
        eprintln!("{steps:?} is not a step count\n{USAGE}");
        return ExitCode::from(2);
    };
    let (object, hold) = if case == "idle" {
        (ObjectKind::Stick, false)
    } else {
        match case.parse::<ObjectKind>() {
            Ok(o) => (o, true),
            Err(e) => {
                eprintln!("{e}\n{USAGE}");
                return ExitCode::from(2);
            }
        }
    };
    let mut w = World::new(WorldConfig::new(object).seed(3)).expect("a valid world");
    let rest = w.truth().object_position[2];
    if hold {
        let grasp =
            parse_sequence("h0 touch-object(0) close-gripper lift-arm(+20)").expect("valid");
        for b in grasp {
            w.step(b).expect("the grasp runs");
        }
    }
    w.advance(steps);
    let t = w.truth();
    let rise = t.object_position[2] - rest;
    println!(
        "{case}: {steps} steps; the object {:.1} cm above where it rested",
        rise * 100.0
    );
    // A holding case that dropped its object measured something else.
    if hold && rise < 0.1 {
        eprintln!("{case}: the object is not held at the end");
        return ExitCode::FAILURE;
    }
    ExitCode::SUCCESS
}
