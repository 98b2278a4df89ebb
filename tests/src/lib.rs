//! End-to-end tests across the components; the tests are in `tests/`.
//!
//! The world's own physics tests live beside it, in `sim-server/tests/`.
