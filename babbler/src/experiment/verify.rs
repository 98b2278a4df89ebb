//! Replays of what a run found: `verify` re-tests a learned table's
//! entries as the learner re-tests its candidates, and `map` sweeps one
//! behavior's parameter, from h0 and fresh placements.

use affordance_world::{Behavior, ObjectKind};

use super::{Detection, SettingsMismatch, open_session};
use crate::budget::Counts;
use crate::client::Target;
use crate::learner::{Learner, LearnerConfig, Strategy};
use crate::results::TableJson;
use crate::shape::Shape;
use crate::table::Table;

/// One entry of a verified table.
#[derive(Clone, Debug, PartialEq)]
pub struct Verified {
    /// The sequence, canonical long form.
    pub sequence: String,
    /// Re-tests that bound.
    pub bound: u32,
    /// Re-tests run.
    pub tries: u32,
    /// Whether it still binds at the table's reliability threshold.
    pub reliable: bool,
}

/// What `verify` found.
#[derive(Clone, Debug, PartialEq)]
pub struct Verification {
    /// The object re-tested.
    pub object: ObjectKind,
    /// Every entry of the table, in its order.
    pub entries: Vec<Verified>,
    /// The table's reliability threshold.
    pub min_reproduction: f64,
    /// Setups drawn again because they failed.
    pub redrawn: u64,
}

/// Re-tests the entries of `saved` (not its other candidates) with
/// `object`, as the learner re-tests its candidates: `tries` times each,
/// from h0 and fresh placements, setups that fail drawn again. Judged by
/// `detection`, or as the table was made.
pub fn verify(
    conn: &Target,
    mut saved: TableJson,
    object: ObjectKind,
    seed: u64,
    tries: u32,
    detection: Detection,
    notify: Box<dyn Fn(&str) + Send>,
) -> anyhow::Result<Verification> {
    saved.candidates.clear();
    let (mut table, _) = saved
        .table()
        .map_err(|e| SettingsMismatch(format!("the table: {e}")))?;
    let p = &saved.provenance;
    let (mut env, perception, _) =
        open_session(conn, object.name(), seed, p.sample_every, detection, notify)?;
    for e in &mut table.entries {
        e.reproduction = None;
    }
    let config = LearnerConfig {
        seed,
        budget: 0.0,
        max_len: p.max_len,
        retests: tries,
        excursion: p.excursion,
        strategy: Strategy::default(),
        parameters: Default::default(),
    };
    let mut learner = Learner::new(config, &perception, Counts::default());
    let report = learner.retest(&mut env, &mut table)?;
    env.close();
    let entries = table
        .entries
        .iter()
        .map(|e| {
            let (bound, tries) = e.reproduction.unwrap_or((0, tries));
            Verified {
                sequence: e.text(),
                bound,
                tries,
                reliable: table.is_reliable(e),
            }
        })
        .collect();
    Ok(Verification {
        object,
        entries,
        min_reproduction: table.min_reproduction,
        redrawn: report.redrawn,
    })
}

/// An affordance map: for every value of `sweep`, `tries` runs of that
/// behavior and then `then` on `object`, from h0 and fresh placements (setups
/// that fail drawn again), as candidates are re-tested; the rate at which
/// the last behavior bound. Also the object's shape as first seen.
#[allow(clippy::too_many_arguments)]
pub fn map(
    conn: &Target,
    object: ObjectKind,
    seed: u64,
    sweep: &crate::map::Sweep,
    then: &[Behavior],
    tries: u32,
    detection: Detection,
    notify: Box<dyn Fn(&str) + Send>,
) -> anyhow::Result<(Vec<crate::map::MapPoint>, Option<Shape>)> {
    let (mut env, perception, _) = open_session(conn, object.name(), seed, 10, detection, notify)?;
    let (values, corners) = env.first_observation();
    let shape = Shape::from_observation(&perception.layout, values, corners);
    let frames = perception.layout.frame_names();
    let mut table = Table::new(frames.clone());
    for b in sweep.behaviors().map_err(anyhow::Error::msg)? {
        table.entries.push(crate::table::Entry {
            sequence: std::iter::once(b).chain(then.iter().copied()).collect(),
            invariants: vec![0.0; frames.len()],
            i2: vec![None; frames.len()],
            frame_moved: vec![false; frames.len()],
            binding_frame: None,
            times_found: 0,
            found_at: 0.0,
            reproduction: None,
            from_prior: None,
        });
    }
    let config = LearnerConfig {
        seed,
        budget: 0.0,
        max_len: then.len() + 1,
        retests: tries,
        excursion: 0,
        strategy: Strategy::default(),
        parameters: Default::default(),
    };
    let mut learner = Learner::new(config, &perception, Counts::default());
    learner.retest(&mut env, &mut table)?;
    env.close();
    let points = sweep
        .values
        .iter()
        .zip(&table.entries)
        .map(|(&parameter, e)| {
            let (bound, tries) = e.reproduction.unwrap_or((0, 0));
            crate::map::MapPoint {
                parameter,
                rate: if tries == 0 {
                    0.0
                } else {
                    (f64::from(bound) / f64::from(tries) * 1000.0).round() / 1000.0
                },
                tries,
            }
        })
        .collect();
    Ok((points, shape))
}
