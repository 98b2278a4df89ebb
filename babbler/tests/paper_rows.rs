//! The paper's nine printed rows (its dumbbell, π-frame and beam tables),
//! each replayed from h0 over the physics tests' starts (seeds 1–4 and the
//! placement band's four corners) and judged by the babbler's perception
//! with the paper's thresholds: in how many of the eight starts the row's
//! last behavior binds. The rows that bind pin a rate; the beam's two,
//! which do not under the committed materials and touch force, are
//! reported with the true state that says why (the beam's slide and turn
//! beside the hand's), and pinned as not lifting it.

use affordance_world::{ObjectKind, Placement, StepResult, World, WorldConfig, parse_sequence};
use babbler::findings::PAPER_ROWS;
use babbler::perception::{Layout, Perception};

/// The physics tests' starts: seeds 1–4 at random, then the band's corners.
fn starts() -> Vec<(u64, Option<Placement>)> {
    let mut all: Vec<_> = (1..=4).map(|s| (s, None)).collect();
    all.extend(Placement::band_corners().into_iter().map(|p| (0, Some(p))));
    all
}

fn perception() -> Perception {
    let spec = sim_server::service::spec();
    Perception::new(Layout::from_spec(&spec).expect("the server's layout"))
}

/// Whether `sequence`'s last behavior binds from `start`, and the results.
fn replay(
    p: &Perception,
    object: ObjectKind,
    start: (u64, Option<Placement>),
    sequence: &str,
) -> (bool, Vec<StepResult>) {
    let mut w =
        World::new(WorldConfig::new(object).seed(start.0).placement(start.1)).expect("world");
    w.step_action(0).expect("h0");
    let results: Vec<StepResult> = parse_sequence(sequence)
        .expect("sequence")
        .into_iter()
        .map(|b| w.step(b).expect("step"))
        .collect();
    let last = results.last().expect("a behavior");
    let bound = p.judge_result(last, object.corner_count()).bound();
    (bound, results)
}

fn yaw(q: [f32; 4]) -> f32 {
    let [x, y, z, w] = q;
    (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
}

/// The two rows that bind in 5 of 8 starts today, pinned at 4; every other
/// row but the beam's must bind in 7 of 8.
const WEAKER: [&str; 2] = [
    "pitch-wrist(-20) touch-object(0) lower-arm(0) rotate-arm(-20)",
    "touch-object(-10) pitch-wrist(+20) open-gripper rotate-arm(+20)",
];

#[test]
fn the_paper_s_printed_rows_bind_at_their_rates() {
    let p = perception();
    let mut report = Vec::new();
    let mut short = Vec::new();
    for (name, row) in PAPER_ROWS.into_iter().filter(|(o, _)| *o != "beam") {
        let at_least = if WEAKER.contains(&row) { 4 } else { 7 };
        let object: ObjectKind = name.parse().expect("an object");
        let bound = starts()
            .into_iter()
            .filter(|&s| replay(&p, object, s, row).0)
            .count();
        report.push(format!("{name} | {row} | {bound}/8"));
        if bound < at_least {
            short.push(format!("{name} {row}: {bound}/8, wanted {at_least}"));
        }
    }
    println!("{}", report.join("\n"));
    assert!(short.is_empty(), "{short:?}\n{}", report.join("\n"));
}

#[test]
fn the_beam_rows_leave_it_on_the_table_and_say_why_they_do_not_bind() {
    let p = perception();
    for (_, row) in PAPER_ROWS.into_iter().filter(|(o, _)| *o == "beam") {
        let mut lines = Vec::new();
        let mut bound = 0;
        for start in starts() {
            let (b, r) = replay(&p, ObjectKind::Beam, start, row);
            bound += usize::from(b);
            let turn = r.last().expect("rotate-arm");
            let (first, last) = (
                turn.trajectory.first().expect("a sample").truth,
                turn.last().truth,
            );
            let beam_turn = (yaw(last.object_rotation) - yaw(first.object_rotation)).to_degrees();
            let hand_turn = (last.joints[0] - first.joints[0]).to_degrees();
            let rest: f32 = turn
                .trajectory
                .iter()
                .map(|s| s.truth.touch.total())
                .sum::<f32>()
                / turn.trajectory.len() as f32;
            lines.push(format!(
                "{start:?}: bound {b}, slid {:.1} cm, turned {beam_turn:.1}° (hand {hand_turn:.1}°), mean hand force {rest:.1} N",
                turn.object_slide() * 100.0
            ));
            for s in &r {
                assert!(
                    s.object_rise() < 0.02,
                    "{row} lifted the beam from {start:?}"
                );
            }
        }
        println!("beam | {row} | {bound}/8\n  {}", lines.join("\n  "));
    }
}
