//! The beam's findings under the sensitivity sweep, from learning runs:
//! for each of `Constants::sweep()`'s settings (the published constants,
//! touch forces of 10, 15 and 20 N, each friction coefficient at either end
//! of its published range), 10 runs of the babbler on the beam (30
//! simulated minutes, the paper's rule, 5 re-tests, seeds 2026..2035 for
//! the world and the walk alike), each on a world in this process under
//! that setting. Per setting: in how many runs the beam has a sliding entry
//! and in how many none lifts it after close-gripper, each k/10 with its
//! Wilson 95 % interval, and the mean number of entries.
//!
//! `cargo run --release -p babbler --example sensitivity_learning`

use affordance_world::world::Constants;
use affordance_world::{ObjectKind, World, WorldConfig};
use babbler::findings::{self, with_interval};
use babbler::learner::{DEFAULT_EXCURSION, Learner, LearnerConfig};
use babbler::local::WorldEnv;
use babbler::perception::{Layout, Perception};
use babbler::table::Table;

const RUNS: u64 = 10;
const SEED: u64 = 2026;

/// One run: whether each beam finding holds, and the entries.
fn run(c: Constants, p: &Perception, frames: &[String], r: u64) -> (Vec<bool>, usize) {
    let seed = SEED + r;
    let mut world = World::new(WorldConfig::new(ObjectKind::Beam).seed(seed)).expect("world");
    world.set_constants(c);
    // Placed and settled again, under these constants.
    world.reset(Some(seed), None, None).expect("reset");
    let mut env = WorldEnv { world };
    let config = LearnerConfig {
        seed,
        budget: 1800.0,
        max_len: 4,
        retests: 5,
        excursion: DEFAULT_EXCURSION,
        strategy: Default::default(),
        parameters: Default::default(),
    };
    let mut learner = Learner::new(config, p, Default::default());
    let mut table = Table::new(frames.to_vec());
    learner
        .learn(&mut env, &mut table, &mut |_, _, _| {})
        .expect("learn");
    learner.retest(&mut env, &mut table).expect("retest");
    let found: Vec<_> = table
        .reliable()
        .map(|e| (e.sequence.clone(), e.found_at))
        .collect();
    let holds = findings::of_entries("beam", &found)
        .into_iter()
        .map(|f| f.holds)
        .collect();
    (holds, found.len())
}

fn main() {
    let spec = sim_server::service::spec();
    let layout = Layout::from_spec(&spec).expect("the server's layout");
    let frames: Vec<String> = layout.frames.iter().map(|(n, _)| n.clone()).collect();
    let p = Perception::new(layout);
    let names: Vec<String> = findings::of_entries("beam", &[])
        .into_iter()
        .map(|f| f.finding)
        .collect();
    let settings = Constants::sweep();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    // Every (setting, run), spread over the cores.
    let jobs: Vec<(usize, u64)> = (0..settings.len())
        .flat_map(|s| (0..RUNS).map(move |r| (s, r)))
        .collect();
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(&(s, r)) = jobs.get(i) else { break };
                    let out = run(settings[s].1, &p, &frames, r);
                    results.lock().expect("results").push((s, out));
                }
            });
        }
    });
    let results = results.into_inner().expect("results");
    println!("setting | {} | entries (mean)", names.join(" | "));
    for (s, (name, _)) in settings.iter().enumerate() {
        let runs: Vec<_> = results
            .iter()
            .filter(|(i, _)| *i == s)
            .map(|(_, o)| o)
            .collect();
        let n = runs.len();
        let cells: Vec<String> = (0..names.len())
            .map(|f| with_interval(runs.iter().filter(|(h, _)| h[f]).count(), n))
            .collect();
        let entries = runs.iter().map(|(_, e)| *e).sum::<usize>() as f64 / n as f64;
        println!("{name} | {} | {entries:.1}", cells.join(" | "));
    }
}
