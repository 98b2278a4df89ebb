//! Physics steps per second of the world (idle, holding the stick, holding
//! the dumbbell, and through the behaviors of [`HOLDING_CYCLE`] with the
//! stick, as `sim-server`'s load example drives them through the API) and
//! the worst hand-frame spread of the held stick over the wrist and arm
//! behaviors, as `key: value` lines that `bench/side_by_side.sh` reads next
//! to MuJoCo's figures; and, as the floor under all of them, rapier's own
//! steps/s with the world's solver settings on the table with the stick
//! resting on it and nothing else (no arm, no world code: the cost of one
//! resting contact pair in this engine).
//!
//! `cargo run --release -p affordance-world --example steps`

use std::time::Instant;

use affordance_world::materials::MaterialHooks;
use affordance_world::{
    HOLDING_CYCLE, ObjectKind, World, WorldConfig, hand_frame_spread, parse_sequence, scene,
};
use rapier3d::prelude::{PhysicsPipeline, Pose, Rotation, Vector};

/// Steps in one timed loop, and timed loops per figure (the median is printed).
const STEPS: u32 = 2000;
const REPEATS: usize = 7;

fn holding(object: ObjectKind) -> World {
    let mut w = World::new(WorldConfig::new(object).seed(3)).expect("a valid world");
    for b in parse_sequence("h0 touch-object(0) close-gripper lift-arm(+20)").expect("valid") {
        w.step(b).expect("the grasp runs");
    }
    w
}

/// Median steps/s of `World::advance(1)` in a tight loop.
fn steps_per_second(w: &mut World) -> f64 {
    w.advance(200);
    let mut rates: Vec<f64> = (0..REPEATS)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..STEPS {
                w.advance(1);
            }
            f64::from(STEPS) / t.elapsed().as_secs_f64()
        })
        .collect();
    rates.sort_by(f64::total_cmp);
    rates[REPEATS / 2]
}

/// Median physics steps/s of the behaviors of [`HOLDING_CYCLE`] with the
/// stick, each loop a reset to the load example's seed (1) and the cycle,
/// the steps counted as the load example counts them (the behaviors' own,
/// not the reset's settling), the time of the whole loop.
fn cycle_steps_per_second() -> f64 {
    let mut w = World::new(WorldConfig::new(ObjectKind::Stick).seed(1)).expect("a valid world");
    let mut rates: Vec<f64> = (0..=REPEATS)
        .map(|_| {
            let t = Instant::now();
            w.reset(Some(1), None, None).expect("a valid reset");
            let steps: u32 = HOLDING_CYCLE
                .iter()
                .map(|&a| w.step_action(a).expect("the cycle runs").steps)
                .sum();
            f64::from(steps) / t.elapsed().as_secs_f64()
        })
        .skip(1)
        .collect();
    rates.sort_by(f64::total_cmp);
    rates[REPEATS / 2]
}

/// Median steps/s of bare rapier: the table and the floor, the stick
/// resting on the table, the world's solver settings.
fn rapier_floor_steps_per_second() -> f64 {
    let (mut sets, _) = scene::build_table_scene();
    let kind = ObjectKind::Stick;
    let bottom = kind
        .boxes()
        .iter()
        .map(|b| b.centre[2] - b.size[2] / 2.0)
        .fold(f32::INFINITY, f32::min);
    let pose = Pose::from_parts(Vector::new(0.4, 0.0, -bottom), Rotation::IDENTITY);
    scene::add_object(&mut sets, kind, pose);
    let params = scene::integration_parameters();
    let mut pipeline = PhysicsPipeline::new();
    let hooks = MaterialHooks::default();
    for _ in 0..200 {
        sets.step(&mut pipeline, &params, &hooks);
    }
    let mut rates: Vec<f64> = (0..REPEATS)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..STEPS {
                sets.step(&mut pipeline, &params, &hooks);
            }
            f64::from(STEPS) / t.elapsed().as_secs_f64()
        })
        .collect();
    rates.sort_by(f64::total_cmp);
    rates[REPEATS / 2]
}

/// The object's centre minus the grip point (m, world frame).
fn from_grip(w: &World) -> [f32; 3] {
    let t = w.truth();
    std::array::from_fn(|i| t.object_position[i] - t.grip_point[i])
}

fn norm(v: [f32; 3]) -> f32 {
    v.iter().map(|x| x * x).sum::<f32>().sqrt()
}

/// The worst hand-frame spread (cm) of the held object over rotate-arm,
/// rotate-wrist and pitch-wrist, ±20° each, as the criterion bench measures
/// it, and whether the object is still between the fingers at the end: its
/// centre within 4 cm of where it was, relative to the grip point, after
/// the grasp (the dumbbell's centre is ~5 cm above the fingertips when held,
/// the stick's ~2).
fn grasp_spread(object: ObjectKind) -> (f32, bool) {
    let mut w = holding(object);
    let grasped = from_grip(&w);
    let shake = "rotate-arm(+20) rotate-wrist(+20) pitch-wrist(-20) rotate-arm(-20) rotate-wrist(-20) pitch-wrist(+20)";
    let worst = parse_sequence(shake)
        .expect("valid")
        .into_iter()
        .map(|b| hand_frame_spread(&w.step(b).expect("runs").trajectory, object))
        .fold(0.0, f32::max);
    let now = from_grip(&w);
    (
        worst * 100.0,
        norm(std::array::from_fn(|i| now[i] - grasped[i])) < 0.04,
    )
}

fn yes(b: bool) -> &'static str {
    if b { "yes" } else { "no" }
}

fn main() {
    let mut idle = World::new(WorldConfig::new(ObjectKind::Stick).seed(3)).expect("a valid world");
    let idle = steps_per_second(&mut idle);
    let mut held_stick = holding(ObjectKind::Stick);
    let before = from_grip(&held_stick);
    let stick = steps_per_second(&mut held_stick);
    let after = from_grip(&held_stick);
    let slip = norm(std::array::from_fn(|i| after[i] - before[i]));
    let dumbbell = steps_per_second(&mut holding(ObjectKind::Dumbbell));
    let cycle = cycle_steps_per_second();
    let floor = rapier_floor_steps_per_second();
    println!("engine: {}", scene::ENGINE);
    println!(
        "settings: {} solver iteration{}, {} stabilization, dt {}",
        scene::SOLVER_ITERATIONS,
        if scene::SOLVER_ITERATIONS == 1 {
            ""
        } else {
            "s"
        },
        scene::STABILIZATION_ITERATIONS,
        scene::DT
    );
    println!("steps_per_s_idle: {idle:.0}");
    println!("steps_per_s_grasping: {stick:.0}");
    println!(
        "hold_slip_cm: {:.2} over {} steps",
        slip * 100.0,
        200 + STEPS as usize * REPEATS
    );
    println!("hold_held: {}", yes(norm(after) < 0.04));
    println!("steps_per_s_grasping_dumbbell: {dumbbell:.0}");
    println!("steps_per_s_cycle: {cycle:.0}");
    println!("steps_per_s_rapier_floor: {floor:.0}");
    let (spread, held) = grasp_spread(ObjectKind::Stick);
    println!("grasp_spread_cm: {spread:.2}");
    println!("grasp_held: {}", yes(held));
    let (spread, held) = grasp_spread(ObjectKind::Dumbbell);
    println!("grasp_spread_cm_dumbbell: {spread:.2}");
    println!("grasp_held_dumbbell: {}", yes(held));
}
