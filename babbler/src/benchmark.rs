//! The affordance-discovery benchmark's scoring: what an agent discovered,
//! judged the way the paper judges the babbler, from the behaviors the agent
//! ran (its [`Recording`]) and nothing else.
//!
//! The protocol (`binding_affordances.benchmark`, docs/benchmark.md):
//!
//! 1. **Bindings.** Every behavior of the recording that bound (by the
//!    agent's env, under the recorded detection rule), except reset-robot.
//! 2. **Candidates.** For each, the windows since the last reset-robot (or
//!    the episode's start, where the robot stands as after one) that end in
//!    it — its last behavior, its last two, … up to [`DEFAULT_MAX_LEN`] —
//!    are replayed shortest first, each from a fresh placement and h0 (the
//!    babbler's own tests start from h0 where the world was left; the
//!    benchmark's do not depend on where an agent left the object); the
//!    first whose last behavior binds again is the binding's candidate. A binding whose windows were all tried before
//!    (the same last behaviors since reset-robot) takes the first try's
//!    result: an agent that repeats a binding is not scored more for it.
//! 3. **Reliability.** Each distinct candidate is replayed
//!    [`DEFAULT_RETESTS`] times more from fresh placements and h0; those
//!    that bind in at least [`crate::table::DEFAULT_MIN_REPRODUCTION`] of
//!    them are the discovered affordances, and the findings of docs/babbler.md are
//!    checked on them.
//!
//! Every replay is outside the agent's budget and reported apart. The
//! placements come from one session created with the evaluation seed, in
//! the order the bindings come in the recording, so a recording scored
//! twice with one evaluation seed scores the same, bit for bit.

use std::collections::HashMap;

use affordance_world::behavior::format_sequence;
use affordance_world::{Behavior, BehaviorKind, parse_sequence};
use serde::{Deserialize, Serialize};

use crate::budget::{Counts, RetestReport};
use crate::findings::{self, RunFinding};
use crate::learner::{Env, EnvError, Learner, LearnerConfig, test_windows};
use crate::perception::{Judgement, Perception};
use crate::table::{DEFAULT_MIN_REPRODUCTION, Table};

/// The longest window replayed, in behaviors after h0 (docs/babbler.md's default).
pub const DEFAULT_MAX_LEN: usize = 4;
/// Replays of each candidate from fresh placements (docs/babbler.md's default).
pub const DEFAULT_RETESTS: u32 = 5;
/// The published evaluation seeds: run `r` of a benchmark is scored with
/// `EVALUATION_SEEDS[r % len]`.
pub const EVALUATION_SEEDS: [u64; 5] = [2005, 2006, 2007, 2008, 2009];
/// A window whose h0 does not complete is drawn again at most this often.
const MAX_REDRAWS: u32 = 5;

/// One behavior an agent ran.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RecordedBehavior {
    /// Its canonical text (`info["behavior"]`).
    pub behavior: String,
    /// Whether it bound, by the agent's env.
    pub bound: bool,
    /// The budget's clock after it: simulated seconds the agent had used.
    pub sim_seconds: f64,
}

/// What an agent did with its budget on one object: its episodes, each from
/// a fresh placement with the robot at its start posture.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Recording {
    /// The object's name.
    pub object: String,
    /// The agent, in words (for the report).
    #[serde(default)]
    pub agent: String,
    /// The agent's own seed (for the report).
    #[serde(default)]
    pub seed: Option<u64>,
    /// The budget, simulated seconds.
    pub budget_sim_seconds: f64,
    /// The detection rule of the agent's env.
    #[serde(default = "paper")]
    pub detect: String,
    /// Its I2 threshold (the rule `follow`).
    #[serde(default = "default_i2")]
    pub i2_threshold: f64,
    /// The episodes, in order.
    pub episodes: Vec<Vec<RecordedBehavior>>,
}

fn paper() -> String {
    "paper".into()
}

fn default_i2() -> f64 {
    crate::perception::DEFAULT_I2_THRESHOLD
}

/// How a recording is scored.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Protocol {
    /// The evaluation seed: the scoring session's placements.
    pub evaluation_seed: u64,
    /// Longest window, behaviors after h0.
    pub max_len: usize,
    /// Replays of each candidate.
    pub retests: u32,
    /// The share of them a discovered affordance binds in.
    pub min_reproduction: f64,
}

impl Protocol {
    /// The published protocol with `evaluation_seed`.
    pub fn new(evaluation_seed: u64) -> Self {
        Protocol {
            evaluation_seed,
            max_len: DEFAULT_MAX_LEN,
            retests: DEFAULT_RETESTS,
            min_reproduction: DEFAULT_MIN_REPRODUCTION,
        }
    }
}

/// One candidate and how it replayed.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ScoredSequence {
    /// The sequence after h0, canonical text.
    pub sequence: String,
    /// The budget's clock when the agent first ran the binding it came
    /// from (simulated s).
    pub found_at_sim_seconds: f64,
    /// Bindings of the recording that led to it.
    pub times_found: u32,
    /// I1 per frame (cm) in the replay that made it a candidate.
    pub invariant_cm: Vec<(String, f64)>,
    /// Replays that bound, of those run.
    pub reproduced: u32,
    /// Replays run.
    pub replays: u32,
    /// Whether it is a discovered affordance.
    pub reliable: bool,
}

/// What the benchmark says of one recording.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Score {
    /// The object.
    pub object: String,
    /// The agent, as the recording names it.
    pub agent: String,
    /// The agent's seed.
    pub seed: Option<u64>,
    /// How it was scored.
    pub protocol: Protocol,
    /// The agent's behaviors.
    pub behaviors: u64,
    /// The agent's episodes.
    pub episodes: u64,
    /// Simulated minutes the agent used (of its budget).
    pub sim_minutes: f64,
    /// The budget, simulated minutes.
    pub budget_sim_minutes: f64,
    /// Behaviors that bound.
    pub bindings: u64,
    /// Behaviors run up to and including the first that bound.
    pub first_binding_behaviors: Option<u64>,
    /// The budget's clock at the first binding (simulated minutes).
    pub first_binding_sim_minutes: Option<f64>,
    /// Every candidate, in the order found.
    pub candidates: Vec<ScoredSequence>,
    /// Distinct sequences that reproduced reliably.
    pub discovered: usize,
    /// Bindings none of whose windows bound again from h0.
    pub bindings_not_reproduced: u64,
    /// The findings of docs/babbler.md on the discovered sequences.
    pub findings: Vec<RunFinding>,
    /// Discovered sequences whose wrist-frame I1 is at most their arm-frame I1.
    pub wrist_at_most_arm: usize,
    /// Simulated seconds of replays (outside the budget).
    pub replay_sim_seconds: f64,
    /// Replays run (window tests and re-tests), not counting those drawn
    /// again after a failed setup.
    pub replays: u64,
    /// Scoring sessions the server lost (each replay then drawn again from
    /// a new session, whose placements start over: a score with lost
    /// sessions is not the undisturbed one).
    pub sessions_lost: u64,
}

/// A recording that cannot be scored.
#[derive(Debug, thiserror::Error)]
pub enum ScoreError {
    /// A behavior's text, the object or a setting is not valid.
    #[error("{0}")]
    Invalid(String),
    /// The environment failed.
    #[error(transparent)]
    Env(#[from] EnvError),
}

/// Checks `recording` and parses its behaviors.
fn parse(recording: &Recording) -> Result<Vec<Vec<(Behavior, &RecordedBehavior)>>, ScoreError> {
    if !(recording.budget_sim_seconds.is_finite() && recording.budget_sim_seconds > 0.0) {
        return Err(ScoreError::Invalid(format!(
            "budget_sim_seconds {}: give a positive number",
            recording.budget_sim_seconds
        )));
    }
    // The clock never runs back, and nothing runs after the behavior that
    // spent the budget.
    let mut last = f64::NEG_INFINITY;
    let mut spent = false;
    for (e, episode) in recording.episodes.iter().enumerate() {
        for (i, r) in episode.iter().enumerate() {
            if spent {
                return Err(ScoreError::Invalid(format!(
                    "episode {e}, behavior {i}: the budget of {} s was spent before it",
                    recording.budget_sim_seconds
                )));
            }
            if r.sim_seconds < last {
                return Err(ScoreError::Invalid(format!(
                    "episode {e}, behavior {i}: its clock {} s is before the last behavior's {last} s",
                    r.sim_seconds
                )));
            }
            last = r.sim_seconds;
            spent = r.sim_seconds >= recording.budget_sim_seconds;
        }
    }
    recording
        .episodes
        .iter()
        .enumerate()
        .map(|(e, episode)| {
            episode
                .iter()
                .enumerate()
                .map(|(i, r)| match parse_sequence(&r.behavior).as_deref() {
                    Ok([b]) if r.sim_seconds.is_finite() => Ok((*b, r)),
                    _ => Err(ScoreError::Invalid(format!(
                        "episode {e}, behavior {i}: {:?} at {} s is not one behavior with a finite time",
                        r.behavior, r.sim_seconds
                    ))),
                })
                .collect()
        })
        .collect()
}

/// Runs `window` from a fresh placement and h0; the last behavior's
/// judgement (None when the object left reach on the way, or every h0
/// failed).
fn replay(
    env: &mut dyn Env,
    perception: &Perception,
    window: &[Behavior],
    lost: &mut u64,
) -> Result<Option<Judgement>, EnvError> {
    let h0 = Behavior::simple(BehaviorKind::ResetRobot);
    // A session the server lost is drawn again, as a failed setup is (the
    // new session's placements start over, so the score is then not the
    // one an undisturbed scoring gives; `sessions_lost` says so).
    let run = |env: &mut dyn Env| -> Result<Option<Option<Judgement>>, EnvError> {
        env.new_placement()?;
        let d = env.step(h0)?;
        let completed = matches!(d.outcome, Some(affordance_world::Outcome::Completed) | None);
        if d.out_of_reach || !completed {
            return Ok(None);
        }
        let mut last = None;
        for &b in window {
            let d = env.step(b)?;
            if d.out_of_reach {
                return Ok(Some(None));
            }
            let samples: Vec<&[f32]> = d.samples.iter().map(|s| s.as_slice()).collect();
            last = Some(perception.judge(&samples, d.corner_count));
        }
        Ok(Some(last))
    };
    for _ in 0..=MAX_REDRAWS {
        match run(env) {
            Ok(Some(judged)) => return Ok(judged),
            Ok(None) => {}
            Err(EnvError::SessionLost(_)) => *lost += 1,
            Err(e) => return Err(e),
        }
    }
    Ok(None)
}

/// Scores `recording` on `env` (a session of the recording's object whose
/// placements come from the evaluation seed) with `perception` (the
/// recording's detection rule).
pub fn score(
    env: &mut dyn Env,
    perception: &Perception,
    frames: &[String],
    recording: &Recording,
    protocol: &Protocol,
) -> Result<Score, ScoreError> {
    if protocol.max_len == 0 || protocol.retests == 0 {
        return Err(ScoreError::Invalid(
            "max_len and retests must be at least 1".into(),
        ));
    }
    let episodes = parse(recording)?;
    let start = env.sim_time();
    let mut table = Table::new(frames.to_vec());
    table.min_reproduction = protocol.min_reproduction;
    // Window contexts already tried (by their text): the candidate they
    // gave, if any.
    let mut tried: HashMap<String, Option<usize>> = HashMap::new();
    let (mut behaviors, mut bindings, mut not_reproduced, mut replays) = (0u64, 0u64, 0u64, 0u64);
    let mut lost = 0u64;
    let mut first: Option<(u64, f64)> = None;
    for episode in &episodes {
        let mut since_h0: Vec<Behavior> = Vec::new();
        for &(b, r) in episode {
            behaviors += 1;
            if b.kind == BehaviorKind::ResetRobot {
                since_h0.clear();
                continue;
            }
            since_h0.push(b);
            if !r.bound {
                continue;
            }
            bindings += 1;
            first.get_or_insert((behaviors, r.sim_seconds));
            let context = since_h0[since_h0.len().saturating_sub(protocol.max_len)..].to_vec();
            let key = format_sequence(&context);
            let found = match tried.get(&key) {
                Some(&found) => found,
                None => {
                    let mut found = None;
                    for window in test_windows(&context, protocol.max_len) {
                        replays += 1;
                        if let Some(j) = replay(env, perception, window, &mut lost)?
                            && j.bound()
                        {
                            table.record(window, &j, r.sim_seconds);
                            found = table.entries.iter().position(|e| e.sequence == window);
                            // Counted below, once per binding.
                            if let Some(i) = found {
                                table.entries[i].times_found -= 1;
                            }
                            break;
                        }
                    }
                    tried.insert(key, found);
                    found
                }
            };
            match found {
                Some(i) => table.entries[i].times_found += 1,
                None => not_reproduced += 1,
            }
        }
    }
    let config = LearnerConfig {
        seed: protocol.evaluation_seed,
        budget: 0.0,
        max_len: protocol.max_len,
        retests: protocol.retests,
        excursion: 0,
        strategy: Default::default(),
        parameters: Default::default(),
    };
    let mut learner = Learner::new(config, perception, Counts::default());
    let retested: RetestReport = learner.retest(env, &mut table)?;
    replays += retested.runs;
    lost += learner.counts.sessions_lost;
    let wrist_at_most_arm = table.count_at_most("wrist", "arm");
    let reliable: Vec<_> = table.reliable().collect();
    let found: Vec<(Vec<Behavior>, f64)> = reliable
        .iter()
        .map(|e| (e.sequence.clone(), e.found_at))
        .collect();
    let candidates = scored(&table, frames);
    let used = episodes
        .iter()
        .flatten()
        .map(|(_, r)| r.sim_seconds)
        .fold(0.0, f64::max);
    Ok(Score {
        object: recording.object.clone(),
        agent: recording.agent.clone(),
        seed: recording.seed,
        protocol: protocol.clone(),
        behaviors,
        episodes: episodes.len() as u64,
        sim_minutes: used / 60.0,
        budget_sim_minutes: recording.budget_sim_seconds / 60.0,
        bindings,
        first_binding_behaviors: first.map(|(n, _)| n),
        first_binding_sim_minutes: first.map(|(_, t)| t / 60.0),
        candidates,
        discovered: reliable.len(),
        bindings_not_reproduced: not_reproduced,
        findings: findings::of_entries(&recording.object, &found),
        wrist_at_most_arm,
        replay_sim_seconds: env.sim_time() - start,
        replays,
        sessions_lost: lost,
    })
}

/// Every candidate of `table`, as a score lists it.
fn scored(table: &Table, frames: &[String]) -> Vec<ScoredSequence> {
    table
        .entries
        .iter()
        .map(|e| {
            let (reproduced, replays) = e.reproduction.unwrap_or((0, 0));
            ScoredSequence {
                sequence: format_sequence(&e.sequence),
                found_at_sim_seconds: e.found_at,
                times_found: e.times_found,
                invariant_cm: frames
                    .iter()
                    .cloned()
                    .zip(e.invariants.iter().map(|v| v * 100.0))
                    .collect(),
                reproduced,
                replays,
                reliable: table.is_reliable(e),
            }
        })
        .collect()
}

/// An [`Env`] that records what runs on it, as an agent's [`Recording`]:
/// every behavior with whether it bound (by `perception`) and the clock
/// since the recorder was made; a new placement starts a new episode. It is
/// how the babbler is scored by the benchmark: from the behaviors it ran.
pub struct RecordingEnv<'a> {
    inner: &'a mut dyn Env,
    perception: &'a Perception,
    start: f64,
    /// What ran so far.
    pub recording: Recording,
}

impl<'a> RecordingEnv<'a> {
    /// Records on `inner`; `recording` names the object, the agent and its
    /// budget, its episodes are filled in.
    pub fn new(
        inner: &'a mut dyn Env,
        perception: &'a Perception,
        mut recording: Recording,
    ) -> Self {
        recording.episodes = vec![Vec::new()];
        RecordingEnv {
            start: inner.sim_time(),
            inner,
            perception,
            recording,
        }
    }

    /// The recording up to the behavior that spent the budget (a learner
    /// finishing a test sequence may run past it; an agent's recorder stops
    /// there), without empty episodes.
    pub fn finish(mut self) -> Recording {
        let budget = self.recording.budget_sim_seconds;
        let mut spent = false;
        for episode in &mut self.recording.episodes {
            if spent {
                episode.clear();
                continue;
            }
            if let Some(i) = episode.iter().position(|r| r.sim_seconds >= budget) {
                episode.truncate(i + 1);
                spent = true;
            }
        }
        self.recording.episodes.retain(|e| !e.is_empty());
        self.recording
    }
}

impl Env for RecordingEnv<'_> {
    fn step(&mut self, behavior: Behavior) -> Result<crate::learner::StepData, EnvError> {
        let d = self.inner.step(behavior)?;
        let samples: Vec<&[f32]> = d.samples.iter().map(|s| s.as_slice()).collect();
        let bound = self.perception.judge(&samples, d.corner_count).bound();
        let sim_seconds = self.inner.sim_time() - self.start;
        if let Some(e) = self.recording.episodes.last_mut() {
            e.push(RecordedBehavior {
                behavior: behavior.to_string(),
                bound,
                sim_seconds,
            });
        }
        Ok(d)
    }

    fn new_placement(&mut self) -> Result<(), EnvError> {
        self.inner.new_placement()?;
        if self.recording.episodes.last().is_none_or(|e| !e.is_empty()) {
            self.recording.episodes.push(Vec::new());
        }
        Ok(())
    }

    fn sim_time(&self) -> f64 {
        self.inner.sim_time()
    }
}

/// Runs the babbler (`config`, its budget included) on `env` and returns
/// what it ran as a [`Recording`] for `object`: the babbling and its tests,
/// not its re-tests (which the benchmark's own replays stand in for).
pub fn record_babbler(
    env: &mut dyn Env,
    perception: &Perception,
    frames: &[String],
    object: &str,
    config: LearnerConfig,
) -> Result<Recording, EnvError> {
    let header = Recording {
        object: object.to_string(),
        agent: format!("babbler ({})", config.strategy),
        seed: Some(config.seed),
        budget_sim_seconds: config.budget,
        detect: perception.detect.name().to_string(),
        i2_threshold: perception.i2_threshold,
        episodes: Vec::new(),
    };
    let mut recorder = RecordingEnv::new(env, perception, header);
    let mut table = Table::new(frames.to_vec());
    Learner::new(config, perception, Counts::default()).learn(
        &mut recorder,
        &mut table,
        &mut |_, _, _| {},
    )?;
    Ok(recorder.finish())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learner::tests::{Toy, toy_perception};

    fn rec(episodes: &[&[(&str, bool)]]) -> Recording {
        let mut t = 0.0;
        Recording {
            object: "stick".into(),
            agent: "scripted".into(),
            seed: Some(1),
            budget_sim_seconds: 100.0,
            detect: "paper".into(),
            i2_threshold: 0.5,
            episodes: episodes
                .iter()
                .map(|e| {
                    e.iter()
                        .map(|(b, bound)| {
                            t += 1.0;
                            RecordedBehavior {
                                behavior: b.to_string(),
                                bound: *bound,
                                sim_seconds: t,
                            }
                        })
                        .collect()
                })
                .collect(),
        }
    }

    fn run(r: &Recording) -> Score {
        score(
            &mut Toy::new(0),
            &toy_perception(),
            &["wrist".to_string()],
            r,
            &Protocol::new(EVALUATION_SEEDS[0]),
        )
        .unwrap()
    }

    #[test]
    fn a_binding_is_scored_by_its_shortest_window_that_binds_again_from_h0() {
        // The toy binds on lift-arm after touch-object(0) and close-gripper.
        let r = rec(&[&[
            ("rotate-arm(+20)", false),
            ("touch-object(0)", false),
            ("close-gripper", false),
            ("lift-arm(+20)", true),
            ("reset-robot", false),
            ("touch-object(0)", false),
            ("close-gripper", false),
            ("lift-arm(+20)", true),
        ]]);
        let s = run(&r);
        assert_eq!((s.behaviors, s.bindings, s.discovered), (8, 2, 1));
        assert_eq!(s.candidates.len(), 1);
        let c = &s.candidates[0];
        assert_eq!(c.sequence, "touch-object(0) close-gripper lift-arm(+20)");
        assert_eq!((c.times_found, c.reproduced, c.replays), (2, 5, 5));
        assert_eq!(c.found_at_sim_seconds, 4.0);
        assert_eq!(s.first_binding_behaviors, Some(4));
        assert!(s.replay_sim_seconds > 0.0);
        // Scored twice, the same.
        assert_eq!(run(&r), s);
    }

    #[test]
    fn a_binding_the_world_does_not_repeat_is_not_discovered() {
        // The env said rotate-arm bound; from h0 it never does.
        let s = run(&rec(&[
            &[("rotate-arm(+20)", true)],
            &[("rotate-arm(+20)", true)],
        ]));
        assert_eq!(
            (s.bindings, s.discovered, s.bindings_not_reproduced),
            (2, 0, 2)
        );
        assert!(s.candidates.is_empty());
        // The second binding's windows were tried already: one replay.
        assert_eq!(s.replays, 1);
    }

    #[test]
    fn windows_never_reach_back_past_a_reset_robot() {
        let s = run(&rec(&[&[
            ("touch-object(0)", false),
            ("close-gripper", false),
            ("reset-robot", false),
            ("lift-arm(+20)", true),
        ]]));
        assert_eq!(s.discovered, 0);
    }

    #[test]
    fn the_babbler_recorded_scores_what_it_found() {
        let config = LearnerConfig {
            seed: 5,
            budget: 20_000.0,
            max_len: 4,
            retests: 3,
            excursion: crate::learner::DEFAULT_EXCURSION,
            strategy: Default::default(),
            parameters: Default::default(),
        };
        let p = toy_perception();
        let frames = ["wrist".to_string()];
        let r = record_babbler(&mut Toy::new(0), &p, &frames, "stick", config).unwrap();
        assert!(r.episodes.iter().all(|e| !e.is_empty()));
        // Cut at the behavior that spent the budget.
        let times: Vec<f64> = r.episodes.iter().flatten().map(|b| b.sim_seconds).collect();
        assert!(times[..times.len() - 1].iter().all(|&t| t < 20_000.0));
        assert!(*times.last().unwrap() >= 20_000.0);
        let n: usize = r.episodes.iter().map(Vec::len).sum();
        assert!(n > 100, "{n} behaviors");
        let s = score(&mut Toy::new(0), &p, &frames, &r, &Protocol::new(7)).unwrap();
        assert_eq!(s.behaviors, n as u64);
        assert!(s.bindings > 0);
        assert_eq!(s.discovered, 1, "{:?}", s.candidates);
    }

    #[test]
    fn a_bad_behavior_text_is_refused() {
        let e = score(
            &mut Toy::new(0),
            &toy_perception(),
            &["wrist".to_string()],
            &rec(&[&[("wave", true)]]),
            &Protocol::new(1),
        )
        .unwrap_err();
        assert!(e.to_string().contains("\"wave\""), "{e}");
    }
}
