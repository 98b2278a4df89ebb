//! The babbler: perception (body frames, invariants), the history and
//! test-sequence learner of the paper, and the affordance table.
//!
//! `perception`, `learner`, `budget` and `table` know nothing of the network; `client`
//! is the learner's environment over a `sim-server` session; `plots` draws
//! what a run found, `video` writes GIFs of sequences.

pub mod benchmark;
pub mod budget;
pub mod client;
#[cfg(feature = "cli")]
pub mod experiment;
pub mod findings;
pub mod learner;
pub mod likeness;
pub mod local;
pub mod map;
pub mod parameters;
pub mod perception;
#[cfg(feature = "cli")]
pub mod plots;
pub mod prior;
pub mod report;
pub mod results;
pub mod shape;
pub mod strategy;
pub mod study;
pub mod table;
#[cfg(feature = "cli")]
pub mod video;
