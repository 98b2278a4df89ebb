use super::*;
use crate::perception::Layout;
use affordance_world::{BehaviorKind, parse_sequence};

#[test]
fn windows_grow_from_the_last_behavior_and_stop_at_the_history_or_max_len() {
    let h = parse_sequence("b0(+20) b3(0) b7 b4(+20) b0(-20)").unwrap();
    let w = test_windows(&h, 4);
    assert_eq!(w.len(), 4);
    assert_eq!(w[0], &h[4..]);
    assert_eq!(w[1], &h[3..]);
    assert_eq!(w[3], &h[1..]);
    assert_eq!(test_windows(&h[..2], 4).len(), 2);
    assert!(test_windows(&[], 4).is_empty());
}

/// A toy world: the object "binds" (moves with a still frame) on
/// lift-arm when the two behaviors before it since h0 were
/// touch-object(0) and close-gripper.
pub(crate) struct Toy {
    since_h0: Vec<Behavior>,
    time: f64,
    pub(crate) placements: u32,
    /// Every this many h0s fails (0: none does).
    fail_h0_every: u32,
    h0s: u32,
    /// The most behaviors run since an h0.
    longest: usize,
}

impl Toy {
    pub(crate) fn new(fail_h0_every: u32) -> Self {
        Toy {
            since_h0: Vec::new(),
            time: 0.0,
            placements: 0,
            fail_h0_every,
            h0s: 0,
            longest: 0,
        }
    }
}

fn sample(x: f32) -> Vec<f32> {
    let mut v = vec![0.0f32; 149];
    // Frame markers 0, 1, 2 at the origin, +x, +y; corner 0 at x.
    v[3] = 1.0;
    v[7] = 1.0;
    v[77] = x;
    v
}

impl Env for Toy {
    fn step(&mut self, b: Behavior) -> Result<StepData, EnvError> {
        self.time += 1.0;
        let mut outcome = Outcome::Completed;
        if b.kind == BehaviorKind::ResetRobot {
            self.since_h0.clear();
            self.h0s += 1;
            if self.fail_h0_every > 0 && self.h0s.is_multiple_of(self.fail_h0_every) {
                outcome = Outcome::Blocked;
            }
        } else {
            self.since_h0.push(b);
            self.longest = self.longest.max(self.since_h0.len());
        }
        let n = self.since_h0.len();
        let grasped = n >= 3
            && self.since_h0[n - 3].to_string() == "touch-object(0)"
            && self.since_h0[n - 2].kind == BehaviorKind::CloseGripper
            && b.kind == BehaviorKind::LiftArm;
        // Bound: frame and corner move 10 cm together; otherwise still.
        let samples = if grasped {
            let mut moved = sample(0.1);
            for m in [0, 3, 6] {
                moved[m] += 0.1;
            }
            vec![sample(0.0), moved]
        } else {
            vec![sample(0.0), sample(0.0)]
        };
        let mut samples = samples;
        // The hand stays on the object once it touched it (tactile 1 N).
        if self
            .since_h0
            .iter()
            .any(|b| b.kind == BehaviorKind::TouchObject)
        {
            for s in &mut samples {
                s[69] = 1.0;
            }
        }
        Ok(StepData {
            samples,
            corner_count: 1,
            out_of_reach: false,
            outcome: Some(outcome),
            session_lost: false,
        })
    }
    fn new_placement(&mut self) -> Result<(), EnvError> {
        self.placements += 1;
        self.time += 0.5;
        Ok(())
    }
    fn sim_time(&self) -> f64 {
        self.time
    }
}

/// Perception of the toy's one frame, `wrist`, on markers 0, 1, 2.
pub(crate) fn toy_perception() -> Perception {
    Perception::new(Layout {
        markers_offset: 0,
        corners_offset: 77,
        touch: Some((69, 5)),
        frames: vec![("wrist".into(), [0, 1, 2])],
    })
}

/// The toy runs' settings: seed 5, 20,000 simulated s, 3 re-tests.
fn toy_config(strategy: Strategy) -> LearnerConfig {
    LearnerConfig {
        seed: 5,
        budget: 20_000.0,
        max_len: 4,
        retests: 3,
        excursion: DEFAULT_EXCURSION,
        strategy,
        parameters: Default::default(),
    }
}

/// A toy run under `strategy` (see [`toy_config`]): its counters and table.
fn toy_run(strategy: Strategy) -> (Counts, Table) {
    let perception = toy_perception();
    let mut learner = Learner::new(toy_config(strategy), &perception, Counts::default());
    let mut table = Table::new(vec!["wrist".into()]);
    learner
        .learn(&mut Toy::new(0), &mut table, &mut |_, _, _| {})
        .unwrap();
    (learner.counts, table)
}

#[test]
fn the_prerequisite_strategy_starts_excursions_with_the_candidates_opening_pairs() {
    let (random, random_table) = toy_run(Strategy::default());
    let (counts, table) = toy_run(Strategy::named("prerequisite").unwrap());
    let p = &counts
        .walk
        .state_as::<crate::strategy::prerequisite::PrerequisiteReport>()
        .unwrap();
    // One candidate, so the bias is 1 / (1 + 5) once it is found.
    assert_eq!(table.entries.len(), 1);
    assert!(
        (p.bias - 1.0 / (1.0 + PREREQUISITE_PRIOR)).abs() < 1e-12,
        "{p:?}"
    );
    // Its opening pair, and only it, started excursions: about a sixth
    // of those after it was found.
    assert_eq!(
        p.openings.keys().collect::<Vec<_>>(),
        ["touch-object(0) close-gripper"]
    );
    assert!(
        p.with_evidence > 500 && p.with_evidence < p.excursions,
        "{p:?}"
    );
    let share = p.biased as f64 / p.with_evidence as f64;
    assert!(share > 0.12 && share < 0.22, "{p:?}");
    // Each such excursion is one binding lift away: found more often.
    let found = |t: &Table| t.entries[0].times_found;
    assert!(
        found(&table) > found(&random_table),
        "{} vs {}",
        found(&table),
        found(&random_table)
    );
    // Under random, nothing is kept.
    assert_eq!(random.walk.state(), None);
}

#[test]
fn the_progress_strategy_draws_where_the_outcome_is_being_learned() {
    use crate::strategy::progress::{Context, RANDOM_SHARE};
    let (counts, table) = toy_run(Strategy::named("progress").unwrap());
    assert_eq!(table.entries.len(), 1);
    assert_eq!(
        table.entries[0].text(),
        "touch-object(0) close-gripper lift-arm(+20)"
    );
    let m = &counts
        .walk
        .state_as::<crate::strategy::progress::ProgressModel>()
        .unwrap();
    let choices = m.random_choices + m.untried_choices + m.progress_choices;
    let tries: u64 = m
        .regions
        .iter()
        .map(|r| r.outcomes.iter().map(|&n| u64::from(n)).sum::<u64>())
        .sum();
    // Every babbled behavior was chosen by the model and observed.
    assert_eq!(tries, choices);
    let random = m.random_choices as f64 / choices as f64;
    assert!((random - RANDOM_SHARE).abs() < 0.05, "{random}");
    // Every region of a context the walk reached was tried.
    assert!(m.untried_choices >= 13, "{}", m.untried_choices);
    // With the gripper closed on the object, only lift-arm's outcome is
    // uncertain (it binds after touch-object(0), not after ±10): it is
    // drawn there more than a uniform draw's 1 in 13, and its
    // bindings are what the model saw.
    let context = Context {
        closed: true,
        touching: true,
    };
    let at = |name: &str| {
        m.regions
            .iter()
            .find(|r| r.action == name && r.context == "closed, touching")
            .unwrap()
    };
    let all: u32 = m
        .regions
        .iter()
        .filter(|r| r.context == "closed, touching")
        .map(|r| r.outcomes.iter().sum::<u32>())
        .sum();
    let lift = at("lift-arm(+20)").outcomes.iter().sum::<u32>();
    assert!(
        f64::from(lift) / f64::from(all) > 1.5 / 13.0,
        "lift-arm {lift} of {all} in {context:?}"
    );
    assert!(at("lift-arm(+20)").outcomes[2] > 0);
    assert_eq!(at("rotate-arm(+20)").outcomes[2], 0);
    // Under random, no model is kept (and no number drawn for it).
    assert!(toy_run(Strategy::default()).0.walk.state().is_none());
}

#[test]
fn the_learner_finds_the_shortest_reproducing_sequence_and_counts_repeats() {
    let perception = toy_perception();
    let config = toy_config(Strategy::default());
    let mut env = Toy::new(0);
    let mut learner = Learner::new(config, &perception, Counts::default());
    let mut table = Table::new(vec!["wrist".into()]);
    learner
        .learn(&mut env, &mut table, &mut |_, _, _| {})
        .unwrap();
    assert!(learner.counts.used >= 20_000.0);
    assert_eq!(learner.counts.walk, Default::default());
    let texts: Vec<String> = table.entries.iter().map(|e| e.text()).collect();
    // Every binding needs the grasp before the lift: the shortest
    // reproducing sequence is exactly those three.
    assert_eq!(texts, ["touch-object(0) close-gripper lift-arm(+20)"]);
    assert!(table.entries[0].times_found > 1, "found only once");
    // Excursions: never more than 6 behaviors after an h0.
    assert_eq!(env.longest, DEFAULT_EXCURSION);
    assert_eq!(learner.counts.h0_failures, 0);
    // The first binding came from babbling, before any test.
    let first = learner.counts.first_binding.expect("a binding was seen");
    assert!(first >= 4 && first <= learner.counts.behaviors, "{first}");
    let used = learner.counts.used;
    let report = learner.retest(&mut env, &mut table).unwrap();
    assert!(report.sim_seconds > 0.0);
    assert_eq!(report.runs, 3);
    assert_eq!(report.redrawn, 0);
    assert_eq!(
        learner.counts.used, used,
        "re-tests are apart from the budget"
    );
    assert_eq!(table.entries[0].reproduction, Some((3, 3)));
}

#[test]
fn a_failed_h0_gets_a_new_placement_and_a_failed_setup_is_drawn_again() {
    let perception = toy_perception();
    let config = LearnerConfig {
        seed: 9,
        budget: 20_000.0,
        max_len: 4,
        retests: 4,
        excursion: 0,
        strategy: Strategy::default(),
        parameters: Default::default(),
    };
    // Every fifth h0 fails: the learner places the object anew each
    // time, and still finds the grasp.
    let mut env = Toy::new(5);
    let mut learner = Learner::new(config, &perception, Counts::default());
    let mut table = Table::new(vec!["wrist".into()]);
    learner
        .learn(&mut env, &mut table, &mut |_, _, _| {})
        .unwrap();
    let c = &learner.counts;
    assert!(c.h0_failures >= 3, "{c:?}");
    assert!(c.restarts >= c.h0_failures, "{c:?}");
    assert!(
        table
            .entries
            .iter()
            .any(|e| e.text() == "touch-object(0) close-gripper lift-arm(+20)")
    );
    // Unbounded excursions: walks run long between bindings.
    assert!(env.longest > DEFAULT_EXCURSION, "{}", env.longest);
    // A re-test whose h0 fails is drawn again and does not count
    // against the rate.
    let report = learner.retest(&mut env, &mut table).unwrap();
    assert!(report.redrawn > 0, "{report:?}");
    assert_eq!(report.abandoned, 0);
    let grasp = table
        .entries
        .iter()
        .find(|e| e.text() == "touch-object(0) close-gripper lift-arm(+20)")
        .unwrap();
    assert_eq!(grasp.reproduction, Some((4, 4)));
    assert!(table.is_reliable(grasp));
}

#[test]
fn with_a_prior_half_the_excursions_start_where_a_carried_over_entry_failed() {
    let perception = toy_perception();
    let mut learner = Learner::new(
        toy_config(Strategy::default()),
        &perception,
        Counts::default(),
    );
    let mut table = Table::new(vec!["wrist".into()]);
    let prior: Vec<(Vec<Behavior>, String)> = [
        "touch-object(+10) close-gripper lift-arm(+20)",
        "touch-object(0) close-gripper lift-arm(+20)",
    ]
    .iter()
    .map(|s| (parse_sequence(s).unwrap(), "stick".to_string()))
    .collect();
    let mut env = Toy::new(0);
    learner
        .carry_over(&mut env, &mut table, &prior, &mut |_, _, _| {})
        .unwrap();
    // The toy binds after touch-object(0) only: the first fails, the second
    // is reliable; only the first is aimed at, through its touch.
    assert_eq!(table.reliable().count(), 1);
    let aims = aim_openings(&table);
    assert_eq!(aims, [parse_sequence("touch-object(+10)").unwrap()]);
    let carried = learner.counts.aim.carried_over;
    // One run of the failed entry, three of the reliable one.
    assert_eq!(carried.count, 4, "{carried:?}");
    assert!(carried.seconds > 0.0 && carried.seconds <= learner.counts.used);
    learner
        .learn(&mut env, &mut table, &mut |_, _, _| {})
        .unwrap();
    let a = &learner.counts.aim;
    assert_eq!(a.aims, ["touch-object(+10)"]);
    assert_eq!(a.openings.keys().collect::<Vec<_>>(), ["touch-object(+10)"]);
    let share = a.aimed as f64 / a.excursions as f64;
    assert!(a.excursions > 500 && share > 0.45 && share < 0.55, "{a:?}");
    assert!(a.aimed_babbling.count >= a.aimed, "{a:?}");
    assert!(a.aimed_babbling.seconds < learner.counts.spending.babbling.seconds);
    // Without a prior, nothing is aimed at.
    let (plain, _) = toy_run(Strategy::default());
    assert_eq!(plain.aim, Default::default());
}
