//! Strategies compared on the findings the exploration issue times: for
//! each run, the simulated seconds of the budget at which the candidate that
//! later proved reliable was found — the dumbbell's first touch-object(0)
//! then close-gripper entry, and the h-frame's and π-frame's first opening
//! entry — and the median over runs, for two `learn --repeat` folders (made
//! with the same seeds), with the findings of each.
//!
//! `cargo run --release -p babbler --example strategy_times -- BASE OTHER`

use std::path::{Path, PathBuf};

use affordance_world::parse_sequence;
use babbler::findings::{Findings, grasped_at, opening};
use babbler::results::read_runs;
use babbler::study::quantile;

fn first_times(dir: &Path, object: &str) -> anyhow::Result<Vec<Option<f64>>> {
    let mut out = Vec::new();
    for t in read_runs(dir, object).map_err(anyhow::Error::msg)? {
        let first = t
            .entries
            .iter()
            .filter(|e| {
                let seq = parse_sequence(&e.sequence.join(" ")).unwrap_or_default();
                match object {
                    "dumbbell" => grasped_at(&seq, &[0.0]),
                    _ => opening(&seq),
                }
            })
            .map(|e| e.found_at_sim_seconds)
            .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.min(x))));
        out.push(first);
    }
    Ok(out)
}

fn main() -> anyhow::Result<()> {
    let dirs: Vec<PathBuf> = std::env::args().skip(1).map(PathBuf::from).collect();
    anyhow::ensure!(dirs.len() == 2, "give two learn --repeat folders");
    let name = |d: &Path| {
        let t: Findings = serde_json::from_str(
            &std::fs::read_to_string(d.join("findings.json")).unwrap_or_default(),
        )
        .unwrap_or_else(|_| Findings {
            detect: String::new(),
            findings: Vec::new(),
            entries: 0,
            wrist_at_most_arm: 0,
            i2_below_threshold: 0,
            thresholds: Default::default(),
        });
        (d.display().to_string(), t)
    };
    let (a, fa) = name(&dirs[0]);
    let (b, fb) = name(&dirs[1]);
    println!("| finding | {a}: median s | {b}: median s | ratio | per run ({a}) | per run ({b}) |");
    println!("|---|---|---|---|---|---|");
    for (object, what) in [
        ("dumbbell", "first touch-object(0) then close-gripper entry"),
        ("h-frame", "first opening entry"),
        ("pi-frame", "first opening entry"),
    ] {
        let ta = first_times(&dirs[0], object)?;
        let tb = first_times(&dirs[1], object)?;
        let (ma, mb) = (quantile(&ta, 0.5), quantile(&tb, 0.5));
        let show = |m: Option<f64>| m.map_or("none".into(), |m| format!("{m:.0}"));
        let runs = |t: &[Option<f64>]| {
            t.iter()
                .map(|x| x.map_or("—".into(), |x| format!("{x:.0}")))
                .collect::<Vec<String>>()
                .join(" ")
        };
        let ratio = match (ma, mb) {
            (Some(x), Some(y)) => format!("{:.2}", y / x),
            _ => "—".into(),
        };
        println!(
            "| {object}: {what} | {} | {} | {ratio} | {} | {} |",
            show(ma),
            show(mb),
            runs(&ta),
            runs(&tb)
        );
    }
    println!();
    println!("| object | finding | {a} | {b} |");
    println!("|---|---|---|---|");
    for (x, y) in fa.findings.iter().zip(&fb.findings) {
        println!(
            "| {} | {} | {} of {} | {} of {} |",
            x.object, x.finding, x.runs_holding, x.runs, y.runs_holding, y.runs
        );
    }
    Ok(())
}
