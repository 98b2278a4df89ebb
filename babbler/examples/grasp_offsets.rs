//! Where the grasps of a `learn --repeat` folder are: for each object, the
//! touch-object offsets of its reliable grasp entries (a close-gripper after
//! a touch-object at that offset, the entry ending in rotate-arm or
//! lift-arm) over all runs, and in how many runs some grasp was found. Made
//! for `--parameters continuous`, whose offsets are not the paper's three.
//!
//! `cargo run --release -p babbler --example grasp_offsets -- DIR`

use affordance_world::{BehaviorKind, parse_sequence};
use babbler::results::read_runs;

fn main() -> anyhow::Result<()> {
    let dir = std::env::args()
        .nth(1)
        .ok_or_else(|| anyhow::anyhow!("give a learn --repeat folder"))?;
    let dir = std::path::Path::new(&dir);
    println!("| object | runs with a grasp | grasp offsets (cm), sorted |");
    println!("|---|---|---|");
    for object in [
        "stick", "spindle", "mallet", "dumbbell", "beam", "h-frame", "pi-frame",
    ] {
        let runs = read_runs(dir, object).map_err(anyhow::Error::msg)?;
        let mut offsets = Vec::new();
        let mut with = 0;
        for t in &runs {
            let before = offsets.len();
            for e in &t.entries {
                let seq = parse_sequence(&e.sequence.join(" ")).map_err(anyhow::Error::msg)?;
                let ends_in_arm_move = seq.last().is_some_and(|b| {
                    matches!(b.kind, BehaviorKind::RotateArm | BehaviorKind::LiftArm)
                });
                let mut touch = None;
                for b in &seq {
                    match b.kind {
                        BehaviorKind::TouchObject => touch = Some(b.parameter),
                        BehaviorKind::CloseGripper if ends_in_arm_move => {
                            if let Some(t) = touch.take() {
                                offsets.push(t);
                            }
                        }
                        _ => {}
                    }
                }
            }
            with += usize::from(offsets.len() > before);
        }
        offsets.sort_by(f64::total_cmp);
        offsets.dedup();
        let shown: Vec<String> = offsets.iter().map(|x| format!("{x}")).collect();
        println!(
            "| {object} | {with} of {} | {} |",
            runs.len(),
            if shown.is_empty() {
                "—".to_string()
            } else {
                shown.join(", ")
            }
        );
    }
    Ok(())
}
