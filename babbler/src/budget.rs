//! Where a run's simulated time went: the learner's counters, the spending
//! by phase, behavior and outcome, and what re-testing cost. Shared by the
//! learner, which counts, and the table's file formats, which record it.

use std::collections::BTreeMap;

use affordance_world::{Behavior, Outcome};
use serde::{Deserialize, Serialize};

/// Behaviors run and the simulated seconds they took.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Spent {
    /// Behaviors (or placements) counted.
    pub count: u64,
    /// Simulated seconds.
    pub seconds: f64,
}

impl Spent {
    pub(crate) fn add(&mut self, seconds: f64) {
        self.count += 1;
        self.seconds += seconds;
    }
}

/// Where simulated time went.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Spending {
    /// Behaviors of the random walk (h0 included).
    pub babbling: Spent,
    /// Behaviors of test sequences (their h0 included).
    pub tests: Spent,
    /// New placements (the object settling), after it left reach or an h0 failed.
    pub placements: Spent,
    /// By behavior (its long name, without the parameter).
    pub by_behavior: BTreeMap<String, Spent>,
    /// By what ended the behavior (`completed`, `touched`, `timed-out`, `blocked`).
    pub by_outcome: BTreeMap<String, Spent>,
}

impl Spending {
    /// Simulated seconds in all.
    pub fn total(&self) -> f64 {
        self.babbling.seconds + self.tests.seconds + self.placements.seconds
    }

    pub(crate) fn behavior(&mut self, b: Behavior, outcome: Option<Outcome>, seconds: f64) {
        self.by_behavior
            .entry(b.kind.spec().name.to_string())
            .or_default()
            .add(seconds);
        let o = outcome.map(Outcome::name).unwrap_or("unspecified");
        self.by_outcome
            .entry(o.to_string())
            .or_default()
            .add(seconds);
    }
}

/// The learner's counters.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Counts {
    /// Simulated seconds of the budget used (babbling and tests).
    pub used: f64,
    /// Behaviors run (babbling and tests, h0 included).
    pub behaviors: u64,
    /// Test sequences replayed.
    pub tests: u64,
    /// New placements after the object left reach or an h0 failed.
    pub restarts: u64,
    /// h0s that did not complete (each followed by a new placement).
    pub h0_failures: u64,
    /// Sessions the server lost (each followed by h0 in a new one).
    pub sessions_lost: u64,
    /// Behaviors run up to and including the first one that bound.
    pub first_binding: Option<u64>,
    /// Where the budget went.
    pub spending: Spending,
    /// The strategy at work, with its state.
    pub walk: crate::strategy::Walk,
    /// How a run with `--prior` spent its budget (zero without).
    pub aim: AimReport,
}

/// How a run with `--prior` spent its budget: on testing the carried-over
/// entries, then on excursions aimed where they failed
/// ([`crate::learner::AIM_SHARE`]) and on the strategy's own.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct AimReport {
    /// Testing the carried-over entries: tests run, and the simulated
    /// seconds of their placements, h0s and sequences.
    pub carried_over: Spent,
    /// The openings aimed at: each carried-over entry that did not
    /// reproduce reliably, up to and including its touch-object.
    pub aims: Vec<String>,
    /// Excursions from h0 after the carried-over entries were tested, when
    /// some of them failed (none are counted when all reproduced).
    pub excursions: u64,
    /// Of those, the ones started with an aimed opening.
    pub aimed: u64,
    /// Behaviors of the aimed excursions (their openings included, their
    /// h0s and the tests they led to not) and their simulated seconds.
    pub aimed_babbling: Spent,
    /// How often each opening started one.
    pub openings: BTreeMap<String, u64>,
}

/// What re-testing cost, apart from the budget.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RetestReport {
    /// Simulated seconds.
    pub sim_seconds: f64,
    /// Re-tests run (each h0 and a candidate's sequence).
    pub runs: u64,
    /// Re-tests drawn again because their setup failed (h0 not completed, or
    /// the fresh placement out of reach).
    pub redrawn: u64,
    /// Re-tests given up after their setup failed every time they were
    /// drawn; they count neither for nor against a rate.
    #[serde(default)]
    pub abandoned: u64,
    /// Where the time went.
    pub spending: Spending,
}
