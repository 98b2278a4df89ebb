//! The learner of the paper (docs/babbler.md): behavioral babbling — a seeded random
//! walk over the 13 exploratory actions with a history since the last h0 —
//! and, when a behavior binds, test sequences of increasing length replayed
//! from h0; the shortest that reproduces the binding is a candidate. Every
//! candidate is then re-tested from h0 and fresh placements; those that
//! reproduce reliably form the affordance table. Works against any [`Env`];
//! knows nothing of the network.

use affordance_world::{ACTIONS, Behavior, Outcome};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub use crate::budget::{Counts, RetestReport, Spending, Spent};
use crate::perception::{Judgement, Perception};
use crate::strategy::Context;
use crate::table::Table;

/// What one behavior returned.
#[derive(Clone, Debug, Default)]
pub struct StepData {
    /// The flat observations sampled during the behavior (first to last).
    pub samples: Vec<Vec<f32>>,
    /// Used corner slots.
    pub corner_count: usize,
    /// The object left the reachable zone.
    pub out_of_reach: bool,
    /// What ended the behavior (`None` when the server did not say; an h0
    /// without an outcome is taken as completed).
    pub outcome: Option<Outcome>,
    /// The session was lost instead (the behavior's effect is unknown; a
    /// new session's world waits at its first placement).
    pub session_lost: bool,
}

impl StepData {
    /// Whether the world is fit to go on from: the object in reach, and for
    /// an h0, an h0 that completed (docs/world.md: one that did not is treated
    /// like an object out of reach).
    fn usable_after(&self, b: Behavior) -> bool {
        !self.out_of_reach
            && !self.session_lost
            && (b.kind != affordance_world::BehaviorKind::ResetRobot
                || matches!(self.outcome, Some(Outcome::Completed) | None))
    }
}

/// A failure of the environment, by cause: the learner goes on after a lost
/// session (from h0, in the new one) and stops on any other.
#[derive(Debug, thiserror::Error)]
pub enum EnvError {
    /// The server no longer holds the session (it restarted, or the session
    /// expired); a new session is open, its world placed anew.
    #[error("{0}")]
    SessionLost(String),
    /// The server could not be reached, after retries.
    #[error("{0}")]
    Unavailable(String),
    /// The server refused the token.
    #[error("{0}")]
    Unauthenticated(String),
    /// TLS failed: the server's certificate was refused, or the handshake.
    #[error("{0}")]
    Certificate(String),
    /// The server found a request invalid.
    #[error("{0}")]
    InvalidArgument(String),
    /// Anything else: the server's resources, a broken world, a setting.
    #[error("{0}")]
    Other(String),
}

/// What the learner acts on: one world.
pub trait Env {
    /// Runs one behavior.
    fn step(&mut self, behavior: Behavior) -> Result<StepData, EnvError>;
    /// Places the object anew (the next random placement).
    fn new_placement(&mut self) -> Result<(), EnvError>;
    /// Simulated seconds the world has run.
    fn sim_time(&self) -> f64;
    /// Sessions the server lost that the env rebuilt, bit for bit, without
    /// the learner seeing it (0 for an env that cannot).
    fn sessions_recovered(&self) -> u64 {
        0
    }
}

/// How the learner runs.
#[derive(Clone, Debug)]
pub struct LearnerConfig {
    /// Seed of the random walk.
    pub seed: u64,
    /// Simulated seconds to spend babbling and testing.
    pub budget: f64,
    /// Longest test sequence, in behaviors after h0.
    pub max_len: usize,
    /// Re-tests of every candidate, from h0 and fresh placements.
    pub retests: u32,
    /// Longest excursion: after this many exploratory behaviors since the
    /// last h0 without a binding, the walk starts a new sequence from h0
    /// (0: never; the walk then runs until a binding or a lost object).
    pub excursion: usize,
    /// How the walk chooses its behaviors.
    pub strategy: Strategy,
    /// How babbling draws the behaviors' parameters.
    pub parameters: crate::parameters::Parameters,
}

pub use crate::strategy::Strategy;
pub use crate::strategy::prerequisite::{PREREQUISITE_PRIOR, opening_pairs};

/// With `--prior`, the share of excursions from h0 that start with an
/// opening where a carried-over entry failed ([`aim_openings`]); the
/// others are the strategy's own.
pub const AIM_SHARE: f64 = 0.5;

/// Where the new object differs from what the prior predicted: each
/// carried-over entry of `table` that was rated and did not reproduce
/// reliably, up to and including its last touch-object (the offset, and
/// the opening the hand met it with), once each, in the table's order.
/// Carried-over entries without a touch-object aim nowhere.
pub fn aim_openings(table: &Table) -> Vec<Vec<Behavior>> {
    let mut out: Vec<Vec<Behavior>> = Vec::new();
    for e in &table.entries {
        if e.from_prior.is_none() || e.reproduction.is_none() || table.is_reliable(e) {
            continue;
        }
        let Some(touch) = e
            .sequence
            .iter()
            .rposition(|b| b.kind == affordance_world::BehaviorKind::TouchObject)
        else {
            continue;
        };
        let opening = e.sequence[..=touch].to_vec();
        if !out.contains(&opening) {
            out.push(opening);
        }
    }
    out
}

/// The default longest excursion (exploratory behaviors after h0).
pub const DEFAULT_EXCURSION: usize = 6;

/// Something the learner reports as it goes.
#[derive(Clone, Debug)]
pub enum Event {
    /// A behavior ran.
    Progress,
    /// A sequence became a candidate, or was found again.
    Entry,
}

/// The test windows of a history since the last h0: its last behavior, its
/// last two, ... up to `max_len`, shortest first.
pub fn test_windows(history: &[Behavior], max_len: usize) -> Vec<&[Behavior]> {
    (1..=max_len.min(history.len()))
        .map(|n| &history[history.len() - n..])
        .collect()
}

/// Which account a behavior's time goes to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    Babbling,
    Test,
}

/// A re-test's setup is drawn again at most this many times per re-test.
const MAX_REDRAWS: u32 = 5;

/// One learner run over one object.
pub struct Learner<'a> {
    config: LearnerConfig,
    perception: &'a Perception,
    rng: ChaCha8Rng,
    /// Counters, carried over on resume.
    pub counts: Counts,
    /// Whether a tactile sensor read more than [`TOUCH_N`] at the end of
    /// the last behavior.
    touching: bool,
    /// Whether carried-over entries are being tested ([`Learner::carry_over`]).
    carrying: bool,
}

/// A tactile reading above this (N) is a touch, for the `progress`
/// strategy's context.
pub const TOUCH_N: f32 = 0.01;

impl<'a> Learner<'a> {
    /// A learner; `counts` carries what an interrupted run had used.
    pub fn new(config: LearnerConfig, perception: &'a Perception, counts: Counts) -> Self {
        // A resumed run continues from a stream of its own, so that it does
        // not replay the walk it already made.
        let rng = ChaCha8Rng::seed_from_u64(config.seed ^ counts.behaviors.rotate_left(32));
        let mut counts = counts;
        if counts.walk.strategy() != config.strategy {
            counts.walk = config
                .strategy
                .start(None)
                .expect("every strategy starts afresh");
        }
        Learner {
            config,
            perception,
            rng,
            counts,
            touching: false,
            carrying: false,
        }
    }

    fn step(
        &mut self,
        env: &mut dyn Env,
        b: Behavior,
        phase: Phase,
    ) -> Result<(StepData, Judgement), EnvError> {
        let before = env.sim_time();
        let data = match env.step(b) {
            Ok(d) => d,
            // The world is gone, not the object: start over from h0 in the
            // new session, without a new placement.
            Err(EnvError::SessionLost(_)) => {
                self.counts.sessions_lost += 1;
                StepData {
                    samples: Vec::new(),
                    corner_count: 0,
                    out_of_reach: false,
                    outcome: None,
                    session_lost: true,
                }
            }
            Err(e) => return Err(e),
        };
        let took = env.sim_time() - before;
        self.counts.used += took;
        self.counts.behaviors += 1;
        if self.carrying {
            self.counts.aim.carried_over.seconds += took;
        }
        let s = &mut self.counts.spending;
        match phase {
            Phase::Babbling => s.babbling.add(took),
            Phase::Test => s.tests.add(took),
        }
        s.behavior(b, data.outcome, took);
        if !data.usable_after(b) && !data.out_of_reach && !data.session_lost {
            self.counts.h0_failures += 1;
        }
        let j = self.perception.judge(&refs(&data), data.corner_count);
        self.touching = match (self.perception.layout.touch, data.samples.last()) {
            (Some((at, len)), Some(last)) => last
                .get(at..at + len)
                .is_some_and(|t| t.iter().any(|&f| f > TOUCH_N)),
            _ => false,
        };
        Ok((data, j))
    }

    fn new_placement(&mut self, env: &mut dyn Env) -> Result<(), EnvError> {
        let before = env.sim_time();
        match env.new_placement() {
            // A new session is a new placement already.
            Ok(()) => {}
            Err(EnvError::SessionLost(_)) => self.counts.sessions_lost += 1,
            Err(e) => return Err(e),
        }
        let took = env.sim_time() - before;
        self.counts.used += took;
        if self.carrying {
            self.counts.aim.carried_over.seconds += took;
        }
        self.counts.restarts += 1;
        self.counts.spending.placements.add(took);
        Ok(())
    }

    /// h0 then `window`: the judgement of its last behavior, or `None` when
    /// h0 failed or the object left reach on the way.
    fn replay(
        &mut self,
        env: &mut dyn Env,
        window: &[Behavior],
    ) -> Result<Option<Judgement>, EnvError> {
        let (d, _) = self.step(env, ACTIONS[0], Phase::Test)?;
        if !d.usable_after(ACTIONS[0]) {
            return Ok(None);
        }
        self.run_from_here(env, window)
    }

    /// After a binding at the end of `history`: replays its test windows
    /// from h0, shortest first, on the budget, and records the first that
    /// binds again. The window the last replay ran, if the world goes on
    /// from it (`None`: a replay found the object lost or the session gone,
    /// and the walk starts again from h0).
    fn shortest_reproduction(
        &mut self,
        env: &mut dyn Env,
        table: &mut Table,
        history: &[Behavior],
        on_event: &mut dyn FnMut(&Event, &Table, &Counts),
    ) -> Result<Option<Vec<Behavior>>, EnvError> {
        let windows: Vec<Vec<Behavior>> = test_windows(history, self.config.max_len)
            .into_iter()
            .map(|w| w.to_vec())
            .collect();
        let mut after = None;
        for w in windows {
            if self.counts.used >= self.config.budget {
                break;
            }
            self.counts.tests += 1;
            let lost = self.counts.sessions_lost;
            match self.replay(env, &w)? {
                None => {
                    // A lost session's new world is placed already.
                    if self.counts.sessions_lost == lost {
                        self.new_placement(env)?;
                    }
                    return Ok(None);
                }
                Some(j) => {
                    after = Some(w.clone());
                    if j.bound() {
                        table.record(&w, &j, self.counts.used);
                        on_event(&Event::Entry, table, &self.counts);
                        break;
                    }
                }
            }
        }
        Ok(after)
    }

    /// Babbles until the budget is spent, recording candidates in `table`.
    pub fn learn(
        &mut self,
        env: &mut dyn Env,
        table: &mut Table,
        on_event: &mut dyn FnMut(&Event, &Table, &Counts),
    ) -> Result<(), EnvError> {
        let mut history: Vec<Behavior> = Vec::new();
        let mut need_reset = true;
        // Behaviors the strategy chose to come next, first last.
        let mut queued: Vec<Behavior> = Vec::new();
        // Where the walk is, for the strategy.
        let mut context = Context::START;
        // Where carried-over entries failed, and whether this excursion
        // started there.
        let aims = aim_openings(table);
        self.counts.aim.aims = aims
            .iter()
            .map(|a| affordance_world::behavior::format_sequence(a))
            .collect();
        let mut aiming = false;
        while self.counts.used < self.config.budget {
            // The paper's robot babbles "sequences of exploratory behaviors",
            // each from h0: a long walk without h0 piles up the wrist's roll
            // and pitch offsets that touch-object adds (docs/world.md).
            // (An opening the strategy chose runs whole.)
            if self.config.excursion > 0
                && history.len() >= self.config.excursion
                && queued.is_empty()
            {
                need_reset = true;
            }
            if need_reset {
                let (d, _) = self.step(env, ACTIONS[0], Phase::Babbling)?;
                history.clear();
                queued.clear();
                context = Context::START;
                need_reset = false;
                aiming = false;
                if !d.usable_after(ACTIONS[0]) {
                    if !d.session_lost {
                        self.new_placement(env)?;
                    }
                    need_reset = true;
                    continue;
                }
                if !aims.is_empty() {
                    queued = self.aim(&aims);
                    aiming = !queued.is_empty();
                }
                if !aiming {
                    queued = self.counts.walk.opening(table, &mut self.rng);
                    queued.reverse();
                }
                continue;
            }
            // The action slot (1..=13) the strategy chose, then its parameter.
            let (b, slot) = match queued.pop() {
                Some(b) => (b, b.action_index()),
                None => {
                    let i = self.counts.walk.action(context, &mut self.rng);
                    (
                        crate::parameters::draw(self.config.parameters, i, &mut self.rng),
                        Some(i),
                    )
                }
            };
            let before = self.counts.used;
            let (d, j) = self.step(env, b, Phase::Babbling)?;
            if aiming {
                let a = &mut self.counts.aim.aimed_babbling;
                a.count += 1;
                a.seconds += self.counts.used - before;
            }
            history.push(b);
            if let Some(i) = slot
                && !d.session_lost
            {
                self.counts.walk.observe(context, i, &j);
            }
            context = context.after(b, self.touching);
            on_event(&Event::Progress, table, &self.counts);
            if d.session_lost {
                need_reset = true;
                continue;
            }
            if d.out_of_reach {
                self.new_placement(env)?;
                need_reset = true;
                continue;
            }
            if !j.bound() {
                continue;
            }
            self.counts
                .first_binding
                .get_or_insert(self.counts.behaviors);
            // The binding is seen: find the shortest sequence that reproduces it.
            let after = self.shortest_reproduction(env, table, &history, on_event)?;
            // Go on from where the last test left the world.
            match after {
                Some(w) => {
                    context = w.iter().fold(Context::START, |c, &b| c.after(b, false));
                    context.touching = self.touching;
                    history = w;
                }
                None => need_reset = true,
            }
        }
        Ok(())
    }

    /// At the start of an excursion, with [`AIM_SHARE`]: one of `aims`,
    /// drawn uniformly; else nothing. Returned in reverse, to be popped.
    fn aim(&mut self, aims: &[Vec<Behavior>]) -> Vec<Behavior> {
        let a = &mut self.counts.aim;
        a.excursions += 1;
        if self.rng.random::<f64>() >= AIM_SHARE {
            return Vec::new();
        }
        let pick = &aims[self.rng.random_range(0..aims.len())];
        let a = &mut self.counts.aim;
        a.aimed += 1;
        *a.openings
            .entry(affordance_world::behavior::format_sequence(pick))
            .or_insert(0) += 1;
        pick.iter().rev().copied().collect()
    }

    /// Tests sequences carried over from familiar objects before babbling
    /// (`prior`: each sequence and the object whose table holds it), in
    /// order, from h0 and fresh placements as candidates are re-tested, but
    /// on the budget's clock: once, and when that run binds, `retests`
    /// times in all. Each enters `table` with its rate and where it came
    /// from (a reliable one is an entry, found when its first run bound); a
    /// sequence already in the table (a resumed run) is not tested again.
    pub fn carry_over(
        &mut self,
        env: &mut dyn Env,
        table: &mut Table,
        prior: &[(Vec<Behavior>, String)],
        on_event: &mut dyn FnMut(&Event, &Table, &Counts),
    ) -> Result<(), EnvError> {
        // Counted as they run (`step`, `new_placement`), so that every
        // checkpoint holds what the carried-over tests used so far.
        self.carrying = true;
        for (sequence, from) in prior {
            if table.entries.iter().any(|e| &e.sequence == sequence) {
                continue;
            }
            self.carry_one(env, table, sequence, from, on_event)?;
        }
        self.carrying = false;
        Ok(())
    }

    /// [`Learner::carry_over`] for one sequence.
    fn carry_one(
        &mut self,
        env: &mut dyn Env,
        table: &mut Table,
        sequence: &[Behavior],
        from: &str,
        on_event: &mut dyn FnMut(&Event, &Table, &Counts),
    ) -> Result<(), EnvError> {
        let (mut bound, mut valid) = (0u32, 0u32);
        let mut first: Option<(Judgement, f64)> = None;
        let mut last: Option<Judgement> = None;
        for run in 0..self.config.retests.max(1) {
            // A sequence whose first run does not bind is not pursued.
            if run == 1 && bound == 0 {
                break;
            }
            for _attempt in 0..=MAX_REDRAWS {
                if self.counts.used >= self.config.budget {
                    break;
                }
                self.new_placement(env)?;
                let (d, _) = self.step(env, ACTIONS[0], Phase::Test)?;
                if !d.usable_after(ACTIONS[0]) {
                    continue;
                }
                let lost = self.counts.sessions_lost;
                self.counts.tests += 1;
                self.counts.aim.carried_over.count += 1;
                let result = self.run_from_here(env, sequence)?;
                if self.counts.sessions_lost != lost {
                    continue;
                }
                valid += 1;
                if let Some(j) = result {
                    if j.bound() {
                        bound += 1;
                        first.get_or_insert((j.clone(), self.counts.used));
                    }
                    last = Some(j);
                }
                on_event(&Event::Progress, table, &self.counts);
                break;
            }
        }
        if valid == 0 {
            return Ok(());
        }
        let (j, at) = match (first, last) {
            (Some(f), _) => f,
            (None, Some(l)) => (l, self.counts.used),
            (None, None) => return Ok(()),
        };
        table.record(sequence, &j, at);
        // Rated here only when its runs are all done: one that did not
        // bind, or `retests` runs. One the budget cut short, or any
        // with no re-tests asked, is left to `retest` as babbled
        // candidates are.
        let rated = self.config.retests > 0 && (bound == 0 || valid >= self.config.retests);
        if let Some(e) = table.entries.iter_mut().find(|e| e.sequence == sequence) {
            e.reproduction = rated.then_some((bound, valid));
            e.from_prior = Some(from.to_string());
            e.times_found = 0;
        }
        on_event(&Event::Entry, table, &self.counts);
        Ok(())
    }

    /// Re-tests every candidate not yet re-tested `retests` times from h0
    /// and fresh placements, and records its reproduction rate. A re-test
    /// whose setup fails (h0 not completed, or the fresh placement out of
    /// reach) is drawn again; any other that does not bind counts against
    /// the rate. Time is apart from the budget.
    pub fn retest(
        &mut self,
        env: &mut dyn Env,
        table: &mut Table,
    ) -> Result<RetestReport, EnvError> {
        if self.config.retests == 0 {
            // Nothing re-tested: every candidate stays without a rate.
            return Ok(RetestReport::default());
        }
        let start = env.sim_time();
        let saved = self.counts.clone();
        self.counts.spending = Spending::default();
        let mut report = RetestReport::default();
        for i in 0..table.len() {
            if table.entries[i].reproduction.is_some() {
                continue;
            }
            let sequence = table.entries[i].sequence.clone();
            let (mut bound, mut valid) = (0, 0);
            for _ in 0..self.config.retests {
                // A setup that fails is drawn again, a few times at most;
                // a re-test that never got a setup does not count either way.
                for attempt in 0..=MAX_REDRAWS {
                    self.new_placement(env)?;
                    let (d, _) = self.step(env, ACTIONS[0], Phase::Test)?;
                    let lost = self.counts.sessions_lost;
                    if d.usable_after(ACTIONS[0]) {
                        let result = self.run_from_here(env, &sequence)?;
                        if self.counts.sessions_lost != lost {
                            // Neither for nor against: the world went away.
                            report.redrawn += 1;
                            continue;
                        }
                        valid += 1;
                        report.runs += 1;
                        if result.is_some_and(|j| j.bound()) {
                            bound += 1;
                        }
                        break;
                    }
                    if attempt < MAX_REDRAWS {
                        report.redrawn += 1;
                    } else {
                        report.abandoned += 1;
                    }
                }
            }
            table.entries[i].reproduction = Some((bound, valid));
        }
        report.spending = std::mem::take(&mut self.counts.spending);
        // Re-tests are reported apart: the learner's own counters stay
        // (but a lost session is one whoever lost it).
        let lost = self.counts.sessions_lost;
        self.counts = saved;
        self.counts.sessions_lost = lost;
        report.sim_seconds = env.sim_time() - start;
        Ok(report)
    }

    /// Runs `sequence` from the world as it is: the judgement of its last
    /// behavior, or `None` when the object left reach on the way.
    fn run_from_here(
        &mut self,
        env: &mut dyn Env,
        sequence: &[Behavior],
    ) -> Result<Option<Judgement>, EnvError> {
        let mut last = None;
        for &b in sequence {
            let (d, j) = self.step(env, b, Phase::Test)?;
            if d.out_of_reach || d.session_lost {
                return Ok(None);
            }
            last = Some(j);
        }
        Ok(last)
    }
}

fn refs(d: &StepData) -> Vec<&[f32]> {
    d.samples.iter().map(|s| s.as_slice()).collect()
}

#[cfg(test)]
pub(crate) mod tests;
