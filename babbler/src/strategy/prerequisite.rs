//! The `prerequisite` strategy: the pairs of behaviors that the candidates
//! found so far start with (touch-object then close-gripper, touch-object
//! then open-gripper) open an excursion from h0 with a probability that
//! grows with the evidence, n / (n + [`PREREQUISITE_PRIOR`]) for n such
//! candidates; the rest of the walk is the paper's.

use std::collections::BTreeMap;

use affordance_world::Behavior;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::{Choose, Context, Registered};
use crate::perception::Judgement;
use crate::table::Table;

/// Its entry in [`super::STRATEGIES`].
pub const REGISTERED: Registered = Registered {
    name: "prerequisite",
    start: |saved| {
        let report = match saved {
            Some(v) => super::state_from("prerequisite", v)?,
            None => PrerequisiteReport::default(),
        };
        Ok(Box::new(Prerequisite { report }))
    },
};

/// The weight of "no evidence" in the bias: with n candidates, an
/// excursion starts with one of their pairs with probability n / (n + this).
pub const PREREQUISITE_PRIOR: f64 = 5.0;

/// The strategy; its state is what it did.
#[derive(Clone, Debug, Default)]
pub struct Prerequisite {
    /// What it did so far.
    pub report: PrerequisiteReport,
}

/// What the `prerequisite` strategy did: how often an excursion started
/// with an opening pair of the candidates so far, which, and the bias at
/// the last excursion.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PrerequisiteReport {
    /// Excursions from h0.
    pub excursions: u64,
    /// Of those, the ones with candidates to open with.
    #[serde(default)]
    pub with_evidence: u64,
    /// Of those, the ones the strategy started.
    pub biased: u64,
    /// The probability of starting one at the last excursion.
    pub bias: f64,
    /// How often each opening pair started one.
    pub openings: BTreeMap<String, u64>,
}

/// The opening pairs of `table`'s candidates of two behaviors or more
/// (their first two) and how many candidates open with each, most common
/// first. A carried-over sequence that did not bind here is no evidence.
pub fn opening_pairs(table: &Table) -> Vec<([Behavior; 2], usize)> {
    let mut pairs: Vec<([Behavior; 2], usize)> = Vec::new();
    for e in &table.entries {
        if matches!(e.reproduction, Some((0, _))) && e.from_prior.is_some() {
            continue;
        }
        if let [a, b, ..] = e.sequence[..] {
            match pairs.iter_mut().find(|(p, _)| *p == [a, b]) {
                Some((_, n)) => *n += 1,
                None => pairs.push(([a, b], 1)),
            }
        }
    }
    pairs.sort_by_key(|p| std::cmp::Reverse(p.1));
    pairs
}

impl Choose for Prerequisite {
    /// An opening pair of the candidates so far (drawn by how many open
    /// with it), with probability n / (n + [`PREREQUISITE_PRIOR`]); else
    /// nothing.
    fn opening(&mut self, table: &Table, rng: &mut ChaCha8Rng) -> Vec<Behavior> {
        let pairs = opening_pairs(table);
        let n: usize = pairs.iter().map(|(_, k)| k).sum();
        let bias = n as f64 / (n as f64 + PREREQUISITE_PRIOR);
        let p = &mut self.report;
        p.excursions += 1;
        p.bias = bias;
        if n == 0 {
            return Vec::new();
        }
        p.with_evidence += 1;
        if rng.random::<f64>() >= bias {
            return Vec::new();
        }
        let mut pick = rng.random_range(0..n);
        for (pair, k) in pairs {
            if pick < k {
                p.biased += 1;
                *p.openings
                    .entry(format!("{} {}", pair[0], pair[1]))
                    .or_insert(0) += 1;
                return pair.to_vec();
            }
            pick -= k;
        }
        Vec::new()
    }

    fn action(&mut self, _: Context, rng: &mut ChaCha8Rng) -> usize {
        rng.random_range(super::exploratory())
    }

    fn observe(&mut self, _: Context, _: usize, _: &Judgement) {}

    fn state(&self) -> Option<serde_json::Value> {
        serde_json::to_value(&self.report).ok()
    }
}
