//! The native half of the Python package `binding_affordances`: a blocking
//! client of the gRPC simulator (`binding_affordances._core.Client`) that owns
//! its tokio runtime and tonic channel, can start a server embedded in the
//! process, releases the GIL while it waits, and judges every behavior with
//! the babbler's perception, so Python and Rust agree on binding by
//! construction. The `gymnasium.Env` itself is Python (`python/`).

mod benchmark;
mod client;
mod convert;
mod errors;
mod vector;

use pyo3::prelude::*;

/// The extension module `binding_affordances._core`.
#[pymodule]
mod _core {
    #[pymodule_export]
    use super::benchmark::bench_rust_steps;
    #[pymodule_export]
    use super::benchmark::record_babbler;
    #[pymodule_export]
    use super::benchmark::score_recording;
    #[pymodule_export]
    use super::benchmark::wilson_interval;
    #[pymodule_export]
    use super::client::Client;
    #[pymodule_export]
    use super::vector::VectorClient;

    use babbler::perception::{DEFAULT_I2_THRESHOLD, Detect};
    use pyo3::prelude::*;

    /// The world's own tables, so Python names what the server names, and
    /// perception's detection rules and default I2 threshold, and the
    /// renderer's smallest and largest side.
    #[pymodule_init]
    fn init(m: &Bound<'_, PyModule>) -> PyResult<()> {
        let actions: Vec<String> = affordance_world::ACTIONS
            .iter()
            .map(|a| a.to_string())
            .collect();
        m.add("ACTION_TEXTS", pyo3::types::PyTuple::new(m.py(), actions)?)?;
        let objects = affordance_world::ObjectKind::ALL.map(|o| o.name());
        m.add("OBJECTS", pyo3::types::PyTuple::new(m.py(), objects)?)?;
        let rules = [Detect::Paper, Detect::Follow].map(Detect::name);
        m.add("DETECT_RULES", pyo3::types::PyTuple::new(m.py(), rules)?)?;
        m.add("DEFAULT_I2_THRESHOLD", DEFAULT_I2_THRESHOLD)?;
        let sizes = affordance_world::render::SIZE_RANGE;
        m.add("RENDER_SIZE_RANGE", (*sizes.start(), *sizes.end()))?;
        m.add(
            "EVALUATION_SEEDS",
            pyo3::types::PyTuple::new(m.py(), babbler::benchmark::EVALUATION_SEEDS)?,
        )?;
        Ok(())
    }
}
