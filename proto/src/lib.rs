//! The gRPC API of binding-affordances (`affordance.v1`), compiled for Rust.
//!
//! This crate is empty for now: the world it will serve lives in
//! `sim-server`, as a library.
