//! The benchmark's native half: the Rust client's Step times, a recording
//! scored by the protocol, the babbler's run as a recording, and the Wilson
//! interval.

use crate::errors::{Cause, Failure};
use affordance_world::Behavior;
use babbler::client::{GrpcEnv, Target};
use babbler::perception::{DEFAULT_I2_THRESHOLD, Detect, Layout, Perception};
use pyo3::prelude::*;
use std::time::Instant;

use crate::client::*;

/// Benchmark aid: runs `actions` through the Rust client (the babbler's
/// `GrpcEnv`) on a session with `object` and `seed`, and returns the wall
/// seconds of each Step. With `address` None it serves as the babbler does
/// with no `--server`: a server on a runtime of its own in this process. The
/// GIL is released throughout.
#[pyfunction]
#[pyo3(signature = (address, object, seed, actions))]
pub(crate) fn bench_rust_steps(
    py: Python<'_>,
    address: Option<String>,
    object: String,
    seed: u64,
    actions: Vec<u32>,
) -> PyResult<Vec<f64>> {
    let behaviors = actions
        .iter()
        .map(|&i| Behavior::from_action(i).map_err(|e| Failure::invalid(e.to_string())))
        .collect::<Result<Vec<_>, _>>()?;
    let result: Result<Vec<f64>, Failure> = py.detach(|| {
        let server_rt = tokio::runtime::Runtime::new()
            .map_err(|e| Failure::new(Cause::Other, format!("cannot start a runtime: {e}")))?;
        let (url, _server) = match address {
            Some(a) => (a, None),
            None => {
                let (url, server) = embedded_server(&server_rt, Default::default())?;
                (url, Some(server))
            }
        };
        let conn = Target {
            url,
            token: None,
            ca_cert: None,
            ca_option: "ca_cert",
        };
        let mut env = GrpcEnv::new(&conn, &object, seed, 0, Box::new(|_| {}))
            .map_err(|e| Failure::new(Cause::Connection, e.to_string()))?;
        let mut times = Vec::with_capacity(behaviors.len());
        for b in behaviors {
            let t = Instant::now();
            env.step_raw(b)
                .map_err(|e| Failure::new(Cause::Other, e.to_string()))?;
            times.push(t.elapsed().as_secs_f64());
        }
        env.close();
        Ok(times)
    });
    Ok(result?)
}

/// Runs `f` on a babbler environment: a session of `object` from `seed` on
/// the server at `address`, or on one embedded in this process (offering
/// the objects files `objects`), with perception by `detect` and the
/// layout's frame names. The GIL is released throughout.
#[allow(clippy::too_many_arguments)]
pub(crate) fn on_session<T: Send>(
    py: Python<'_>,
    address: Option<String>,
    token: Option<String>,
    ca_cert: Option<Vec<u8>>,
    objects: Option<Vec<std::path::PathBuf>>,
    object: &str,
    seed: u64,
    (detect, i2_threshold): (Detect, f64),
    f: impl FnOnce(&mut GrpcEnv, &Perception, &[String]) -> Result<T, Failure> + Send,
) -> Result<T, Failure> {
    if address.is_none() && (token.is_some() || ca_cert.is_some()) {
        return Err(Failure::invalid(
            "token and ca_cert are for a remote server: give its address too",
        ));
    }
    if address.is_some() && objects.as_ref().is_some_and(|o| !o.is_empty()) {
        return Err(Failure::invalid(
            "objects is for the embedded server: load the file on the server at address (sim-server --objects FILE)",
        ));
    }
    py.detach(|| {
        let server_rt = tokio::runtime::Runtime::new()
            .map_err(|e| Failure::new(Cause::Other, format!("cannot start a runtime: {e}")))?;
        let (url, _server) = match address {
            Some(a) => (a, None),
            None => {
                let catalogue = affordance_world::load_objects_files(&objects.unwrap_or_default())
                    .map_err(|e| Failure::invalid(e.to_string()))?;
                let (url, server) = embedded_server(&server_rt, catalogue)?;
                (url, Some(server))
            }
        };
        let conn = Target {
            url,
            token,
            ca_cert,
            ca_option: "ca_cert",
        };
        let spec = babbler::client::fetch_spec(&conn)
            .map_err(|e| Failure::new(Cause::Connection, e.to_string()))?;
        let layout = Layout::from_spec(&spec).map_err(|e| Failure::new(Cause::Other, e))?;
        let frames: Vec<String> = layout.frames.iter().map(|(n, _)| n.clone()).collect();
        let perception = Perception {
            detect,
            i2_threshold,
            ..Perception::new(layout)
        };
        let mut env =
            GrpcEnv::new(&conn, object, seed, 0, Box::new(|_| {})).map_err(env_failure)?;
        let out = f(&mut env, &perception, &frames);
        env.close();
        out
    })
}

pub(crate) fn env_failure(e: babbler::learner::EnvError) -> Failure {
    use babbler::learner::EnvError;
    match e {
        EnvError::InvalidArgument(m) => Failure::invalid(m),
        EnvError::Unauthenticated(m) => Failure::new(Cause::Authentication, m),
        EnvError::Certificate(m) => Failure::new(Cause::Certificate, m),
        EnvError::Unavailable(m) => Failure::new(Cause::Connection, m),
        e => Failure::new(Cause::Other, e.to_string()),
    }
}

/// Scores an agent's recording (JSON, `babbler::benchmark::Recording`) by
/// the benchmark's protocol with `evaluation_seed`, on the server at
/// `address` or on one embedded in this process; returns the score as JSON.
/// The replays are judged by the recording's detection rule and I2
/// threshold.
#[pyfunction]
#[pyo3(signature = (recording, evaluation_seed, address = None, token = None, ca_cert = None, objects = None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn score_recording(
    py: Python<'_>,
    recording: &str,
    evaluation_seed: u64,
    address: Option<String>,
    token: Option<String>,
    ca_cert: Option<Vec<u8>>,
    objects: Option<Vec<std::path::PathBuf>>,
) -> PyResult<String> {
    use babbler::benchmark::{Protocol, Recording, ScoreError, score};
    let rec: Recording = serde_json::from_str(recording)
        .map_err(|e| Failure::invalid(format!("recording: not a benchmark recording: {e}")))?;
    let rule = detection(&rec.detect, rec.i2_threshold)
        .map_err(|f| Failure::invalid(format!("recording: {}", f.message)))?;
    let object = rec.object.clone();
    let json = on_session(
        py,
        address,
        token,
        ca_cert,
        objects,
        &object,
        evaluation_seed,
        rule,
        |env, perception, frames| {
            let s = score(
                env,
                perception,
                frames,
                &rec,
                &Protocol::new(evaluation_seed),
            )
            .map_err(|e| match e {
                ScoreError::Invalid(m) => Failure::invalid(format!("recording: {m}")),
                ScoreError::Env(e) => env_failure(e),
            })?;
            serde_json::to_string(&s).map_err(|e| Failure::new(Cause::Other, e.to_string()))
        },
    )?;
    Ok(json)
}

/// Runs the babbler on `object` with `seed`, `strategy` and a budget of
/// `budget_sim_seconds`, and returns what it ran as a benchmark recording
/// (JSON), so that it is scored as any agent is.
#[pyfunction]
#[pyo3(signature = (object, seed, budget_sim_seconds = 1800.0, strategy = "random", detect = "paper", i2_threshold = DEFAULT_I2_THRESHOLD, address = None, token = None, ca_cert = None, objects = None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn record_babbler(
    py: Python<'_>,
    object: String,
    seed: u64,
    budget_sim_seconds: f64,
    strategy: &str,
    detect: &str,
    i2_threshold: f64,
    address: Option<String>,
    token: Option<String>,
    ca_cert: Option<Vec<u8>>,
    objects: Option<Vec<std::path::PathBuf>>,
) -> PyResult<String> {
    let strategy: babbler::learner::Strategy = strategy
        .parse()
        .map_err(|e: String| Failure::invalid(format!("strategy={e}")))?;
    if !(budget_sim_seconds.is_finite() && budget_sim_seconds > 0.0) {
        return Err(Failure::invalid(format!(
            "budget_sim_seconds={budget_sim_seconds}: give a positive number of simulated seconds"
        ))
        .into());
    }
    let rule = detection(detect, i2_threshold)?;
    let config = babbler::learner::LearnerConfig {
        seed,
        budget: budget_sim_seconds,
        max_len: babbler::benchmark::DEFAULT_MAX_LEN,
        retests: babbler::benchmark::DEFAULT_RETESTS,
        excursion: babbler::learner::DEFAULT_EXCURSION,
        strategy,
        parameters: Default::default(),
    };
    let json = on_session(
        py,
        address,
        token,
        ca_cert,
        objects,
        &object,
        seed,
        rule,
        |env, perception, frames| {
            let r = babbler::benchmark::record_babbler(env, perception, frames, &object, config)
                .map_err(env_failure)?;
            serde_json::to_string(&r).map_err(|e| Failure::new(Cause::Other, e.to_string()))
        },
    )?;
    Ok(json)
}

/// The Wilson 95 % interval of `k` successes in `n` trials (the babbler's
/// findings use the same), `(0, 1)` for no trials.
#[pyfunction]
pub(crate) fn wilson_interval(k: usize, n: usize) -> PyResult<(f64, f64)> {
    if k > n {
        return Err(
            Failure::invalid(format!("wilson_interval: {k} successes in {n} trials")).into(),
        );
    }
    let [lo, hi] = babbler::findings::wilson_interval(k, n);
    Ok((lo, hi))
}
