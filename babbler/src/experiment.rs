//! What the `babbler` command does, without its screen: one object's
//! learning run (its seed, the checkpoint it resumes from and writes, the
//! learner, the re-tests, the files), a sequence run from h0 and judged
//! behavior by behavior, and the verification of a learned table (the
//! learner's own re-test, so that `verify` replays exactly as `learn`
//! re-tests). Progress goes to a [`Progress`], which the command draws as
//! bars.

use std::path::{Path, PathBuf};
use std::time::Instant;

use affordance_world::catalogue::ObjectBox;
use affordance_world::{ACTIONS, Behavior, Catalogue, ObjectKind, parse_sequence};
use anyhow::{Context, bail};

use crate::budget::Counts;
use crate::client::{GrpcEnv, Target, outcome_of};
use crate::learner::{Env, Event, Learner, LearnerConfig, Strategy};
use crate::perception::{Detect, Layout, Perception};
use crate::report::markdown_report;
use crate::results::{
    Provenance, RepeatSummary, RunReport, StepReport, TableJson, arm_text, materials_text,
    per_frame, solver_text,
};
use crate::shape::Shape;
use crate::table::Table;

/// A checkpoint (or table) made with other settings than the ones given:
/// a mistake in what was typed.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct SettingsMismatch(pub String);

/// Where a run says how far it is.
pub trait Progress {
    /// Simulated seconds done so far (across repeated runs).
    fn position(&self, sim_seconds: f64);
    /// What it is doing now.
    fn status(&self, message: String);
    /// Something worth a line of its own (a server down, a resume).
    fn notice(&self, message: &str);
    /// The run is over.
    fn finish(&self, message: String);
}

/// How perception decides that a behavior bound the object.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Detection {
    /// The rule.
    pub detect: Detect,
    /// Γ2 = 1 when I2 is below this.
    pub i2_threshold: f64,
}

/// The settings of `learn`.
#[derive(Clone, Debug)]
pub struct Plan {
    /// Simulated seconds of babbling and tests per object and run.
    pub budget_sim_seconds: f64,
    /// The user's seed; each object's and run's seed derives from it.
    pub seed: u64,
    /// Longest test sequence after h0.
    pub max_len: usize,
    /// Longest excursion from h0 (0: unbounded).
    pub excursion: usize,
    /// Re-tests per candidate.
    pub retests: u32,
    /// The reliability threshold.
    pub min_reproduction: f64,
    /// How binding is detected.
    pub detection: Detection,
    /// Physics steps between samples.
    pub sample_every: u32,
    /// The output folder.
    pub out: PathBuf,
    /// Continue from the checkpoints in `out`.
    pub resume: bool,
    /// Runs per object (`run-<r>/` each when more than one).
    pub repeat: u32,
    /// A folder of familiar objects' tables to carry entries over from
    /// before babbling (`--prior`).
    pub prior: Option<PathBuf>,
    /// How the walk chooses its behaviors.
    pub strategy: Strategy,
    /// How babbling draws the behaviors' parameters.
    pub parameters: crate::parameters::Parameters,
}

/// One object's finished run.
pub struct ObjectRun {
    /// Its table as written.
    pub json: TableJson,
    /// Its table.
    pub table: Table,
    /// Wall seconds it took (0 when it was found done earlier).
    pub wall: f64,
}

/// Each object's seed, from the user's seed and the object (SplitMix64's
/// finaliser over the two). The object counts by its place among the seven,
/// a user object by its name (FNV-1a).
pub fn object_seed(seed: u64, object: ObjectKind) -> u64 {
    let id = match object.builtin_index() {
        Some(i) => i as u64 + 1,
        None => object.name().bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
            (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
        }),
    };
    let mut z = seed ^ id.wrapping_mul(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The objects a server offers, from its specification: the seven by name,
/// and each user object rebuilt from the boxes it publishes (so that a
/// learner on a remote server knows what the Spec says, and nothing else).
pub fn catalogue_from_spec(spec: &affordance_proto::v1::Spec) -> Result<Catalogue, String> {
    let paper = Catalogue::paper();
    let mut user = Vec::new();
    for o in &spec.objects {
        if o.user_defined && (paper.find(&o.name).is_ok() || o.name == "all" || o.name == "random")
        {
            return Err(format!(
                "the server lists a user object named {:?}, a name that is taken",
                o.name
            ));
        }
        if !o.user_defined {
            paper
                .find(&o.name)
                .map_err(|_| format!("the server lists {:?} as one of the seven", o.name))?;
            continue;
        }
        let bad = |what: &str| format!("the server's object {:?} has {what}", o.name);
        let color: [f32; 3] = o
            .color
            .as_slice()
            .try_into()
            .map_err(|_| bad("a colour that is not RGB"))?;
        if o.boxes.is_empty() || o.boxes.len() > affordance_world::objects_file::MAX_BOXES {
            return Err(bad("no boxes, or more than 3"));
        }
        let boxes = o
            .boxes
            .iter()
            .zip(affordance_world::objects_file::BOX_NAMES)
            .map(|(b, name)| {
                let m = |v: &[f64]| -> Result<[f32; 3], String> {
                    let v: [f64; 3] = v
                        .try_into()
                        .map_err(|_| bad("a box without 3 sizes or coordinates"))?;
                    Ok(v.map(|x| (x / 100.0) as f32))
                };
                Ok(ObjectBox {
                    name,
                    centre: m(&b.at_cm)?,
                    size: m(&b.size_cm)?,
                })
            })
            .collect::<Result<Vec<_>, String>>()?;
        // A server that does not publish materials has only wood.
        let material = if o.material.is_empty() {
            affordance_world::materials::Material::Wood
        } else {
            affordance_world::materials::Material::from_name(&o.material)
                .ok_or_else(|| bad("a material this babbler does not know"))?
        };
        user.push(ObjectKind::intern(
            &o.name,
            color,
            &boxes,
            o.density as f32,
            material,
            o.friction as f32,
        ));
    }
    Ok(Catalogue::with_user(user))
}

/// Opens a session for `object` and reads the server's layout for
/// perception; returns the server's `Spec` too.
pub fn open_session(
    conn: &Target,
    object: &str,
    seed: u64,
    sample_every: u32,
    detection: Detection,
    notify: Box<dyn Fn(&str) + Send>,
) -> anyhow::Result<(GrpcEnv, Perception, affordance_proto::v1::Spec)> {
    let mut env = GrpcEnv::new(conn, object, seed, sample_every, notify)?;
    let spec = env.spec()?;
    let layout = Layout::from_spec(&spec).map_err(anyhow::Error::msg)?;
    let perception = Perception {
        detect: detection.detect,
        i2_threshold: detection.i2_threshold,
        ..Perception::new(layout)
    };
    Ok((env, perception, spec))
}

/// Writes `text` to `path` atomically and durably: a temporary file of a
/// unique name beside it, flushed to disk, renamed over `path`, and the
/// folder flushed, so that a kill or a power cut leaves the old file or the
/// new one, whole.
pub fn write_atomic(path: &Path, text: &str) -> anyhow::Result<()> {
    use std::io::Write;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let context = || format!("writing {}", path.display());
    let mut tmp = tempfile::Builder::new()
        .prefix(".partial-")
        .tempfile_in(dir)
        .with_context(context)?;
    tmp.write_all(text.as_bytes()).with_context(context)?;
    tmp.as_file().sync_all().with_context(context)?;
    tmp.persist(path)
        .map_err(|e| e.error)
        .with_context(context)?;
    #[cfg(unix)]
    std::fs::File::open(dir)
        .and_then(|d| d.sync_all())
        .with_context(context)?;
    Ok(())
}

/// How run `seed` of `plan` is made, on a server of `spec`.
fn provenance_of(
    plan: &Plan,
    perception: &Perception,
    spec: &affordance_proto::v1::Spec,
    seed: u64,
    servers: Vec<String>,
) -> Provenance {
    Provenance {
        version: env!("CARGO_PKG_VERSION").to_string(),
        seed,
        base_seed: plan.seed,
        budget_sim_seconds: plan.budget_sim_seconds,
        max_len: plan.max_len,
        excursion: plan.excursion,
        retests: plan.retests,
        min_reproduction: plan.min_reproduction,
        epsilon_cm: perception.epsilon * 100.0,
        moved_threshold_cm: perception.moved_threshold * 100.0,
        i2_threshold: perception.i2_threshold,
        detect: perception.detect.name().to_string(),
        sample_every: plan.sample_every,
        dt: spec.dt,
        server_version: spec.version.clone(),
        solver: solver_text(spec),
        arm: arm_text(spec),
        materials: materials_text(spec),
        servers,
        prior: plan.prior.as_ref().map(|p| p.display().to_string()),
        strategy: plan.strategy,
        parameters: plan.parameters.name().to_string(),
        parameter_ranges: (plan.parameters == crate::parameters::Parameters::Continuous)
            .then(crate::parameters::ranges),
    }
}

/// The sequences `--prior` predicts to bind on `name`, with the familiar
/// object each comes from (none without `--prior`).
fn prior_sequences(
    plan: &Plan,
    name: &str,
    shape: Option<&Shape>,
    spec: &affordance_proto::v1::Spec,
    progress: &dyn Progress,
) -> anyhow::Result<Vec<(Vec<Behavior>, String)>> {
    Ok(match (&plan.prior, shape) {
        (Some(dir), Some(shape)) => {
            let (mut familiar, without) =
                crate::prior::read_prior(dir, name).map_err(anyhow::Error::msg)?;
            crate::prior::Familiar::with_hefts(&mut familiar, spec);
            let hand = crate::likeness::Hand::from_spec(spec).map_err(anyhow::Error::msg)?;
            let new = crate::prior::NewObject {
                shape,
                heft: crate::likeness::Heft::from_spec(spec, name),
            };
            if !without.is_empty() {
                progress.notice(&format!(
                    "{name}: --prior passes over tables without a shape: {}",
                    without.join(", ")
                ));
            }
            crate::prior::predict(&hand, &new, &familiar)
                .into_iter()
                .map(|p| {
                    parse_sequence(&p.sequence.join(" "))
                        .map(|s| (s, p.from))
                        .map_err(|e| anyhow::anyhow!("{e}"))
                })
                .collect::<anyhow::Result<Vec<_>>>()?
        }
        (Some(_), None) => {
            bail!("{name}: the first observation shows no object to relate to --prior")
        }
        _ => Vec::new(),
    })
}

/// Where a run starts: done already, or from its checkpoint's table and
/// counts (or an empty table).
enum Resumed {
    Done(Box<ObjectRun>),
    From(Box<(Table, Counts)>),
}

/// With `--resume`, the checkpoint at `json_path` if there is one: refused
/// (a `SettingsMismatch`) when made with other settings than `provenance`'s.
fn resumed(
    plan: &Plan,
    name: &str,
    json_path: &Path,
    provenance: &Provenance,
    perception: &Perception,
    progress: &dyn Progress,
) -> anyhow::Result<Resumed> {
    Ok(match (plan.resume, std::fs::read_to_string(json_path)) {
        (true, Ok(text)) => {
            let saved: TableJson = serde_json::from_str(&text)
                .with_context(|| format!("reading the checkpoint {}", json_path.display()))?;
            let p = &saved.provenance;
            let differing = p.settings_differing_from(provenance);
            if !differing.is_empty() {
                bail!(SettingsMismatch(format!(
                    "{}: the checkpoint was made with other settings ({} differ; it has seed {}, --detect {}, --i2-threshold {}, --max-len {}, --excursion {}, --sample-every {}, {} simulated s, --retests {}, --min-reproduction {}, --prior {}, --strategy {}, --parameters {}); resume with the same ones, or start afresh in another --out",
                    json_path.display(),
                    differing.join(", "),
                    p.seed,
                    p.detect,
                    p.i2_threshold,
                    p.max_len,
                    p.excursion,
                    p.sample_every,
                    p.budget_sim_seconds,
                    p.retests,
                    p.min_reproduction,
                    p.prior.as_deref().unwrap_or("none"),
                    p.strategy,
                    p.parameters
                )));
            }
            if saved.complete {
                progress.status(format!("done earlier: {} entries", saved.entries.len()));
                let (table, _) = saved.table().map_err(anyhow::Error::msg)?;
                return Ok(Resumed::Done(Box::new(ObjectRun {
                    json: saved,
                    table,
                    wall: 0.0,
                })));
            }
            progress.notice(&format!(
                "{name}: resuming with {} candidates after {:.0} simulated s",
                saved.entries.len() + saved.candidates.len(),
                saved.sim_seconds
            ));
            Resumed::From(Box::new(saved.table().map_err(anyhow::Error::msg)?))
        }
        _ => Resumed::From(Box::new((
            Table::new(perception.layout.frame_names()),
            Counts::default(),
        ))),
    })
}

/// Checkpoints: after every new candidate and every this many behaviors.
const CHECKPOINT_EVERY: u64 = 500;

/// Run `run` (from 0) of `object`: resumes from its checkpoint when asked
/// (and says so when the checkpoint was made with other settings), learns,
/// checkpoints, re-tests, and writes `<object>.json` and `.csv`.
pub fn learn_object(
    conn: &Target,
    object: ObjectKind,
    plan: &Plan,
    servers: Vec<String>,
    run: u32,
    progress: &dyn Progress,
    notify: Box<dyn Fn(&str) + Send>,
) -> anyhow::Result<ObjectRun> {
    let name = object.name();
    let seed = object_seed(plan.seed.wrapping_add(u64::from(run)), object);
    let (mut env, perception, spec) =
        open_session(conn, name, seed, plan.sample_every, plan.detection, notify)?;
    let (values, corners) = env.first_observation();
    let shape = Shape::from_observation(&perception.layout, values, corners);
    let seen = Seen {
        perception: &perception,
        spec: &spec,
        shape,
    };
    let this = RunOf {
        name,
        seed,
        run,
        servers,
    };
    let r = learn_in(&mut env, &seen, &this, plan, progress);
    env.close();
    r
}

/// What the first look at a session showed: how to perceive it, the
/// server's `Spec`, and the object's shape.
pub struct Seen<'a> {
    /// The perception of the session's layout.
    pub perception: &'a Perception,
    /// The server's `GetSpec`.
    pub spec: &'a affordance_proto::v1::Spec,
    /// The object's shape in the first observation.
    pub shape: Option<Shape>,
}

/// Which run of which object.
pub struct RunOf<'a> {
    /// The object's name.
    pub name: &'a str,
    /// Its seed (from [`object_seed`]).
    pub seed: u64,
    /// Which of `--repeat`'s runs (0-based).
    pub run: u32,
    /// The servers it runs on, as its provenance records them.
    pub servers: Vec<String>,
}

/// [`learn_object`] on any [`Env`]: resumes from a checkpoint with the same
/// settings (and says so when the checkpoint was made with other
/// settings), tests the prior's predictions, learns, checkpoints,
/// re-tests, and writes `<object>.json` and `.csv`.
pub fn learn_in(
    env: &mut dyn Env,
    seen: &Seen,
    this: &RunOf,
    plan: &Plan,
    progress: &dyn Progress,
) -> anyhow::Result<ObjectRun> {
    let started = Instant::now();
    let (name, seed, run) = (this.name, this.seed, this.run);
    let (perception, spec) = (seen.perception, seen.spec);
    let out = if plan.repeat > 1 {
        plan.out.join(format!("run-{run}"))
    } else {
        plan.out.clone()
    };
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let json_path = out.join(format!("{name}.json"));
    let done_before = plan.budget_sim_seconds * f64::from(run);
    let provenance = provenance_of(plan, perception, spec, seed, this.servers.clone());
    let shape = seen.shape.clone();

    // Resume from a checkpoint: its entries and what it had used.
    let (mut table, counts) =
        match resumed(plan, name, &json_path, &provenance, perception, progress)? {
            Resumed::Done(run) => return Ok(*run),
            Resumed::From(fresh) => *fresh,
        };
    table.min_reproduction = plan.min_reproduction;
    let config = LearnerConfig {
        seed,
        budget: plan.budget_sim_seconds,
        max_len: plan.max_len,
        retests: plan.retests,
        excursion: plan.excursion,
        strategy: plan.strategy,
        parameters: plan.parameters,
    };
    let mut learner = Learner::new(config, perception, counts);
    let mut checkpoint_error = None;
    let mut last_checkpoint = 0u64;
    let prior = prior_sequences(plan, name, shape.as_ref(), spec, progress)?;
    let mut on_event = |event: &Event, table: &Table, counts: &Counts| {
        progress.position(done_before + counts.used);
        progress.status(format!(
            "{} behaviors, {} entries",
            counts.behaviors,
            table.len()
        ));
        let due =
            matches!(event, Event::Entry) || counts.behaviors >= last_checkpoint + CHECKPOINT_EVERY;
        if due {
            last_checkpoint = counts.behaviors;
            let mut json = TableJson::new(
                name,
                table,
                counts,
                &Default::default(),
                false,
                provenance.clone(),
            );
            json.shape = shape.clone();
            if let Err(e) = write_atomic(
                &json_path,
                &serde_json::to_string_pretty(&json).unwrap_or_default(),
            ) {
                checkpoint_error = Some(e);
            }
        }
    };
    if !prior.is_empty() {
        progress.status(format!("testing {} carried-over entries", prior.len()));
        learner.carry_over(env, &mut table, &prior, &mut on_event)?;
    }
    learner.learn(env, &mut table, &mut on_event)?;
    if let Some(e) = checkpoint_error {
        return Err(e);
    }
    progress.status(format!("re-testing {} candidates", table.len()));
    let retesting = learner.retest(env, &mut table)?;
    // Sessions the server lost and the env rebuilt bit for bit.
    learner.counts.sessions_lost += env.sessions_recovered();
    let mut json = TableJson::new(name, &table, &learner.counts, &retesting, true, provenance);
    json.shape = shape;
    write_atomic(&json_path, &serde_json::to_string_pretty(&json)?)?;
    write_atomic(&out.join(format!("{name}.csv")), &json.csv())?;
    let message = format!(
        "run {}/{}: {} behaviors, {} entries, {} other candidates, {:.1} s wall",
        run + 1,
        plan.repeat,
        learner.counts.behaviors,
        json.entries.len(),
        json.candidates.len(),
        started.elapsed().as_secs_f64()
    );
    if run + 1 == plan.repeat {
        progress.finish(message);
    } else {
        progress.status(message);
    }
    Ok(ObjectRun {
        json,
        table,
        wall: started.elapsed().as_secs_f64(),
    })
}

/// Runs h0 and then `sequence` in `env`, judging every behavior after h0;
/// `frames`, when given, is asked of every Step and its frames handed to
/// `on_frames` with whether the behavior is after h0.
pub fn run_sequence(
    env: &mut GrpcEnv,
    perception: &Perception,
    object: ObjectKind,
    seed: u64,
    sequence: &[Behavior],
    frames: Option<affordance_proto::v1::FrameRequest>,
    on_frames: &mut dyn FnMut(&[affordance_proto::v1::Image], bool) -> anyhow::Result<()>,
) -> anyhow::Result<RunReport> {
    let names = perception.layout.frame_names();
    let mut steps = Vec::new();
    let all = std::iter::once(ACTIONS[0]).chain(sequence.iter().copied());
    for (i, b) in all.enumerate() {
        let r = env
            .step_with_frames(b, frames.clone())
            .context("the run cannot go on")?;
        if frames.is_some() {
            on_frames(&r.frames, i > 0)?;
        }
        if i == 0 {
            continue; // h0 is not listed.
        }
        let samples: Vec<&[f32]> = r.trajectory.iter().map(|o| o.values.as_slice()).collect();
        let corners = r.observation.as_ref().map(|o| o.corner_count).unwrap_or(0) as usize;
        let j = perception.judge(&samples, corners);
        steps.push(StepReport {
            behavior: b.to_string(),
            invariant_cm: per_frame(
                &names,
                j.invariants.iter().map(|v| (v * 1e4).round() / 100.0),
            ),
            i2: per_frame(
                &names,
                j.i2.iter().map(|v| v.map(|v| (v * 1e3).round() / 1e3)),
            ),
            frame_moved: per_frame(&names, j.frame_moved.iter().copied()),
            gamma: j.gamma,
            moved: j.moved,
            bound: j.bound(),
            outcome: outcome_of(r.outcome)
                .map(|o| o.name())
                .unwrap_or("unspecified")
                .to_string(),
            object_out_of_reach: r.object_out_of_reach,
            sim_time: r.observation.map(|o| o.sim_time).unwrap_or(0.0),
        });
    }
    Ok(RunReport {
        object: object.name().to_string(),
        seed,
        steps,
        detect: perception.detect.name().to_string(),
        epsilon_cm: perception.epsilon * 100.0,
        moved_threshold_cm: perception.moved_threshold * 100.0,
        i2_threshold: perception.i2_threshold,
        version: env!("CARGO_PKG_VERSION").to_string(),
    })
}

/// After `learn`: the files over all objects and runs in `plan.out` —
/// `report.md` (when there are several objects or runs, or plots),
/// `<object>.repeat.json` and `findings.json` (with repeated runs), and
/// the plots when asked. Returns what to print: the summaries across runs
/// and the findings.
pub fn write_study(
    plan: &Plan,
    per_object: &[Vec<ObjectRun>],
    several_objects: bool,
    plots: bool,
) -> anyhow::Result<Vec<String>> {
    let out = &plan.out;
    let mut printed = Vec::new();
    // The first run of every object.
    let firsts: Vec<TableJson> = per_object
        .iter()
        .filter_map(|runs| runs.first())
        .map(|r| r.json.clone())
        .collect();
    let mut report = String::new();
    if several_objects || plan.repeat > 1 || plots {
        report = markdown_report(&firsts);
    }
    let all: Vec<Vec<TableJson>> = per_object
        .iter()
        .map(|runs| runs.iter().map(|r| r.json.clone()).collect())
        .collect();
    let mut findings = None;
    if plan.repeat > 1 {
        report.push_str(&format!("\n# Across {} runs\n", plan.repeat));
        for tables in &all {
            let summary = RepeatSummary::new(tables);
            printed.push(summary.render());
            report.push_str(&summary.markdown());
            write_atomic(
                &out.join(format!("{}.repeat.json", summary.object)),
                &serde_json::to_string_pretty(&summary)?,
            )?;
        }
        let f = crate::findings::count(&all);
        printed.push(f.render());
        report.push_str(&f.markdown());
        write_atomic(
            &out.join("findings.json"),
            &serde_json::to_string_pretty(&f)?,
        )?;
        findings = Some(f);
    }
    if plots {
        let dir = out.join("plots");
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        crate::plots::entries_over_time(&firsts, &dir.join("entries.png"))?;
        let epsilon = firsts
            .first()
            .map(|t| t.provenance.epsilon_cm)
            .unwrap_or(crate::perception::DEFAULT_EPSILON * 100.0);
        crate::plots::arm_against_wrist(&firsts, epsilon, &dir.join("invariants.png"))?;
        report.push_str(
            "\n# Plots\n\n![Entries found against simulated time](plots/entries.png)\n\n\
             ![I1 in the arm frame against the wrist frame](plots/invariants.png)\n",
        );
        if let Some(f) = &findings {
            crate::plots::findings(f, &dir.join("findings.png"))?;
            report.push_str("\n![In how many runs each finding holds](plots/findings.png)\n");
        }
    }
    if !report.is_empty() {
        write_atomic(&out.join("report.md"), &report)?;
    }
    Ok(printed)
}

mod verify;
pub use verify::{Verification, Verified, map, verify};

#[cfg(test)]
mod tests;
