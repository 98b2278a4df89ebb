//! The held-out study's summary (`docs/studies/held-out.sh` runs the
//! learners, then this): for each held-out object, from scratch and with
//! `--prior`, over the runs: the simulated time to the first reliable
//! binding (the budget's clock when the candidate that later proved
//! reliable was found), reliable entries found by 5, 10 and 30 simulated
//! minutes, and how many of `predict`'s predictions became reliable entries.
//! Writes `study.json`, `study.md` and `entries.png` into the study folder.
//!
//! `cargo run --release -p babbler --example held_out_study -- DIR`

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::Context;
use babbler::results::read_runs;
use serde::Serialize;

/// The clocks at which entries are counted (simulated seconds).
const AT: [f64; 3] = [300.0, 600.0, 1800.0];
const CONDITIONS: [&str; 2] = ["scratch", "with-prior"];

/// One condition of one object, over its runs.
#[derive(Serialize)]
struct Condition {
    runs: usize,
    /// Per run: simulated seconds to the first reliable binding (null: none).
    first_reliable_s: Vec<Option<f64>>,
    /// The median of those (runs without one count as later than any).
    median_first_reliable_s: Option<f64>,
    /// Per clock of [`AT`]: the runs' reliable entries found by then.
    entries_by: Vec<EntriesBy>,
    /// With the prior: per run, the predictions that became reliable entries.
    predictions_reliable: Vec<usize>,
}

/// Reliable entries found by a clock, over the runs.
#[derive(Serialize)]
struct EntriesBy {
    minutes: f64,
    median: f64,
    least: f64,
    most: f64,
}

#[derive(Serialize)]
struct ObjectStudy {
    object: String,
    predictions: usize,
    predicted_from: BTreeMap<String, usize>,
    conditions: BTreeMap<String, Condition>,
    /// Median over runs of the fraction of predictions that became reliable.
    median_predictions_right: Option<f64>,
}

fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    })
}

fn main() -> anyhow::Result<()> {
    let dir = PathBuf::from(std::env::args().nth(1).context("give the study folder")?);
    let mut names: Vec<String> = std::fs::read_dir(dir.join("predict"))?
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            e.path()
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
        })
        .collect();
    names.sort();
    let mut studies = Vec::new();
    let mut panels = Vec::new();
    for object in &names {
        let predict: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(
            dir.join("predict").join(format!("{object}.json")),
        )?)?;
        let predicted: Vec<(String, String)> = predict["predictions"]
            .as_array()
            .map(|a| {
                a.iter()
                    .map(|p| {
                        let seq: Vec<&str> = p["sequence"]
                            .as_array()
                            .map(|s| s.iter().filter_map(|x| x.as_str()).collect())
                            .unwrap_or_default();
                        (seq.join(" "), p["from"].as_str().unwrap_or("").to_string())
                    })
                    .collect()
            })
            .unwrap_or_default();
        let mut predicted_from = BTreeMap::new();
        for (_, from) in &predicted {
            *predicted_from.entry(from.clone()).or_insert(0) += 1;
        }
        let mut conditions = BTreeMap::new();
        let mut series = Vec::new();
        let mut right = Vec::new();
        for condition in CONDITIONS {
            let tables =
                read_runs(&dir.join(condition).join(object), object).map_err(anyhow::Error::msg)?;
            let found: Vec<Vec<f64>> = tables
                .iter()
                .map(|t| {
                    let mut f: Vec<f64> =
                        t.entries.iter().map(|e| e.found_at_sim_seconds).collect();
                    f.sort_by(f64::total_cmp);
                    f
                })
                .collect();
            let first: Vec<Option<f64>> = found.iter().map(|f| f.first().copied()).collect();
            let median_first = median(first.iter().map(|f| f.unwrap_or(f64::INFINITY)).collect())
                .filter(|m| m.is_finite());
            let entries_by = AT
                .iter()
                .map(|&t| {
                    let counts: Vec<f64> = found
                        .iter()
                        .map(|f| f.iter().filter(|x| **x <= t).count() as f64)
                        .collect();
                    let most = counts.iter().copied().fold(0.0, f64::max);
                    let least = counts.iter().copied().fold(most, f64::min);
                    EntriesBy {
                        minutes: t / 60.0,
                        median: median(counts).unwrap_or(0.0),
                        least,
                        most,
                    }
                })
                .collect();
            let predictions_reliable: Vec<usize> = if condition == "with-prior" {
                tables
                    .iter()
                    .map(|t| {
                        predicted
                            .iter()
                            .filter(|(p, _)| t.entries.iter().any(|e| &e.sequence.join(" ") == p))
                            .count()
                    })
                    .collect()
            } else {
                Vec::new()
            };
            if !predicted.is_empty() {
                right.extend(
                    predictions_reliable
                        .iter()
                        .map(|&n| n as f64 / predicted.len() as f64),
                );
            }
            series.push((
                condition.to_string(),
                found
                    .iter()
                    .map(|f| f.iter().map(|s| s / 60.0).collect())
                    .collect(),
            ));
            conditions.insert(
                condition.to_string(),
                Condition {
                    runs: tables.len(),
                    first_reliable_s: first,
                    median_first_reliable_s: median_first,
                    entries_by,
                    predictions_reliable,
                },
            );
        }
        panels.push((object.clone(), series));
        studies.push(ObjectStudy {
            object: object.clone(),
            predictions: predicted.len(),
            predicted_from,
            conditions,
            median_predictions_right: median(right),
        });
    }
    babbler::plots::entries_by_condition(&panels, 30.0, &dir.join("entries.png"))?;
    std::fs::write(
        dir.join("study.json"),
        serde_json::to_string_pretty(&studies)?,
    )?;
    let md = markdown(&studies);
    std::fs::write(dir.join("study.md"), &md)?;
    print!("{md}");
    Ok(())
}

fn markdown(studies: &[ObjectStudy]) -> String {
    let s = |x: Option<f64>| x.map_or("none".to_string(), |v| format!("{v:.0}"));
    let mut out = String::from(
        "| object | runs | first reliable binding, median s: scratch | with prior | reliable entries by 5 / 10 / 30 min (median): scratch | with prior | predictions | became reliable (median of runs) |\n|---|---|---|---|---|---|---|---|\n",
    );
    for o in studies {
        let c = |k: &str| &o.conditions[k];
        let by = |k: &str| {
            c(k).entries_by
                .iter()
                .map(|v| format!("{}", v.median))
                .collect::<Vec<_>>()
                .join(" / ")
        };
        let right = match (o.predictions, o.median_predictions_right) {
            (0, _) => "—".to_string(),
            (n, Some(r)) => format!("{:.0} of {n} ({:.0} %)", r * n as f64, r * 100.0),
            (n, None) => format!("? of {n}"),
        };
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} |\n",
            o.object,
            c("scratch").runs,
            s(c("scratch").median_first_reliable_s),
            s(c("with-prior").median_first_reliable_s),
            by("scratch"),
            by("with-prior"),
            o.predictions,
            right,
        ));
    }
    out
}
