//! `babbler study` and `babbler study merge`: the runs of a plan over a
//! pool of servers, with a progress bar a run, and the study's files.

use std::path::PathBuf;
use std::sync::Arc;

use super::args::*;
use super::commands::say;
use affordance_world::{Catalogue, ObjectKind};
use anyhow::{Context, bail};
use babbler::client::Target;
use babbler::experiment::{self, Plan, Progress, SettingsMismatch};
use babbler::strategy::Strategy;
use babbler::table::count_noun;
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};

/// A worker's bar: one run at a time.
pub(crate) struct RunBar {
    pub(crate) bar: ProgressBar,
    /// The simulated seconds `learn_object` counts before this run.
    pub(crate) offset: f64,
}

impl Progress for RunBar {
    fn position(&self, sim_seconds: f64) {
        self.bar
            .set_position((sim_seconds - self.offset).max(0.0) as u64);
    }

    fn status(&self, message: String) {
        self.bar.set_message(message);
    }

    fn notice(&self, message: &str) {
        say(&self.bar, message);
    }

    fn finish(&self, message: String) {
        self.bar.set_message(message);
    }
}

/// What every worker of a study shares: where runs come from and go, and
/// how each is made.
struct Pool {
    queue: std::sync::Mutex<std::collections::VecDeque<(String, Strategy, u32)>>,
    base: Plan,
    servers: Vec<String>,
    catalogue: Catalogue,
    out: std::path::PathBuf,
    repeat: u32,
    resume: bool,
    budget: f64,
}

/// A failed run: whether its checkpoint had other settings (a mistake in
/// what was typed), and what to say.
type Failed = (bool, String);

impl Pool {
    /// Runs the queue's runs one after another on `conn` until it is empty.
    fn work(
        &self,
        conn: &Target,
        bar: &ProgressBar,
        total: &ProgressBar,
    ) -> Vec<Result<babbler::study::Run, Failed>> {
        let mut done = Vec::new();
        loop {
            let next = self.queue.lock().map(|mut q| q.pop_front()).unwrap_or(None);
            let Some((object, strategy, r)) = next else {
                break;
            };
            // A panic in one run costs that run only, named.
            let attempt =
                std::panic::AssertUnwindSafe(|| self.one(conn, bar, &object, strategy, r));
            let result = std::panic::catch_unwind(attempt)
                .unwrap_or_else(|_| Err(anyhow::anyhow!("the run crashed")));
            total.inc(1);
            done.push(result.map_err(|e| {
                (
                    e.downcast_ref::<SettingsMismatch>().is_some(),
                    format!("{object} {strategy} run {r}: {e:#}"),
                )
            }));
        }
        bar.finish_and_clear();
        done
    }

    /// Run `r` of `object` under `strategy`, written where the study keeps it.
    fn one(
        &self,
        conn: &Target,
        bar: &ProgressBar,
        object: &str,
        strategy: Strategy,
        r: u32,
    ) -> anyhow::Result<babbler::study::Run> {
        let kind = self
            .catalogue
            .find(object)
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        // The run's table, relative to the study's folder, where
        // `learn_object` writes it.
        let table = if self.repeat > 1 {
            format!("{strategy}/run-{r}/{object}.json")
        } else {
            format!("{strategy}/{object}.json")
        };
        // --resume keeps the runs that finished; one cut off starts over, so
        // that every run of a study is the run an uninterrupted study makes.
        let finished = std::fs::read_to_string(self.out.join(&table))
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .is_some_and(|t| t["complete"] == true);
        let plan = Plan {
            out: self.out.join(strategy.name()),
            repeat: self.repeat,
            resume: self.resume && finished,
            strategy,
            ..self.base.clone()
        };
        bar.set_prefix(format!("{object} {strategy} {r}"));
        bar.set_position(0);
        let notice = bar.clone();
        let label = format!("{object} {strategy} {r}");
        let notify = Box::new(move |m: &str| say(&notice, &format!("{label}: {m}")));
        let progress = RunBar {
            bar: bar.clone(),
            offset: self.budget * f64::from(r),
        };
        let run = experiment::learn_object(
            conn,
            kind,
            &plan,
            self.servers.clone(),
            r,
            &progress,
            notify,
        )?;
        Ok(babbler::study::Run::of(&run.json, strategy, r, table))
    }
}

/// The study's settings from its arguments: objects and strategies sorted,
/// so that the same plan typed in another order is the same study.
fn settings_of(a: &StudyArgs, objects: &[ObjectKind]) -> babbler::study::Settings {
    let mut strategies = Vec::new();
    for s in &a.strategies {
        if !strategies.contains(s) {
            strategies.push(*s);
        }
    }
    let sorted = |mut v: Vec<String>| {
        v.sort();
        v
    };
    babbler::study::Settings {
        objects: sorted(objects.iter().map(|o| o.name().to_string()).collect()),
        strategies: {
            let mut v = strategies.to_vec();
            v.sort();
            v
        },
        repeat: a.repeat,
        seed: a.seed,
        sim_minutes: a.sim_minutes,
        learner: a.learner.recorded(),
    }
}

/// The runs the workers made, and what failed.
fn gathered(
    handles: Vec<std::thread::JoinHandle<Vec<Result<babbler::study::Run, Failed>>>>,
) -> (Vec<babbler::study::Run>, Vec<String>, bool) {
    let mut finished = Vec::new();
    let mut failed = Vec::new();
    // A checkpoint made with other settings is a mistake in what was typed.
    let mut usage = false;
    for h in handles {
        match h.join() {
            Ok(results) => {
                for r in results {
                    match r {
                        Ok(run) => finished.push(run),
                        Err((mismatch, e)) => {
                            usage |= mismatch;
                            failed.push(e);
                        }
                    }
                }
            }
            Err(_) => failed.push("a worker crashed".into()),
        }
    }
    (finished, failed, usage)
}

fn bar_style(template: &str) -> ProgressStyle {
    ProgressStyle::with_template(template)
        .expect("a valid template")
        .progress_chars("=> ")
}

pub(crate) fn study(
    connections: &[Target],
    catalogue: &Catalogue,
    a: StudyArgs,
) -> anyhow::Result<()> {
    use babbler::study as st;
    let objects = study_objects(catalogue, a.object.as_deref().unwrap_or("all"))?;
    let settings = settings_of(&a, &objects);
    let all = st::plan(&settings);
    let (shard_text, runs) = match &a.shard {
        Some(text) => {
            let shard = st::parse_shard(text).map_err(|e| Usage(format!("--shard {e}")))?;
            (
                format!("{}/{}", shard.0, shard.1),
                st::shard_of(&all, shard),
            )
        }
        None => ("all".to_string(), all.clone()),
    };
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
    // Sessions at once per server: at most 16 by default (a server holds
    // 64 unless told otherwise).
    let jobs = a
        .jobs
        .map_or((2 * cores).min(16) * connections.len(), |j| j as usize)
        .clamp(1, runs.len().max(1));
    eprintln!(
        "study: {} runs{} ({} objects x {} strategies x {} runs), {jobs} at once over {}",
        runs.len(),
        if a.shard.is_some() {
            format!(" of {} in shard {shard_text}", all.len())
        } else {
            String::new()
        },
        objects.len(),
        settings.strategies.len(),
        a.repeat,
        count_noun(connections.len(), "server")
    );
    let servers: Vec<String> = connections.iter().map(|c| c.url.clone()).collect();
    let budget = a.sim_minutes * 60.0;
    let pool = Arc::new(Pool {
        queue: std::sync::Mutex::new(runs.iter().cloned().collect()),
        base: a.learner.plan(a.sim_minutes, a.seed, a.out.clone()),
        servers: servers.clone(),
        catalogue: catalogue.clone(),
        out: a.out.clone(),
        repeat: a.repeat,
        resume: a.resume,
        budget,
    });
    let bars = MultiProgress::new();
    let total = bars.add(ProgressBar::new(runs.len() as u64));
    total.set_style(bar_style(
        "{prefix:>24} [{bar:30}] {pos:>5}/{len} runs  {elapsed}",
    ));
    total.set_prefix("study");
    let style = bar_style("{prefix:>24} [{bar:30}] {pos:>5}/{len} sim s  {msg}");
    let handles: Vec<_> = (0..jobs)
        .map(|w| {
            let conn = connections[w % connections.len()].clone();
            let pool = Arc::clone(&pool);
            let bar = bars.add(ProgressBar::new(budget.ceil() as u64));
            bar.set_style(style.clone());
            let total = total.clone();
            std::thread::spawn(move || pool.work(&conn, &bar, &total))
        })
        .collect();
    let (finished, failed, usage) = gathered(handles);
    total.finish();
    let study = st::Study::new(settings, vec![shard_text], servers, finished);
    write_study_files(&a.out, &study)?;
    if !failed.is_empty() {
        if usage {
            bail!(Usage(failed.join("; ")));
        }
        bail!("{}", failed.join("; "));
    }
    Ok(())
}

/// study.json, study.md and plots/entries.png into `out`; study.md also on
/// stdout.
pub(crate) fn write_study_files(
    out: &std::path::Path,
    study: &babbler::study::Study,
) -> anyhow::Result<()> {
    experiment::write_atomic(
        &out.join("study.json"),
        &serde_json::to_string_pretty(study)?,
    )?;
    let mut md = babbler::study::markdown(study);
    let mut objects: Vec<&str> = study.runs.iter().map(|r| r.object.as_str()).collect();
    objects.dedup();
    if !objects.is_empty() {
        let dir = out.join("plots");
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        let panels: Vec<babbler::plots::Panel> = objects
            .iter()
            .map(|o| {
                let mut strategies: Vec<Strategy> = study
                    .runs
                    .iter()
                    .filter(|r| r.object == *o)
                    .map(|r| r.strategy)
                    .collect();
                strategies.dedup();
                let series = strategies
                    .iter()
                    .map(|s| {
                        let runs = study
                            .runs
                            .iter()
                            .filter(|r| r.object == *o && r.strategy == *s)
                            .map(|r| {
                                r.entries
                                    .iter()
                                    .map(|e| e.found_at_sim_seconds / 60.0)
                                    .collect()
                            })
                            .collect();
                        (s.to_string(), runs)
                    })
                    .collect();
                (o.to_string(), series)
            })
            .collect();
        babbler::plots::entries_by_condition(
            &panels,
            study.settings.sim_minutes,
            &dir.join("entries.png"),
        )?;
        md.push_str("\n![Reliable entries found against simulated minutes, per strategy](plots/entries.png)\n");
    }
    experiment::write_atomic(&out.join("study.md"), &md)?;
    println!("{md}");
    Ok(())
}

pub(crate) fn merge_study(m: &MergeArgs) -> anyhow::Result<()> {
    let mut parts = Vec::new();
    for dir in &m.dirs {
        let path = dir.join("study.json");
        let text = std::fs::read_to_string(&path)
            .map_err(|e| Usage(format!("reading {}: {e}", path.display())))?;
        let study: babbler::study::Study = serde_json::from_str(&text)
            .map_err(|e| Usage(format!("{} is not a study.json: {e}", path.display())))?;
        parts.push((dir.clone(), study));
    }
    let sources: Vec<(PathBuf, Vec<String>)> = parts
        .iter()
        .map(|(dir, s)| {
            (
                dir.clone(),
                s.runs.iter().map(|r| r.table.clone()).collect(),
            )
        })
        .collect();
    let merged =
        babbler::study::merge(parts.into_iter().map(|(_, s)| s).collect()).map_err(Usage)?;
    let expected = babbler::study::plan(&merged.settings).len();
    if !merged.complete && !m.partial {
        bail!(
            "the parts hold {} of the study's {} runs: merge them all, or give --partial to write an incomplete study",
            merged.runs.len(),
            expected
        );
    }
    std::fs::create_dir_all(&m.out).with_context(|| format!("creating {}", m.out.display()))?;
    // Each run's table (and its CSV) comes along, so that the merged folder
    // is whole; a path that leaves the folder is refused.
    for (dir, tables) in &sources {
        for table in tables {
            let rel = std::path::Path::new(table);
            if rel.is_absolute()
                || rel
                    .components()
                    .any(|c| !matches!(c, std::path::Component::Normal(_)))
            {
                bail!(Usage(format!(
                    "{}: the table path {table:?} is not inside the study's folder",
                    dir.display()
                )));
            }
            for path in [rel.to_path_buf(), rel.with_extension("csv")] {
                let (from, to) = (dir.join(&path), m.out.join(&path));
                if from == to {
                    continue;
                }
                if !from.exists() {
                    eprintln!(
                        "merge: {} is missing; study.json still holds its run",
                        from.display()
                    );
                    continue;
                }
                if let Some(parent) = to.parent() {
                    std::fs::create_dir_all(parent)?;
                }
                std::fs::copy(&from, &to).with_context(|| format!("copying {}", from.display()))?;
            }
        }
    }
    if !merged.complete {
        eprintln!(
            "merge: {} of the study's {expected} runs are here; the study is incomplete",
            merged.runs.len()
        );
    }
    write_study_files(&m.out, &merged)
}
