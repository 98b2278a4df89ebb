//! End-to-end tests across the components.
//!
//! The world's own physics tests live beside it, in `sim-server/tests/`;
//! this crate will hold the tests that cross the network.
