//! The Python client (`binding_affordances`, a `gymnasium.Env` over the
//! simulation server).
//!
//! This crate is empty for now: the simulated world it will wrap lives in
//! `sim-server`.
