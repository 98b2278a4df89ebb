//! `babbler learn`, `map`, `predict`, `run` and `verify`: each command's
//! wiring and printing.

use std::sync::Arc;
use std::time::Instant;

use super::args::*;
use affordance_world::{Catalogue, ObjectKind, parse_sequence};
use anyhow::{Context, bail};
use babbler::client::Target;
use babbler::experiment::{self, ObjectRun, Plan, Progress, SettingsMismatch};
use babbler::results::TableJson;
use babbler::table::count_noun;
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};

pub(crate) fn learn(
    connections: &[Target],
    catalogue: &Catalogue,
    a: LearnArgs,
) -> anyhow::Result<()> {
    let objects: Vec<ObjectKind> = if a.object == "all" {
        catalogue.objects().to_vec()
    } else {
        vec![parse_object(catalogue, &a.object)?]
    };
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let bars = MultiProgress::new();
    let style = ProgressStyle::with_template("{prefix:>9} [{bar:30}] {pos:>5}/{len} sim s  {msg}")
        .expect("a valid template")
        .progress_chars("=> ");
    let plan = Arc::new(Plan {
        resume: a.resume,
        repeat: a.repeat,
        prior: a.prior.clone(),
        strategy: a.strategy,
        ..a.learner.plan(a.sim_minutes, a.seed, a.out.clone())
    });
    let started = Instant::now();
    let handles: Vec<_> = objects
        .iter()
        .enumerate()
        .map(|(i, &object)| {
            let conn = connections[i % connections.len()].clone();
            let bar = bars.add(ProgressBar::new(
                (a.sim_minutes * 60.0 * f64::from(a.repeat)).ceil() as u64,
            ));
            bar.set_style(style.clone());
            bar.set_prefix(object.name());
            let plan = Arc::clone(&plan);
            let servers: Vec<String> = connections.iter().map(|c| c.url.clone()).collect();
            std::thread::spawn(move || {
                let name = object.name();
                (0..plan.repeat)
                    .map(|r| {
                        let notice = bar.clone();
                        let notify = Box::new(move |m: &str| say(&notice, &format!("{name}: {m}")));
                        experiment::learn_object(
                            &conn,
                            object,
                            &plan,
                            servers.clone(),
                            r,
                            &Bar(bar.clone()),
                            notify,
                        )
                    })
                    .collect::<anyhow::Result<Vec<_>>>()
            })
        })
        .collect();
    let mut per_object = Vec::new();
    let mut failed = Vec::new();
    // A mistake in what was typed (a checkpoint made with other settings)
    // keeps its exit code 2.
    let mut usage = false;
    for (h, object) in handles.into_iter().zip(&objects) {
        match h.join() {
            Ok(Ok(r)) => per_object.push(r),
            Ok(Err(e)) => {
                usage |= e.downcast_ref::<SettingsMismatch>().is_some();
                failed.push(format!("{object}: {e:#}"));
            }
            Err(_) => failed.push(format!("{object}: the learner crashed")),
        }
    }
    let runs: Vec<&ObjectRun> = per_object.iter().filter_map(|r| r.first()).collect();
    let wall = started.elapsed().as_secs_f64();
    for r in &runs {
        println!("{}", r.table.render(&r.json.object));
    }
    let sim: f64 = per_object
        .iter()
        .flatten()
        .map(|r| r.json.sim_seconds + r.json.retest_sim_seconds)
        .sum();
    eprintln!(
        "{} x {} in {wall:.1} s wall: {sim:.0} simulated s, {:.0}x real time (slowest run {:.1} s)",
        count_noun(runs.len(), "object"),
        count_noun(a.repeat as usize, "run"),
        sim / wall.max(1e-9),
        per_object
            .iter()
            .flatten()
            .map(|r| r.wall)
            .fold(0.0, f64::max)
    );
    for text in experiment::write_study(&plan, &per_object, objects.len() > 1, a.plots)? {
        println!("{text}");
    }
    if !failed.is_empty() {
        if usage {
            bail!(Usage(failed.join("; ")));
        }
        bail!("{}", failed.join("; "));
    }
    Ok(())
}

/// A notice above the progress bars, or on stderr when they are hidden
/// (stderr is not a terminal).
pub(crate) fn say(bar: &ProgressBar, message: &str) {
    if bar.is_hidden() {
        eprintln!("{message}");
    } else {
        bar.println(message);
    }
}

/// The progress bar of one object.
pub(crate) struct Bar(ProgressBar);

impl Progress for Bar {
    fn position(&self, sim_seconds: f64) {
        self.0.set_position(sim_seconds as u64);
    }

    fn status(&self, message: String) {
        self.0.set_message(message);
    }

    fn notice(&self, message: &str) {
        say(&self.0, message);
    }

    fn finish(&self, message: String) {
        self.0.finish_with_message(message);
    }
}

pub(crate) fn map(conn: &Target, catalogue: &Catalogue, a: MapArgs) -> anyhow::Result<()> {
    let object = parse_object(catalogue, &a.object)?;
    let sweep = babbler::map::parse_sweep(&a.sweep).map_err(|e| Usage(format!("--sweep {e}")))?;
    let then = parse_sequence(&a.then).map_err(|e| Usage(format!("--then: {e}")))?;
    let (points, shape) = experiment::map(
        conn,
        object,
        a.seed,
        &sweep,
        &then,
        a.tries,
        a.detection.settings(),
        Box::new(|m: &str| eprintln!("{m}")),
    )?;
    let threshold = babbler::table::DEFAULT_MIN_REPRODUCTION;
    // A value counts when at least half its tries had a setup.
    let intervals = babbler::map::intervals(&points, threshold, a.tries.div_ceil(2));
    let behavior = sweep.kind.spec().name;
    let then_text = affordance_world::behavior::format_sequence(&then);
    if let Some(path) = &a.plot {
        let title = format!(
            "{object}: {behavior}(x) {then_text}, {} tries each",
            a.tries
        );
        babbler::plots::affordance_map(&title, &points, shape.as_ref(), threshold, path)?;
    }
    if a.json {
        let out = serde_json::json!({
            "object": object.name(),
            "behavior": behavior,
            "then": then.iter().map(|b| b.to_string()).collect::<Vec<_>>(),
            "seed": a.seed,
            "tries": a.tries,
            "detect": a.detection.detect.name(),
            "threshold": threshold,
            "intervals": intervals,
            "shape": shape,
            "points": points,
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!(
        "{object}: {behavior}(x) then {then_text}, {} tries at each x",
        a.tries
    );
    for p in &points {
        println!(
            "  {:>7}  {:>5.0}% of {}",
            p.parameter,
            p.rate * 100.0,
            p.tries
        );
    }
    let shown: Vec<String> = intervals.iter().map(|[a, b]| format!("{a}..{b}")).collect();
    println!(
        "binds at least {:.0}% of the time at: {}",
        threshold * 100.0,
        if shown.is_empty() {
            "nowhere".to_string()
        } else {
            shown.join(", ")
        }
    );
    Ok(())
}

pub(crate) fn predict(conn: &Target, catalogue: &Catalogue, a: PredictArgs) -> anyhow::Result<()> {
    let object = parse_object(catalogue, &a.object)?;
    let (mut familiar, without) =
        babbler::prior::read_prior(&a.prior, object.name()).map_err(Usage)?;
    let (env, perception, spec) = experiment::open_session(
        conn,
        object.name(),
        a.seed,
        0,
        experiment::Detection {
            detect: Default::default(),
            i2_threshold: babbler::perception::DEFAULT_I2_THRESHOLD,
        },
        Box::new(|m: &str| eprintln!("{m}")),
    )?;
    let (values, corners) = env.first_observation();
    let shape = babbler::shape::Shape::from_observation(&perception.layout, values, corners)
        .context("the first observation shows no object")?;
    env.close();
    babbler::prior::Familiar::with_hefts(&mut familiar, &spec);
    let hand = babbler::likeness::Hand::from_spec(&spec).map_err(anyhow::Error::msg)?;
    let new = babbler::prior::NewObject {
        shape: &shape,
        heft: babbler::likeness::Heft::from_spec(&spec, object.name()),
    };
    let predictions = babbler::prior::predict(&hand, &new, &familiar);
    if a.json {
        let out = serde_json::json!({
            "object": object.name(),
            "prior": a.prior.display().to_string(),
            "threshold": babbler::prior::PREDICT_THRESHOLD,
            "hand": hand,
            "heft": new.heft,
            "passed_over": without,
            "predictions": predictions,
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!(
        "{}: {} entries expected to bind (the same situation for the hand where the entry acts; without a touch, geometrically alike overall >= {})",
        object.name(),
        predictions.len(),
        babbler::prior::PREDICT_THRESHOLD
    );
    for p in &predictions {
        println!(
            "  {:<45} from {:<10} {} (geometric likeness there {:.2}, overall {:.2})",
            p.sequence.join(" "),
            p.from,
            p.because,
            p.similarity,
            p.object_similarity
        );
    }
    if !without.is_empty() {
        println!(
            "passed over (tables without a shape): {}",
            without.join(", ")
        );
    }
    Ok(())
}

pub(crate) fn run_sequence(conn: &Target, catalogue: &Catalogue, a: RunArgs) -> anyhow::Result<()> {
    let object = parse_object(catalogue, &a.object)?;
    let sequence = parse_sequence(&a.sequence).map_err(|e| Usage(e.to_string()))?;
    let (mut env, perception, _) = experiment::open_session(
        conn,
        object.name(),
        a.seed,
        0,
        a.detection.settings(),
        Box::new(|m: &str| eprintln!("{m}")),
    )?;
    let (width, height) = a.video_size;
    let mut video = match &a.video {
        Some(path) => {
            let file = std::fs::File::create(path)
                .with_context(|| format!("creating the video {}", path.display()))?;
            Some(
                babbler::video::GifWriter::new(std::io::BufWriter::new(file), width, height)
                    .map_err(anyhow::Error::msg)?,
            )
        }
        None => None,
    };
    let frame_request = video.as_ref().map(|_| affordance_proto::v1::FrameRequest {
        every: a.frame_every,
        settings: Some(affordance_proto::v1::RenderSettings {
            camera: a.camera.clone(),
            width,
            height,
            format: affordance_proto::v1::ImageFormat::Rgb as i32,
        }),
    });
    let report = experiment::run_sequence(
        &mut env,
        &perception,
        object,
        a.seed,
        &sequence,
        frame_request,
        &mut |frames, after_h0| match video.as_mut() {
            Some(v) => v.behavior(frames, after_h0).map_err(anyhow::Error::msg),
            None => Ok(()),
        },
    )?;
    env.close();
    if let (Some(v), Some(path)) = (video, &a.video) {
        let n = v.frames();
        v.finish()
            .map_err(anyhow::Error::msg)
            .with_context(|| format!("writing the video {}", path.display()))?;
        eprintln!("wrote {n} frames to {}", path.display());
    }
    if a.json {
        println!("{}", serde_json::to_string(&report)?);
        return Ok(());
    }
    let frames = perception.layout.frame_names();
    let mut header = format!("{:<24}", "behavior");
    for f in &frames {
        header.push_str(&format!(" {:>9}", format!("I1 {f}")));
    }
    println!("{header}  gamma  moved  bound  outcome");
    for s in &report.steps {
        let mut line = format!("{:<24}", s.behavior);
        for f in &frames {
            line.push_str(&format!(
                " {:>6.2} cm",
                s.invariant_cm.get(f).copied().unwrap_or(f64::NAN)
            ));
        }
        println!(
            "{line}  {:<5}  {:<5}  {:<5}  {}",
            s.gamma, s.moved, s.bound, s.outcome
        );
    }
    Ok(())
}

pub(crate) fn verify(conn: &Target, catalogue: &Catalogue, a: VerifyArgs) -> anyhow::Result<()> {
    let text = std::fs::read_to_string(&a.table)
        .with_context(|| format!("reading {}", a.table.display()))?;
    let saved: TableJson = match serde_json::from_str(&text) {
        Ok(t) => t,
        Err(e) => babbler::prior::prediction_table(&text).ok_or_else(|| {
            Usage(format!(
                "{} is not a table written by learn, nor the JSON of predict: {e}",
                a.table.display()
            ))
        })?,
    };
    let object = parse_object(catalogue, a.object.as_deref().unwrap_or(&saved.object))?;
    // Judged as the table was made, unless told otherwise.
    let p = &saved.provenance;
    let detection = experiment::Detection {
        detect: match a.detect {
            Some(d) => d,
            None => p
                .detect
                .parse()
                .map_err(|e: String| Usage(format!("{}: provenance: {e}", a.table.display())))?,
        },
        i2_threshold: a.i2_threshold.unwrap_or(p.i2_threshold),
    };
    let found = experiment::verify(
        conn,
        saved,
        object,
        a.seed,
        a.tries,
        detection,
        Box::new(|m: &str| eprintln!("{m}")),
    )
    .map_err(|e| match e.downcast::<SettingsMismatch>() {
        Ok(m) => Usage(format!("{}: {m}", a.table.display())).into(),
        Err(e) => e,
    })?;
    for e in &found.entries {
        println!("{:<60} binds {}/{}", e.sequence, e.bound, e.tries);
    }
    // The fewest bindings of the tries that reach the reliability
    // threshold, by the table's own rule.
    let needed = (0..=a.tries)
        .find(|&k| f64::from(k) / f64::from(a.tries) >= found.min_reproduction - 1e-12)
        .unwrap_or(a.tries);
    println!(
        "{object}: {} of {} entries still bind reliably (in at least {needed} of {} tries, {:.0} %; {} setups drawn again)",
        found.entries.iter().filter(|e| e.reliable).count(),
        found.entries.len(),
        a.tries,
        found.min_reproduction * 100.0,
        found.redrawn
    );
    Ok(())
}
