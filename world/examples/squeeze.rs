//! The gripper's squeeze law against objects of other masses: a bar of the
//! stick's shape at densities that make it 0.05 to 2 kg, grasped at its
//! middle, lifted 20 cm, turned by the arm and the wrist (±20° each), then
//! held for 2,000 steps. For each mass it prints the squeeze after the
//! grasp (the mean of the inner faces' forces, N), its range over the hold,
//! the rise, the worst hand-frame spread over the turns (cm) and the slip
//! over the hold (cm): the law should hold 26 N whatever the mass.
//!
//! `cargo run --release -p affordance-world --example squeeze`

use affordance_world::robot::{LEFT_INNER, RIGHT_INNER};
use affordance_world::{World, WorldConfig, hand_frame_spread, parse_objects, parse_sequence};

const MASSES: [f32; 7] = [0.05, 0.1, 0.25, 0.5, 0.75, 1.0, 2.0];
const HOLD_STEPS: u32 = 2000;

fn squeeze(w: &World) -> f32 {
    let s = w.touch().sensors;
    0.5 * (s[LEFT_INNER] + s[RIGHT_INNER])
}

fn main() {
    println!(
        "{:>7} {:>10} {:>8} {:>13} {:>7} {:>11} {:>9}",
        "kg", "outcome", "squeeze", "hold min-max", "rise", "spread cm", "slip cm"
    );
    for (i, mass) in MASSES.into_iter().enumerate() {
        let density = mass / (0.30 * 0.025 * 0.025);
        let text = format!(
            "[[object]]\nname = \"bar-{i}\"\ncolor = [0.5, 0.5, 0.5]\ndensity = {density}\n\
             [[object.box]]\nsize = [30, 2.5, 2.5]\nat = [0, 0]\n"
        );
        let kind = parse_objects(&text, "squeeze", &[]).expect("a valid bar")[0];
        let mut w = World::new(WorldConfig::new(kind).seed(3)).expect("a world");
        let mut outcome = "";
        let mut rise = 0.0;
        for b in parse_sequence("h0 touch-object(0) close-gripper lift-arm(+20)").unwrap() {
            let r = w.step(b).unwrap();
            outcome = r.outcome.name();
            rise += r.object_rise();
        }
        let after_grasp = squeeze(&w);
        let turns = "rotate-arm(+20) rotate-wrist(+20) pitch-wrist(-20) rotate-arm(-20) rotate-wrist(-20) pitch-wrist(+20)";
        let spread = parse_sequence(turns)
            .unwrap()
            .into_iter()
            .map(|b| hand_frame_spread(&w.step(b).unwrap().trajectory, kind))
            .fold(0.0, f32::max);
        let from_grip = |w: &World| {
            let t = w.truth();
            [0, 1, 2].map(|k| t.object_position[k] - t.grip_point[k])
        };
        let before = from_grip(&w);
        let (mut lo, mut hi) = (f32::MAX, 0.0f32);
        for _ in 0..HOLD_STEPS {
            w.advance(1);
            lo = lo.min(squeeze(&w));
            hi = hi.max(squeeze(&w));
        }
        let after = from_grip(&w);
        let slip = (0..3)
            .map(|k| (after[k] - before[k]).powi(2))
            .sum::<f32>()
            .sqrt();
        println!(
            "{mass:>7.2} {outcome:>10} {after_grasp:>8.1} {:>13} {rise:>7.3} {:>11.2} {:>9.2}",
            format!("{lo:.1}-{hi:.1}"),
            spread * 100.0,
            slip * 100.0
        );
    }
}
