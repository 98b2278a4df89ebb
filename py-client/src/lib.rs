//! The native half of the Python package `binding_affordances`: a blocking
//! client of the gRPC simulator (`binding_affordances._core.Client`) that owns
//! its tokio runtime and tonic channel, can start a server embedded in the
//! process, releases the GIL while it waits, and judges every behavior with
//! the babbler's perception, so Python and Rust agree on binding by
//! construction. The `gymnasium.Env` itself is Python (`python/`).

mod client;
mod errors;

use pyo3::prelude::*;

/// The extension module `binding_affordances._core`.
#[pymodule]
mod _core {
    #[pymodule_export]
    use super::client::Client;
    #[pymodule_export]
    use super::client::bench_rust_steps;
}
