//! The `random` strategy, the paper's: every exploratory behavior drawn
//! uniformly, no opening, nothing learned and nothing kept.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::{Choose, Context, Registered};
use crate::perception::Judgement;
use crate::table::Table;
use affordance_world::Behavior;

/// Its entry in [`super::STRATEGIES`].
pub const REGISTERED: Registered = Registered {
    name: "random",
    start: |_| Ok(Box::new(Random)),
};

/// The paper's walk.
#[derive(Clone, Copy, Debug, Default)]
pub struct Random;

impl Choose for Random {
    fn opening(&mut self, _: &Table, _: &mut ChaCha8Rng) -> Vec<Behavior> {
        Vec::new()
    }

    fn action(&mut self, _: Context, rng: &mut ChaCha8Rng) -> usize {
        rng.random_range(super::exploratory())
    }

    fn observe(&mut self, _: Context, _: usize, _: &Judgement) {}

    fn state(&self) -> Option<serde_json::Value> {
        None
    }
}
