//! The held-out study's summary (`docs/studies/held-out.sh` runs the
//! learners, then this): for each held-out object, from scratch and with
//! `--prior`, over the runs: the simulated time to the first reliable
//! binding (the budget's clock when the candidate that later proved
//! reliable was found), reliable entries found by 5, 10 and 30 simulated
//! minutes, how many of `predict`'s predictions became reliable entries,
//! and, with the prior, where the budget went (testing the carried-over
//! entries, excursions aimed where they failed, the rest), and by the
//! property that carried each prediction, how many became reliable. Medians come
//! with their distribution-free 95 % intervals (order statistics).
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
    /// Its 95 % interval (the order statistics of [`median_interval`]; an
    /// end of `null` is beyond the budget).
    first_reliable_interval_s: [Option<f64>; 2],
    /// Per clock of [`AT`]: the runs' reliable entries found by then.
    entries_by: Vec<EntriesBy>,
    /// With the prior: per run, the predictions that became reliable entries.
    predictions_reliable: Vec<usize>,
    /// With the prior: where the budget went, the mean over runs.
    #[serde(skip_serializing_if = "Option::is_none")]
    budget: Option<BudgetSplit>,
}

/// Where a run with the prior spent its budget (simulated seconds, the
/// mean over runs).
#[derive(Serialize)]
struct BudgetSplit {
    /// Testing the carried-over entries.
    carried_over_s: f64,
    /// Behaviors of excursions aimed where carried-over entries failed.
    aimed_babbling_s: f64,
    /// The other behaviors of babbling (h0s included).
    other_babbling_s: f64,
    /// Test sequences of babbled candidates, and placements after the object
    /// left reach (outside the carried-over tests).
    tests_and_placements_s: f64,
    /// The share of excursions that were aimed.
    aimed_share: f64,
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
    /// Predictions by the property that made them carry over.
    predicted_by_property: BTreeMap<String, usize>,
    /// With the prior: by property, the median over runs of its
    /// predictions that became reliable entries.
    reliable_by_property: BTreeMap<String, f64>,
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

/// The distribution-free 95 % interval of the median of `v` (sorted):
/// the order statistics k and n + 1 − k with the largest k for which
/// P(Binomial(n, ½) < k) ≤ 2.5 %; `None` for fewer than 6 values.
fn median_interval(v: &[f64]) -> Option<[f64; 2]> {
    let n = v.len();
    let mut below = 0.0f64; // P(X < k) for the k reached
    let mut k = 0usize;
    let mut choose = 1.0f64; // C(n, k)
    let half = 0.5f64.powi(n as i32);
    while k < n {
        let next = below + choose * half;
        if next > 0.025 {
            break;
        }
        below = next;
        choose = choose * (n - k) as f64 / (k + 1) as f64;
        k += 1;
    }
    (k >= 1).then(|| [v[k - 1], v[n - k]])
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
        let predicted: Vec<(String, String, String)> = predict["predictions"]
            .as_array()
            .map(|a| {
                a.iter()
                    .map(|p| {
                        let seq: Vec<&str> = p["sequence"]
                            .as_array()
                            .map(|s| s.iter().filter_map(|x| x.as_str()).collect())
                            .unwrap_or_default();
                        (
                            seq.join(" "),
                            p["from"].as_str().unwrap_or("").to_string(),
                            p["property"].as_str().unwrap_or("").to_string(),
                        )
                    })
                    .collect()
            })
            .unwrap_or_default();
        let (mut predicted_from, mut predicted_by_property) = (BTreeMap::new(), BTreeMap::new());
        let mut reliable_by_property = BTreeMap::new();
        for (_, from, property) in &predicted {
            *predicted_from.entry(from.clone()).or_insert(0) += 1;
            *predicted_by_property.entry(property.clone()).or_insert(0) += 1;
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
            let mut firsts: Vec<f64> = first.iter().map(|f| f.unwrap_or(f64::INFINITY)).collect();
            firsts.sort_by(f64::total_cmp);
            let median_first = median(firsts.clone()).filter(|m| m.is_finite());
            let finite = |x: f64| x.is_finite().then_some(x);
            let first_interval =
                median_interval(&firsts).map_or([None, None], |[a, b]| [finite(a), finite(b)]);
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
            if condition == "with-prior" {
                for property in predicted_by_property.keys() {
                    let per_run: Vec<f64> = tables
                        .iter()
                        .map(|t| {
                            predicted
                                .iter()
                                .filter(|(p, _, q)| {
                                    q == property
                                        && t.entries.iter().any(|e| &e.sequence.join(" ") == p)
                                })
                                .count() as f64
                        })
                        .collect();
                    if let Some(m) = median(per_run) {
                        reliable_by_property.insert(property.clone(), m);
                    }
                }
            }
            let predictions_reliable: Vec<usize> = if condition == "with-prior" {
                tables
                    .iter()
                    .map(|t| {
                        predicted
                            .iter()
                            .filter(|(p, _, _)| {
                                t.entries.iter().any(|e| &e.sequence.join(" ") == p)
                            })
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
                    first_reliable_interval_s: first_interval,
                    entries_by,
                    predictions_reliable,
                    budget: (condition == "with-prior").then(|| budget_split(&tables)),
                },
            );
        }
        panels.push((object.clone(), series));
        studies.push(ObjectStudy {
            object: object.clone(),
            predictions: predicted.len(),
            predicted_from,
            predicted_by_property,
            reliable_by_property,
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

/// The mean over `tables` of where their budgets went.
fn budget_split(tables: &[babbler::results::TableJson]) -> BudgetSplit {
    let n = tables.len().max(1) as f64;
    let mean =
        |f: &dyn Fn(&babbler::results::TableJson) -> f64| tables.iter().map(f).sum::<f64>() / n;
    let aim = |t: &babbler::results::TableJson| t.aim.clone().unwrap_or_default();
    let carried = mean(&|t| aim(t).carried_over.seconds);
    let aimed = mean(&|t| aim(t).aimed_babbling.seconds);
    let excursions: u64 = tables.iter().map(|t| aim(t).excursions).sum();
    let aimed_n: u64 = tables.iter().map(|t| aim(t).aimed).sum();
    BudgetSplit {
        carried_over_s: carried,
        aimed_babbling_s: aimed,
        other_babbling_s: mean(&|t| t.spending.babbling.seconds) - aimed,
        tests_and_placements_s: mean(&|t| t.spending.tests.seconds + t.spending.placements.seconds)
            - carried,
        aimed_share: if excursions == 0 {
            0.0
        } else {
            aimed_n as f64 / excursions as f64
        },
    }
}

fn markdown(studies: &[ObjectStudy]) -> String {
    let s = |x: Option<f64>| x.map_or("none".to_string(), |v| format!("{v:.0}"));
    let ci = |c: &Condition| {
        let e = |x: Option<f64>| x.map_or("beyond".to_string(), |v| format!("{v:.0}"));
        let [a, b] = c.first_reliable_interval_s;
        format!("{} ({}–{})", s(c.median_first_reliable_s), e(a), e(b))
    };
    let mut out = String::from(
        "| object | runs | first reliable binding, median s (95 % interval): scratch | with prior | reliable entries by 5 / 10 / 30 min (median): scratch | with prior | predictions | became reliable (median of runs) |\n|---|---|---|---|---|---|---|---|\n",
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
            ci(c("scratch")),
            ci(c("with-prior")),
            by("scratch"),
            by("with-prior"),
            o.predictions,
            right,
        ));
    }
    out.push_str(
        "\nWith the prior, where the budget went (simulated s, mean of runs): testing the carried-over entries, babbling aimed where they failed, the other babbling, the tests of babbled candidates with the other placements; and the share of excursions aimed.\n\n| object | predictions by property | carried over | aimed babbling | other babbling | other tests, placements | aimed excursions |\n|---|---|---|---|---|---|---|\n",
    );
    for o in studies {
        let Some(b) = &o.conditions["with-prior"].budget else {
            continue;
        };
        let props = if o.predicted_by_property.is_empty() {
            "—".to_string()
        } else {
            o.predicted_by_property
                .iter()
                .map(|(k, v)| format!("{k} {v}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        out.push_str(&format!(
            "| {} | {} | {:.0} | {:.0} | {:.0} | {:.0} | {:.0} % |\n",
            o.object,
            props,
            b.carried_over_s,
            b.aimed_babbling_s,
            b.other_babbling_s,
            b.tests_and_placements_s,
            b.aimed_share * 100.0
        ));
    }
    out.push_str(
        "\nWith the prior, by the property that carried them: the predictions that became reliable entries (median of runs) of those predicted.\n\n| object | by property |\n|---|---|\n",
    );
    for o in studies {
        if o.predicted_by_property.is_empty() {
            continue;
        }
        let cells: Vec<String> = o
            .predicted_by_property
            .iter()
            .map(|(k, &n)| {
                let r = o.reliable_by_property.get(k).copied().unwrap_or(0.0);
                format!("{k}: {r} of {n} ({:.0} %)", 100.0 * r / n as f64)
            })
            .collect();
        out.push_str(&format!("| {} | {} |\n", o.object, cells.join("; ")));
    }
    out
}
