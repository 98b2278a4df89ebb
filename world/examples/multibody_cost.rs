//! What the fingers cost in the arm's multibody: physics steps per second of
//! the arm alone at its start pose (table, floor, no object), with the two
//! finger links in the multibody as the world builds them, and with them
//! taken out (not a working robot: only the cost of the five arm links), at
//! one and two solver iterations.
//!
//! `cargo run --release -p affordance-world --example multibody_cost`

use std::time::Instant;

use affordance_world::{robot, scene};
use rapier3d::prelude::*;

fn steps_per_second(without_fingers: bool, iterations: usize) -> f64 {
    let (mut s, arm) = scene::build_robot_scene(&robot::start_pose(), 0.02);
    if without_fingers {
        for f in arm.fingers {
            s.bodies.remove(
                f,
                &mut s.islands,
                &mut s.colliders,
                &mut s.impulse_joints,
                &mut s.multibody_joints,
                &mut s.soft_bodies,
                true,
            );
        }
    }
    let params = IntegrationParameters {
        num_solver_iterations: iterations,
        ..scene::integration_parameters()
    };
    let mut pipeline = PhysicsPipeline::new();
    for _ in 0..200 {
        s.step(&mut pipeline, &params);
    }
    let mut rates: Vec<f64> = (0..5)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..2000 {
                s.step(&mut pipeline, &params);
            }
            2000.0 / t.elapsed().as_secs_f64()
        })
        .collect();
    rates.sort_by(f64::total_cmp);
    rates[2]
}

fn main() {
    for iterations in [2, 1] {
        for without in [false, true] {
            let links = if without {
                "5 links (no fingers)"
            } else {
                "7 links"
            };
            println!(
                "{iterations} iteration(s), multibody of {links}: {:.0} steps/s",
                steps_per_second(without, iterations)
            );
        }
    }
}
