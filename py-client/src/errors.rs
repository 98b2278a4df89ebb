//! Failures of the client, by cause, and their Python exceptions. The
//! exception classes live in `binding_affordances/errors.py` (so that they can
//! also derive from `ValueError`, `ConnectionError`, …); a failure is built
//! without the GIL and becomes an instance of its class when it reaches
//! Python.

use pyo3::PyErr;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use tonic::Status;

/// Why a call failed; each cause has its exception class.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cause {
    /// The server cannot be reached.
    Connection,
    /// TLS failed: the server's certificate was refused, or the handshake.
    Certificate,
    /// The server refused the token.
    Authentication,
    /// An argument is invalid (checked here or by the server).
    InvalidArgument,
    /// The session does not exist (closed, expired, or the server restarted).
    SessionNotFound,
    /// The server holds as many sessions as it may.
    ServerBusy,
    /// The simulation cannot go on (diverged physics) until a reset.
    Simulation,
    /// Anything else.
    Other,
}

impl Cause {
    fn class_name(self) -> &'static str {
        match self {
            Cause::Connection => "ServerConnectionError",
            Cause::Certificate => "CertificateError",
            Cause::Authentication => "AuthenticationError",
            Cause::InvalidArgument => "InvalidArgumentError",
            Cause::SessionNotFound => "SessionNotFoundError",
            Cause::ServerBusy => "ServerBusyError",
            Cause::Simulation => "SimulationError",
            Cause::Other => "BindingAffordancesError",
        }
    }
}

/// A failure with its cause and a message that names what was wrong.
#[derive(Clone, Debug)]
pub struct Failure {
    /// The cause.
    pub cause: Cause,
    /// What went wrong, and what to do about it.
    pub message: String,
}

impl Failure {
    /// A failure of `cause`.
    pub fn new(cause: Cause, message: impl Into<String>) -> Self {
        Failure {
            cause,
            message: message.into(),
        }
    }

    /// An invalid argument.
    pub fn invalid(message: impl Into<String>) -> Self {
        Failure::new(Cause::InvalidArgument, message)
    }

    /// The same failure, its message naming the vector env it happened in.
    pub fn for_env(self, env: usize) -> Self {
        Failure {
            cause: self.cause,
            message: format!("env {env}: {}", self.message),
        }
    }

    /// The failure of rpc `what` on the server at `url`, by its status code.
    pub fn from_status(what: &str, url: &str, s: &Status) -> Self {
        use affordance_proto::connect::Failing;
        let cause = match Failing::of(s, "ca_cert") {
            Failing::Certificate(advice) => {
                return Failure::new(Cause::Certificate, format!("{what} on {url}: {advice}"));
            }
            Failing::Unreachable | Failing::TimedOut => Cause::Connection,
            Failing::Unauthenticated => Cause::Authentication,
            Failing::InvalidArgument => Cause::InvalidArgument,
            Failing::SessionGone => Cause::SessionNotFound,
            Failing::Exhausted | Failing::SessionBusy => Cause::ServerBusy,
            Failing::Precondition => Cause::Simulation,
            Failing::Other => Cause::Other,
        };
        let message = match cause {
            Cause::Connection => format!(
                "{what}: cannot reach the simulation server at {url} ({}); is sim-server running there?",
                s.message()
            ),
            _ => format!("{what}: {}", s.message()),
        };
        Failure { cause, message }
    }
}

impl From<Failure> for PyErr {
    fn from(f: Failure) -> PyErr {
        Python::attach(|py| {
            let class = py
                .import("binding_affordances.errors")
                .and_then(|m| m.getattr(f.cause.class_name()));
            match class.and_then(|c| c.call1((f.message.clone(),))) {
                Ok(instance) => PyErr::from_value(instance),
                // The package's Python half is missing (the module was
                // loaded on its own): still say what went wrong.
                Err(_) => PyRuntimeError::new_err(f.message),
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tonic::Code;

    #[test]
    fn status_codes_map_to_causes() {
        let cases = [
            (Code::Unavailable, Cause::Connection),
            (Code::Unauthenticated, Cause::Authentication),
            (Code::InvalidArgument, Cause::InvalidArgument),
            (Code::NotFound, Cause::SessionNotFound),
            (Code::ResourceExhausted, Cause::ServerBusy),
            (Code::FailedPrecondition, Cause::Simulation),
            (Code::Aborted, Cause::ServerBusy),
            (Code::DeadlineExceeded, Cause::Connection),
            (Code::Internal, Cause::Other),
        ];
        for (code, cause) in cases {
            let f = Failure::from_status("Step", "http://h:1", &Status::new(code, "why"));
            assert_eq!(f.cause, cause, "{code:?}");
            assert!(f.message.contains("why"), "{}", f.message);
        }
        let f = Failure::from_status("Step", "http://h:1", &Status::unavailable("refused"));
        assert!(f.message.contains("http://h:1"), "{}", f.message);
    }
}
