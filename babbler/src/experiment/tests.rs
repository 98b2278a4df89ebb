//! A run's orchestration on a fake world: the table written, a finished run
//! found done, an interrupted one resumed from its checkpoint, and a
//! checkpoint of other settings refused.

use super::*;
use crate::learner::tests::{Toy, toy_perception};
use crate::learner::{DEFAULT_EXCURSION, EnvError, StepData};

struct Quiet;

impl Progress for Quiet {
    fn position(&self, _: f64) {}
    fn status(&self, _: String) {}
    fn notice(&self, _: &str) {}
    fn finish(&self, _: String) {}
}

/// The toy world that fails for good (the server unreachable) after
/// `left` behaviors.
struct Failing {
    toy: Toy,
    left: u32,
}

impl Env for Failing {
    fn step(&mut self, b: Behavior) -> Result<StepData, EnvError> {
        if self.left == 0 {
            return Err(EnvError::Unavailable("the server went away".into()));
        }
        self.left -= 1;
        self.toy.step(b)
    }
    fn new_placement(&mut self) -> Result<(), EnvError> {
        self.toy.new_placement()
    }
    fn sim_time(&self) -> f64 {
        self.toy.sim_time()
    }
}

fn plan(out: &Path) -> Plan {
    Plan {
        budget_sim_seconds: 20_000.0,
        seed: 5,
        max_len: 4,
        excursion: DEFAULT_EXCURSION,
        retests: 3,
        min_reproduction: crate::table::DEFAULT_MIN_REPRODUCTION,
        detection: Detection {
            detect: Default::default(),
            i2_threshold: crate::perception::DEFAULT_I2_THRESHOLD,
        },
        sample_every: 10,
        out: out.to_path_buf(),
        resume: true,
        repeat: 1,
        prior: None,
        strategy: Strategy::default(),
        parameters: Default::default(),
    }
}

fn run(env: &mut dyn Env, plan: &Plan) -> anyhow::Result<ObjectRun> {
    let perception = toy_perception();
    let spec = affordance_proto::v1::Spec::default();
    let seen = Seen {
        perception: &perception,
        spec: &spec,
        shape: None,
    };
    let this = RunOf {
        name: "stick",
        seed: 5,
        run: 0,
        servers: Vec::new(),
    };
    learn_in(env, &seen, &this, plan, &Quiet)
}

#[test]
fn a_finished_run_is_found_done_and_other_settings_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let first = run(&mut Toy::new(0), &plan(dir.path())).unwrap();
    assert!(first.json.complete);
    assert_eq!(first.json.entries.len(), 1, "{:?}", first.json.entries);
    assert!(dir.path().join("stick.csv").exists());
    // Again: done earlier, nothing run, the same table.
    let mut toy = Toy::new(0);
    let again = run(&mut toy, &plan(dir.path())).unwrap();
    assert_eq!((again.wall, toy.sim_time()), (0.0, 0.0));
    assert_eq!(again.json.entries.len(), 1);
    // Other settings: refused, naming the one that differs.
    let mut other = plan(dir.path());
    other.retests = 4;
    let e = run(&mut Toy::new(0), &other).err().expect("refused");
    assert!(e.downcast_ref::<SettingsMismatch>().is_some(), "{e}");
    assert!(e.to_string().contains("--retests"), "{e}");
}

#[test]
fn an_interrupted_run_resumes_from_its_checkpoint_and_keeps_its_entries() {
    // When the whole run finds its candidate.
    let whole = tempfile::tempdir().unwrap();
    let found = run(&mut Toy::new(0), &plan(whole.path()))
        .unwrap()
        .json
        .entries[0]
        .found_at_sim_seconds;
    let dir = tempfile::tempdir().unwrap();
    let p = plan(dir.path());
    // The server goes away 700 behaviors after that (the toy takes 1 s a
    // behavior): past the candidate and a checkpoint (every 500 behaviors).
    let mut failing = Failing {
        toy: Toy::new(0),
        left: found as u32 + 700,
    };
    let e = run(&mut failing, &p).err().expect("failed");
    assert!(e.to_string().contains("went away"), "{e}");
    let text = std::fs::read_to_string(dir.path().join("stick.json")).unwrap();
    let checkpoint: TableJson = serde_json::from_str(&text).unwrap();
    assert!(!checkpoint.complete);
    assert!(
        checkpoint.behaviors_run as f64 >= found,
        "{}",
        checkpoint.behaviors_run
    );
    let kept: Vec<Vec<String>> = checkpoint
        .entries
        .iter()
        .chain(&checkpoint.candidates)
        .map(|e| e.sequence.clone())
        .collect();
    assert!(!kept.is_empty());
    // Resumed: it spends only what the checkpoint had left of the budget,
    // and loses none of its candidates.
    let mut toy = Toy::new(0);
    let done = run(&mut toy, &p).unwrap();
    assert!(done.json.complete);
    assert!(done.json.behaviors_run > checkpoint.behaviors_run);
    let spent_here = toy.sim_time() - done.json.retesting.sim_seconds;
    let left = p.budget_sim_seconds - checkpoint.sim_seconds;
    assert!(
        (spent_here - left).abs() < 10.0,
        "spent {spent_here} of the {left} simulated s left"
    );
    for s in &kept {
        assert!(
            done.json
                .entries
                .iter()
                .chain(&done.json.candidates)
                .any(|e| &e.sequence == s),
            "{s:?} lost"
        );
    }
}
