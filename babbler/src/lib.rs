//! The babbler: perception (body frames, invariants), the history and
//! test-sequence learner, and the affordance table.
//!
//! This crate is empty for now: the simulated world it will explore lives in
//! `sim-server`.
