//! The `progress` strategy: the next behavior is chosen by learning
//! progress, in the manner of IAC (Oudeyer, Kaplan & Hafner 2007) and
//! R-IAC (Baranes & Oudeyer 2009), written for this action space.
//!
//! - A *region* is an exploratory action (one of the 13 slots of the action
//!   table) in a *context*: whether the gripper was last closed, and whether
//!   a tactile sensor read more than [`TOUCH_N`](crate::learner::TOUCH_N)
//!   at the end of the last behavior (the object, or the table, against the
//!   hand). The contexts are fixed, not split as R-IAC splits its regions:
//!   four of them keep the 52 regions few enough to be visited in a
//!   30-minute budget (with the last behavior's kind as well, 468 regions
//!   would have about one visit each).
//! - Each region predicts a behavior's outcome — the object still, moved,
//!   or moved and bound — by the frequencies seen there (add-one smoothed);
//!   the error of a prediction is 1 − the probability it gave the outcome
//!   that came.
//! - A region's learning progress is how much its error changed over its
//!   last [`WINDOW`] predictions: the mean of the older half minus that of
//!   the newer half, in absolute value (R-IAC's: predictability being lost
//!   is interesting too).
//! - The choice: with probability [`RANDOM_SHARE`], any action uniformly
//!   (IAC's random mode); otherwise a region of the current context tried
//!   fewer than [`MIN_TRIES`] times if there is one, else an action drawn
//!   with probability proportional to its region's progress (uniformly when
//!   no region progresses).

use std::collections::VecDeque;

use affordance_world::{ACTIONS, Behavior};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

pub use super::Context;
use super::{Choose, Registered};
use crate::perception::Judgement;
use crate::table::Table;

/// Its entry in [`super::STRATEGIES`].
pub const REGISTERED: Registered = Registered {
    name: "progress",
    start: |saved| {
        let model: ProgressModel = match saved {
            Some(v) => super::state_from("progress", v)?,
            None => ProgressModel::default(),
        };
        if model.regions.len() != REGIONS {
            return Err(format!(
                "the progress model has {} regions, not {REGIONS}",
                model.regions.len()
            ));
        }
        Ok(Box::new(model))
    },
};

/// Predictions a region remembers; their halves are compared.
pub const WINDOW: usize = 10;
/// The share of choices drawn uniformly, whatever the progress.
pub const RANDOM_SHARE: f64 = 0.2;
/// A region tried fewer times than this is tried before any progress is
/// weighed (its progress is not known yet).
pub const MIN_TRIES: u32 = 2;
/// The exploratory slots of the action table (1..=13).
const SLOTS: usize = ACTIONS.len() - 1;
/// Outcome classes: still, moved, bound.
const OUTCOMES: usize = 3;
/// Regions: four contexts of the 13 slots.
pub const REGIONS: usize = 4 * SLOTS;

/// The index of `context` among the four.
fn context_index(context: Context) -> usize {
    usize::from(context.closed) * 2 + usize::from(context.touching)
}

/// The context of index `index`, in words.
fn context_name(index: usize) -> String {
    format!(
        "{}, {}",
        if index >= 2 { "closed" } else { "open" },
        if index % 2 == 1 {
            "touching"
        } else {
            "not touching"
        }
    )
}

/// The outcome class of a behavior, as perception judged it.
pub fn outcome_class(j: &Judgement) -> usize {
    if j.bound() {
        2
    } else if j.moved {
        1
    } else {
        0
    }
}

/// One region: its outcome counts and its last prediction errors.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Region {
    /// The context, in words.
    pub context: String,
    /// The action, in the long form.
    pub action: String,
    /// Outcomes seen: still, moved, bound.
    pub outcomes: [u32; OUTCOMES],
    /// The last prediction errors, oldest first.
    pub errors: VecDeque<f64>,
}

impl Region {
    fn tries(&self) -> u32 {
        self.outcomes.iter().sum()
    }

    /// The error of the prediction the region makes now, were `outcome` to come.
    fn error(&self, outcome: usize) -> f64 {
        let n = f64::from(self.tries());
        1.0 - (f64::from(self.outcomes[outcome]) + 1.0) / (n + OUTCOMES as f64)
    }

    /// The change of the error between the older and newer halves of the
    /// window (0 with fewer than two errors).
    pub fn progress(&self) -> f64 {
        let n = self.errors.len();
        if n < 2 {
            return 0.0;
        }
        let half = n / 2;
        let mean = |it: &mut dyn Iterator<Item = &f64>, k: usize| it.sum::<f64>() / k as f64;
        let older = mean(&mut self.errors.iter().take(half), half);
        let newer = mean(&mut self.errors.iter().skip(n - half), half);
        (older - newer).abs()
    }
}

/// How a choice was made.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Choice {
    /// Drawn uniformly (the random share).
    Random,
    /// A region not tried enough yet.
    Untried,
    /// Drawn by progress.
    Progress,
}

/// The model: every region, and how the choices were made. It is the
/// strategy's whole state, kept in the run's checkpoint so that a resumed
/// run goes on with it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProgressModel {
    /// Regions by context (4) then action slot (13).
    pub regions: Vec<Region>,
    /// Choices drawn uniformly.
    pub random_choices: u64,
    /// Choices of a region not tried enough.
    pub untried_choices: u64,
    /// Choices drawn by progress.
    pub progress_choices: u64,
}

impl Default for ProgressModel {
    fn default() -> Self {
        let regions = (0..4)
            .flat_map(|c| {
                ACTIONS[1..].iter().map(move |a| Region {
                    context: context_name(c),
                    action: a.to_string(),
                    ..Region::default()
                })
            })
            .collect();
        ProgressModel {
            regions,
            random_choices: 0,
            untried_choices: 0,
            progress_choices: 0,
        }
    }
}

impl ProgressModel {
    fn region(&self, context: Context, slot: usize) -> &Region {
        &self.regions[context_index(context) * SLOTS + slot]
    }

    /// The next action's index in [`ACTIONS`] (1..=13), and how it was chosen.
    pub fn choose(&mut self, context: Context, rng: &mut impl Rng) -> (usize, Choice) {
        if rng.random::<f64>() < RANDOM_SHARE {
            self.random_choices += 1;
            return (1 + rng.random_range(0..SLOTS), Choice::Random);
        }
        let untried: Vec<usize> = (0..SLOTS)
            .filter(|&s| self.region(context, s).tries() < MIN_TRIES)
            .collect();
        if !untried.is_empty() {
            self.untried_choices += 1;
            return (
                1 + untried[rng.random_range(0..untried.len())],
                Choice::Untried,
            );
        }
        self.progress_choices += 1;
        let weights: Vec<f64> = (0..SLOTS)
            .map(|s| self.region(context, s).progress())
            .collect();
        let total: f64 = weights.iter().sum();
        if total <= 0.0 {
            return (1 + rng.random_range(0..SLOTS), Choice::Progress);
        }
        let mut pick = rng.random::<f64>() * total;
        for (s, w) in weights.iter().enumerate() {
            if pick < *w {
                return (1 + s, Choice::Progress);
            }
            pick -= w;
        }
        // Rounding: the last region with progress.
        let last = weights.iter().rposition(|w| *w > 0.0).unwrap_or(0);
        (1 + last, Choice::Progress)
    }

    /// Records that action `action` (its index in [`ACTIONS`]) in `context`
    /// had outcome class `outcome` (see [`outcome_class`]).
    pub fn observe(&mut self, context: Context, action: usize, outcome: usize) {
        let Some(slot) = action.checked_sub(1).filter(|s| *s < SLOTS) else {
            return;
        };
        let r = &mut self.regions[context_index(context) * SLOTS + slot];
        let e = r.error(outcome);
        r.errors.push_back(e);
        if r.errors.len() > WINDOW {
            r.errors.pop_front();
        }
        r.outcomes[outcome] += 1;
    }
}

impl Choose for ProgressModel {
    fn opening(&mut self, _: &Table, _: &mut ChaCha8Rng) -> Vec<Behavior> {
        Vec::new()
    }

    fn action(&mut self, context: Context, rng: &mut ChaCha8Rng) -> usize {
        self.choose(context, rng).0
    }

    fn observe(&mut self, context: Context, action: usize, judgement: &Judgement) {
        ProgressModel::observe(self, context, action, outcome_class(judgement));
    }

    fn state(&self) -> Option<serde_json::Value> {
        serde_json::to_value(self).ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn progress_is_the_change_of_the_error() {
        let mut m = ProgressModel::default();
        // A region whose outcome is always the same becomes predictable:
        // its error falls, and it shows progress.
        for _ in 0..WINDOW {
            m.observe(Context::START, 8, 0);
        }
        let learning = m.region(Context::START, 7).progress();
        assert!(learning > 0.1, "{learning}");
        // Once learned, the error stays low: the progress fades.
        for _ in 0..5 * WINDOW {
            m.observe(Context::START, 8, 0);
        }
        let learned = m.region(Context::START, 7).progress();
        assert!(learned < learning / 3.0, "{learned} vs {learning}");
        assert_eq!(m.region(Context::START, 7).errors.len(), WINDOW);
    }

    #[test]
    fn choices_try_every_region_then_follow_progress() {
        let mut m = ProgressModel::default();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        // Every region of the context learned (one outcome, many times),
        // then action 9's outcome changes: only it shows progress.
        for a in 1..=SLOTS {
            for _ in 0..5 * WINDOW {
                m.observe(Context::START, a, 0);
            }
        }
        for _ in 0..WINDOW / 2 {
            m.observe(Context::START, 9, 2);
        }
        let mut picks = [0u32; ACTIONS.len()];
        for _ in 0..2000 {
            let (a, how) = m.choose(Context::START, &mut rng);
            assert_ne!(how, Choice::Untried);
            picks[a] += 1;
        }
        let share = f64::from(picks[9]) / 2000.0;
        assert!(share > 0.5, "action 9 drawn {share}");
        assert!(picks[1..].iter().all(|&n| n > 0), "{picks:?}");
        assert!(m.random_choices > 300 && m.random_choices < 500);
        // Another context has nothing tried: its regions come first.
        let (_, how) = (0..20)
            .map(|_| m.choose(Context::after(Context::START, ACTIONS[13], true), &mut rng))
            .find(|(_, h)| *h != Choice::Random)
            .unwrap();
        assert_eq!(how, Choice::Untried);
    }
}
