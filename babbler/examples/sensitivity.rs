//! How the paper's nine printed rows and the beam's slide depend on the
//! constants fixed beforehand: each row replayed from h0 over the physics
//! tests' eight starts (seeds 1–4, the band's four corners) under the
//! published constants, at touch forces of 5, 10, 15 and 20 N, and at each
//! end of every friction coefficient's published range (the others at
//! their published values). Per setting: in how many starts each row binds,
//! and for the beam's two rows how far rotate-arm slid the beam and turned
//! it. Also, as a drag that does not turn the beam, lower-arm(0) pressed
//! onto it from the start posture and rotate-arm(±20), over 12 seeds:
//! whether it slides, turns, and binds.
//!
//! `cargo run --release -p babbler --example sensitivity`

use affordance_world::world::Constants;
use affordance_world::{ObjectKind, Placement, StepResult, World, WorldConfig, parse_sequence};
use babbler::findings::PAPER_ROWS;
use babbler::perception::{Layout, Perception};

fn starts() -> Vec<(u64, Option<Placement>)> {
    let mut all: Vec<_> = (1..=4).map(|s| (s, None)).collect();
    all.extend(Placement::band_corners().into_iter().map(|p| (0, Some(p))));
    all
}

fn run(
    c: Constants,
    object: ObjectKind,
    start: (u64, Option<Placement>),
    seq: &str,
) -> Vec<StepResult> {
    let mut w =
        World::new(WorldConfig::new(object).seed(start.0).placement(start.1)).expect("world");
    w.set_constants(c);
    // Placed and settled again, under these constants.
    w.reset(Some(start.0), None, start.1).expect("reset");
    w.step_action(0).expect("h0");
    parse_sequence(seq)
        .expect("sequence")
        .into_iter()
        .map(|b| w.step(b).expect("step"))
        .collect()
}

fn yaw(q: [f32; 4]) -> f32 {
    let [x, y, z, w] = q;
    (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
}

/// How far the last behavior slid the object (cm) and turned it (degrees).
fn slide_and_turn(r: &StepResult) -> (f32, f32) {
    let a = r.trajectory[0].truth.object_rotation;
    let b = r.last().truth.object_rotation;
    (
        r.object_slide() * 100.0,
        (yaw(b) - yaw(a)).to_degrees().abs(),
    )
}

fn main() {
    let spec = sim_server::service::spec();
    let p = Perception::new(Layout::from_spec(&spec).expect("the server's layout"));
    let published = Constants::default();
    let settings = Constants::sweep();
    println!(
        "setting | the nine rows: starts of 8 bound, in the paper's order | beam rows: slide cm / turn ° (max over starts)"
    );
    for (name, c) in &settings {
        let mut counts = Vec::new();
        let mut beam = Vec::new();
        for (object, row) in PAPER_ROWS {
            let o: ObjectKind = object.parse().expect("object");
            let mut bound = 0;
            let (mut slide, mut turn) = (0f32, 0f32);
            for s in starts() {
                let r = run(*c, o, s, row);
                let last = r.last().expect("a behavior");
                bound += usize::from(p.judge_result(last, o.corner_count()).bound());
                let (d, t) = slide_and_turn(last);
                slide = slide.max(d);
                turn = turn.max(t);
            }
            counts.push(bound.to_string());
            if object == "beam" {
                beam.push(format!("{slide:.1}/{turn:.1}"));
            }
        }
        println!("{name} | {} | {}", counts.join(" "), beam.join("  "));
    }
    println!();
    println!(
        "drag without a turn: lower-arm(0) then rotate-arm, published constants, seeds 1-12 (only those whose hand lands on the beam)"
    );
    for turn in ["+20", "-20"] {
        for seed in 1..=12 {
            let r = run(
                published,
                ObjectKind::Beam,
                (seed, None),
                &format!("lower-arm(0) rotate-arm({turn})"),
            );
            if r[0].last().truth.touch.total() < 1.0 {
                continue;
            }
            let j = p.judge_result(&r[1], ObjectKind::Beam.corner_count());
            let (d, t) = slide_and_turn(&r[1]);
            let i1: Vec<String> = j
                .invariants
                .iter()
                .map(|x| format!("{:.2}", x * 100.0))
                .collect();
            println!(
                "  rotate-arm({turn}) seed {seed}: slid {d:.1} cm, turned {t:.1}°, I1 (cm) {}, bound {}",
                i1.join(" / "),
                j.bound()
            );
        }
    }
}
