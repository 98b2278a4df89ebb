//! A world state's size and the time to take and restore it, per object,
//! after 10 and after 100 random behaviors since the last reset (the
//! restore replays them). Prints figures; asserts only that each restore
//! comes back to the world it was taken of.
//!
//!     cargo run --release -p affordance-world --example snapshot

use std::time::Instant;

use affordance_world::{ACTIONS, ObjectKind, World, WorldConfig};
use rand::{Rng, SeedableRng};

fn main() {
    println!(
        "| object | behaviors since reset | state bytes | snapshot ms | restore ms | the behaviors took, ms |"
    );
    println!("|---|---|---|---|---|---|");
    for kind in ObjectKind::ALL {
        for n in [10, 100] {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
            let mut world =
                World::new(WorldConfig::new(kind).seed(3).sample_every(10)).expect("world");
            let t = Instant::now();
            for _ in 0..n {
                let a = rng.random_range(1..ACTIONS.len());
                if world.step(ACTIONS[a]).is_err() {
                    break;
                }
            }
            let ran = t.elapsed();
            let t = Instant::now();
            let state = world.snapshot().expect("snapshot");
            let took = t.elapsed();
            let mut other =
                World::new(WorldConfig::new(kind).seed(99).sample_every(10)).expect("world");
            let t = Instant::now();
            other.restore(&state).expect("restore");
            let restored = t.elapsed();
            assert_eq!(other.snapshot().expect("snapshot"), state);
            println!(
                "| {} | {n} | {} | {:.3} | {:.1} | {:.1} |",
                kind.name(),
                state.len(),
                took.as_secs_f64() * 1e3,
                restored.as_secs_f64() * 1e3,
                ran.as_secs_f64() * 1e3
            );
        }
    }
}
