//! Runs a behavior sequence on one object and prints what happened at every
//! behavior: outcome, steps, object height, grip point, tactile forces and
//! the spread of the object's corners in the hand frame.
//!
//! `cargo run --release -p sim-server --example probe -- stick 7 "b3(0) b7 b4(+20)"`

use sim_server::{ObjectKind, World, parse_sequence};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let object: ObjectKind = args
        .get(1)
        .map(|s| s.as_str())
        .unwrap_or("stick")
        .parse()
        .unwrap();
    let seed: u64 = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(7);
    let seq = parse_sequence(
        args.get(3)
            .map(|s| s.as_str())
            .unwrap_or("b3(0) b7 b4(+20)"),
    )
    .unwrap();
    if let Ok(last) = std::env::var("SEARCH") {
        search(object, seed, last.parse().unwrap());
        return;
    }
    let mut world = World::new(object, seed, 0, None).unwrap();
    let t = world.truth();
    println!(
        "start object {:?} rot {:?} grip {:?}",
        t.object_position, t.object_rotation, t.grip_point
    );
    for b in std::iter::once(sim_server::ACTIONS[0]).chain(seq) {
        let r = world.step(b).unwrap();
        let last = r.last().truth;
        let spread = hand_spread(&r);
        if std::env::var("TRACE").is_ok() {
            for s in &r.trajectory {
                let t = s.truth;
                println!(
                    "    t {:.3} obj ({:.3},{:.3},{:.3}) rot {:.3?} fingers {:.4?} touch {:.1?} tips {:.1?}",
                    s.observation.sim_time,
                    t.object_position[0],
                    t.object_position[1],
                    t.object_position[2],
                    t.object_rotation,
                    t.fingers,
                    t.touch.sensors,
                    t.touch.tips
                );
            }
        }
        println!("  axes (y_h . u, x_h . z) = {:?}", axes(&r.last().truth));
        println!(
            "{:<20} {:?} steps {:4} obj z {:.3} pos ({:.3},{:.3}) grip ({:.3},{:.3},{:.3}) fingers {:.4?} touch {:.1?} tips {:.1?} edges {:.1} I1hand {:.2} cm",
            b.to_string(),
            r.outcome,
            r.steps,
            last.object_position[2],
            last.object_position[0],
            last.object_position[1],
            last.grip_point[0],
            last.grip_point[1],
            last.grip_point[2],
            last.fingers,
            last.touch.sensors,
            last.touch.tips,
            last.touch.edges,
            spread * 100.0
        );
    }
}

/// Mean over corners of the RMS distance from their mean position, in the hand frame.
fn hand_spread(r: &sim_server::StepResult) -> f32 {
    use rapier3d::prelude::*;
    let kind = r.last().observation.corner_count;
    let mut per_sample: Vec<Vec<Vector>> = Vec::new();
    for s in &r.trajectory {
        let t = s.truth;
        let hand = Pose::from_parts(
            Vector::from(t.hand_position),
            Rotation::from_array(t.hand_rotation),
        );
        let obj = Pose::from_parts(
            Vector::from(t.object_position),
            Rotation::from_array(t.object_rotation),
        );
        let _ = kind;
        let corners: Vec<Vector> = s
            .observation
            .used_corners()
            .iter()
            .map(|c| {
                hand.inverse_transform_point(Vector::from(
                    sim_server::observation::camera_to_world(*c),
                ))
            })
            .collect();
        let _ = obj;
        per_sample.push(corners);
    }
    let n = per_sample.len() as f32;
    let c = per_sample[0].len();
    let mut total = 0.0;
    for i in 0..c {
        let mean = per_sample
            .iter()
            .map(|s| s[i])
            .fold(Vector::ZERO, |a, b| a + b)
            / n;
        let var = per_sample
            .iter()
            .map(|s| (s[i] - mean).length_squared())
            .sum::<f32>()
            / n;
        total += var.sqrt();
    }
    total / c as f32
}

#[allow(dead_code)]
fn axes(t: &sim_server::TrueState) -> (f32, f32) {
    use rapier3d::prelude::*;
    let hand = Rotation::from_array(t.hand_rotation);
    let obj = Rotation::from_array(t.object_rotation);
    let u = obj * Vector::X;
    ((hand * Vector::Y).dot(u), (hand * Vector::X).dot(Vector::Z))
}

/// Tries every sequence `a b last` of discrete actions 1..=13 ending in
/// `last`, and prints those whose last behavior moved the object while its
/// corners stayed within 2 cm in the hand frame.
#[allow(dead_code)]
pub fn search(object: ObjectKind, seed: u64, last: u32) {
    for a in 1..=13u32 {
        for b in 1..=13u32 {
            let mut world = World::new(object, seed, 0, None).unwrap();
            world.step_action(0).unwrap();
            world.step_action(a).unwrap();
            world.step_action(b).unwrap();
            let r = world.step_action(last).unwrap();
            let first = &r.trajectory[0].truth.object_position;
            let end = &r.last().truth.object_position;
            let moved = ((end[0] - first[0]).powi(2) + (end[1] - first[1]).powi(2)).sqrt();
            let spread = hand_spread(&r);
            if moved > 0.01 {
                println!(
                    "{} {} {}: moved {:.1} cm, I1 hand {:.2} cm",
                    sim_server::ACTIONS[a as usize],
                    sim_server::ACTIONS[b as usize],
                    sim_server::ACTIONS[last as usize],
                    moved * 100.0,
                    spread * 100.0
                );
            }
        }
    }
}
