//! Runs random walks of the 13 exploratory actions, each followed by h0,
//! and counts how h0 ended and whether it let go: the object free of the
//! hand and back on the table at the end; and the largest press on the
//! hand while the arm moved (against the press bound), with how many
//! behaviors the bound stopped.
//!
//! `cargo run --release -p affordance-world --example h0_probe -- 200`

use affordance_world::scene::PRESS_BOUND;
use affordance_world::{ObjectKind, Outcome, World, WorldConfig};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn main() {
    let walks: u32 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(100);
    println!(
        "{:<9} {:>6} {:>9} {:>7} {:>9} {:>7} {:>8} {:>9} {:>8}",
        "object",
        "walks",
        "completed",
        "blocked",
        "timed-out",
        "held",
        "h0 s",
        "press N",
        "stopped"
    );
    for object in ObjectKind::ALL {
        let mut rng = ChaCha8Rng::seed_from_u64(object.builtin_index().unwrap_or(0) as u64);
        let (mut completed, mut blocked, mut timed_out, mut held) = (0, 0, 0, 0);
        let mut h0_time = 0.0;
        // The largest press on the hand while the arm moved, over every
        // behavior of the walks, and how many behaviors the press bound
        // stopped.
        let (mut press, mut stopped) = (0.0f32, 0);
        let mut worst = String::new();
        let mut failures = Vec::new();
        for walk in 0..walks {
            let mut world =
                World::new(WorldConfig::new(object).seed(u64::from(walk))).expect("world");
            world.step_action(0).expect("h0");
            let len = rng.random_range(1..=6);
            let actions: Vec<u32> = (0..len).map(|_| rng.random_range(1..14)).collect();
            let mut results = Vec::new();
            for &a in &actions {
                results.push(world.step_action(a).expect("step"));
            }
            let r = world.step_action(0).expect("h0");
            for b in results.iter().chain([&r]) {
                if b.peak_press > press {
                    worst = format!(
                        "{walk}: {actions:?}, {} pressed {:.1} N ({})",
                        b.behavior,
                        b.peak_press,
                        b.outcome.name()
                    );
                }
                press = press.max(b.peak_press);
                if b.outcome == Outcome::Blocked && b.peak_press > PRESS_BOUND {
                    stopped += 1;
                }
            }
            h0_time += f64::from(r.steps) * 0.005;
            let t = r.last().truth;
            let on_hand = t
                .touch
                .sensors
                .iter()
                .chain(&t.touch.tips)
                .any(|&f| f > 0.3)
                || t.touch.edges > 0.3;
            if on_hand || t.object_position[2] > 0.1 {
                held += 1;
            }
            match r.outcome {
                Outcome::Completed => completed += 1,
                Outcome::Blocked => blocked += 1,
                Outcome::TimedOut => timed_out += 1,
                Outcome::Touched => {}
            }
            if r.outcome != Outcome::Completed && failures.len() < 3 {
                failures.push(format!("{walk}: {actions:?} -> {:?}", r.outcome));
            }
        }
        println!(
            "{:<9} {:>6} {:>9} {:>7} {:>9} {:>7} {:>8.2} {:>9.1} {:>8}",
            object.name(),
            walks,
            completed,
            blocked,
            timed_out,
            held,
            h0_time / f64::from(walks),
            press,
            stopped
        );
        for f in failures {
            println!("    {f}");
        }
        if press > PRESS_BOUND {
            println!("    the largest press: {worst}");
        }
    }
}
