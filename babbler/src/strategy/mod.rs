//! How the random walk chooses its behaviors (`learn --strategy`).
//!
//! A strategy is a [`Choose`]: at the start of an excursion from h0 it may
//! name behaviors to open with, and after that it draws each exploratory
//! action and hears what the action led to. Its state is its own, written
//! into checkpoints and tables under its name (serde) so that a resumed run
//! goes on with it. [`STRATEGIES`] is the one list of them: a new strategy
//! is a module of this folder and a line there.
//!
//! The learner keeps everything else: the excursions, the tests, the
//! parameters of the behaviors, the aimed openings of `--prior`.

use std::fmt;

use affordance_world::{ACTIONS, Behavior, BehaviorKind};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::perception::Judgement;
use crate::table::Table;

pub mod prerequisite;
pub mod progress;
pub mod random;

/// Every strategy, the paper's first (the default).
pub static STRATEGIES: &[Registered] = &[
    random::REGISTERED,
    prerequisite::REGISTERED,
    progress::REGISTERED,
];

/// How a strategy starts: afresh (`None`), or from the state a checkpoint
/// kept; an error names what in that state is wrong.
pub type Start = fn(Option<&serde_json::Value>) -> Result<Box<dyn Choose>, String>;

/// A strategy's name and how to start it.
pub struct Registered {
    /// The name typed on the command line and written in files.
    pub name: &'static str,
    /// Starts it.
    pub start: Start,
}

/// The choices a strategy makes; see the module's documentation.
pub trait Choose: CloneChoose + Send {
    /// At the start of an excursion from h0 (when `--prior` did not aim
    /// it): behaviors to run first, first first; empty for none.
    fn opening(&mut self, table: &Table, rng: &mut ChaCha8Rng) -> Vec<Behavior>;
    /// The next exploratory action in `context`: its index in [`ACTIONS`]
    /// (1..=13; h0 is never drawn).
    fn action(&mut self, context: Context, rng: &mut ChaCha8Rng) -> usize;
    /// What the action it drew (`action`, an index in [`ACTIONS`]) led to
    /// in `context`.
    fn observe(&mut self, context: Context, action: usize, judgement: &Judgement);
    /// Its state, as checkpoints and tables keep it under the strategy's
    /// name (`None`: nothing to keep).
    fn state(&self) -> Option<serde_json::Value>;
}

/// A boxed strategy's copy (blanket-implemented for every `Clone` one).
pub trait CloneChoose {
    /// A copy, boxed.
    fn clone_box(&self) -> Box<dyn Choose>;
}

impl<T: Choose + Clone + 'static> CloneChoose for T {
    fn clone_box(&self) -> Box<dyn Choose> {
        Box::new(self.clone())
    }
}

/// The state of a strategy read back from a file, or an error naming it.
pub fn state_from<T: serde::de::DeserializeOwned>(
    name: &str,
    saved: &serde_json::Value,
) -> Result<T, String> {
    serde_json::from_value(saved.clone()).map_err(|e| format!("the {name} strategy's state: {e}"))
}

/// A strategy, by its entry in [`STRATEGIES`]; typed wherever it travels
/// (arguments, settings, study files), written as its name.
#[derive(Clone, Copy)]
pub struct Strategy(&'static Registered);

impl Strategy {
    /// The strategy called `name`.
    pub fn named(name: &str) -> Result<Strategy, String> {
        STRATEGIES
            .iter()
            .find(|r| r.name == name)
            .map(Strategy)
            .ok_or_else(|| {
                let names: Vec<&str> = STRATEGIES.iter().map(|r| r.name).collect();
                format!(
                    "unknown strategy {name:?}: expected one of {}",
                    names.join(", ")
                )
            })
    }

    /// Every strategy, in [`STRATEGIES`]' order.
    pub fn all() -> impl Iterator<Item = Strategy> {
        STRATEGIES.iter().map(Strategy)
    }

    /// The name typed on the command line.
    pub fn name(self) -> &'static str {
        self.0.name
    }

    /// The strategy at work, afresh or from a kept state.
    pub fn start(self, saved: Option<&serde_json::Value>) -> Result<Walk, String> {
        Ok(Walk {
            strategy: self,
            choose: (self.0.start)(saved)?,
        })
    }
}

impl Default for Strategy {
    /// The paper's: every exploratory behavior drawn uniformly.
    fn default() -> Self {
        Strategy(&STRATEGIES[0])
    }
}

impl PartialEq for Strategy {
    fn eq(&self, other: &Self) -> bool {
        self.name() == other.name()
    }
}

impl Eq for Strategy {}

impl PartialOrd for Strategy {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Strategy {
    /// By name, as the study's files sort their runs.
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.name().cmp(other.name())
    }
}

impl fmt::Debug for Strategy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl fmt::Display for Strategy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Strategy {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Strategy::named(s)
    }
}

impl Serialize for Strategy {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for Strategy {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        Strategy::named(&name).map_err(serde::de::Error::custom)
    }
}

/// A strategy at work: which one, and its state. The learner's counters
/// carry it, so that a checkpoint holds it and a resumed run goes on.
pub struct Walk {
    strategy: Strategy,
    choose: Box<dyn Choose>,
}

impl Walk {
    /// Which strategy.
    pub fn strategy(&self) -> Strategy {
        self.strategy
    }

    /// Its state, as [`Choose::state`].
    pub fn state(&self) -> Option<serde_json::Value> {
        self.choose.state()
    }

    /// Its state read as `T`, when it keeps one of that type.
    pub fn state_as<T: serde::de::DeserializeOwned>(&self) -> Option<T> {
        self.state().and_then(|v| serde_json::from_value(v).ok())
    }

    /// As [`Choose::opening`].
    pub fn opening(&mut self, table: &Table, rng: &mut ChaCha8Rng) -> Vec<Behavior> {
        self.choose.opening(table, rng)
    }

    /// As [`Choose::action`].
    pub fn action(&mut self, context: Context, rng: &mut ChaCha8Rng) -> usize {
        self.choose.action(context, rng)
    }

    /// As [`Choose::observe`].
    pub fn observe(&mut self, context: Context, action: usize, judgement: &Judgement) {
        self.choose.observe(context, action, judgement);
    }
}

impl Default for Walk {
    /// The default strategy, afresh.
    fn default() -> Self {
        Strategy::default()
            .start(None)
            .expect("every strategy starts afresh")
    }
}

impl Clone for Walk {
    fn clone(&self) -> Self {
        Walk {
            strategy: self.strategy,
            choose: self.choose.clone_box(),
        }
    }
}

impl PartialEq for Walk {
    fn eq(&self, other: &Self) -> bool {
        self.strategy == other.strategy && self.state() == other.state()
    }
}

impl fmt::Debug for Walk {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Walk")
            .field("strategy", &self.strategy)
            .field("state", &self.state())
            .finish()
    }
}

/// Where the walk is when a strategy chooses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Context {
    /// The gripper was last closed (h0 and open-gripper open it).
    pub closed: bool,
    /// A tactile sensor read more than
    /// [`TOUCH_N`](crate::learner::TOUCH_N) at the end of the last behavior.
    pub touching: bool,
}

impl Context {
    /// After h0: open, not touching.
    pub const START: Context = Context {
        closed: false,
        touching: false,
    };

    /// The context after `b`, which ended `touching` or not.
    pub fn after(self, b: Behavior, touching: bool) -> Context {
        let closed = match b.kind {
            BehaviorKind::CloseGripper => true,
            BehaviorKind::OpenGripper | BehaviorKind::ResetRobot => false,
            _ => self.closed,
        };
        Context { closed, touching }
    }
}

/// The first exploratory action's index in [`ACTIONS`] (h0 is 0).
pub const FIRST_EXPLORATORY: usize = 1;

/// The exploratory actions' indices in [`ACTIONS`].
pub fn exploratory() -> std::ops::Range<usize> {
    FIRST_EXPLORATORY..ACTIONS.len()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_strategy_is_found_by_its_name_and_written_as_it() {
        let names: Vec<&str> = Strategy::all().map(Strategy::name).collect();
        assert_eq!(names, ["random", "prerequisite", "progress"]);
        for s in Strategy::all() {
            assert_eq!(s.name().parse::<Strategy>().unwrap(), s);
            let json = serde_json::to_string(&s).unwrap();
            assert_eq!(json, format!("\"{}\"", s.name()));
            assert_eq!(serde_json::from_str::<Strategy>(&json).unwrap(), s);
            // Afresh, and again from the state it keeps.
            let walk = s.start(None).unwrap();
            let again = s.start(walk.state().as_ref()).unwrap();
            assert_eq!(walk, again);
        }
        assert_eq!(Strategy::default().name(), "random");
        let e = "greedy".parse::<Strategy>().unwrap_err();
        assert!(e.contains("random, prerequisite, progress"), "{e}");
        assert!(serde_json::from_str::<Strategy>("\"greedy\"").is_err());
    }

    #[test]
    fn the_context_follows_the_gripper_and_the_touch() {
        let close = ACTIONS[13];
        let open = ACTIONS[12];
        let c = Context::START.after(close, true);
        assert!(c.closed && c.touching);
        let c = c.after(ACTIONS[1], false);
        assert!(c.closed && !c.touching);
        assert!(!c.after(open, false).closed);
        assert!(!c.after(ACTIONS[0], false).closed);
    }
}
