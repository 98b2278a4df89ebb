//! Serving the simulator over gRPC: the service with its token check and
//! request bound, health and reflection (open without a token), optional
//! TLS, idle-session expiry and graceful shutdown. The binary, the tests and
//! embedding clients all serve through [`serve`].

use std::future::Future;
use std::sync::Arc;
use std::time::Duration;

use affordance_proto::v1::simulator_server::SimulatorServer;
use tokio::net::TcpListener;
use tonic::service::interceptor::InterceptedService;
use tonic::transport::server::TcpIncoming;
use tonic::transport::{Identity, Server, ServerTlsConfig};
use tonic::{Request, Status};

use crate::service::SimulatorService;
use crate::sessions::Sessions;

/// Largest request a client may send (bytes): the largest real request is a
/// few hundred bytes.
pub const MAX_REQUEST_BYTES: usize = 64 * 1024;

/// How a server runs.
#[derive(Clone, Debug)]
pub struct ServerConfig {
    /// Most sessions held at once.
    pub max_sessions: usize,
    /// Sessions idle for longer are closed.
    pub idle_timeout: Duration,
    /// With a token, every simulator rpc needs `authorization: Bearer <token>`.
    pub token: Option<String>,
    /// PEM certificate chain and private key, for TLS.
    pub tls: Option<(Vec<u8>, Vec<u8>)>,
}

impl Default for ServerConfig {
    fn default() -> Self {
        ServerConfig {
            max_sessions: 64,
            idle_timeout: Duration::from_secs(600),
            token: None,
            tls: None,
        }
    }
}

/// Checks the bearer token of every simulator request.
#[derive(Clone)]
pub struct TokenCheck {
    expected: Option<Arc<str>>,
}

impl tonic::service::Interceptor for TokenCheck {
    fn call(&mut self, request: Request<()>) -> Result<Request<()>, Status> {
        let Some(expected) = &self.expected else {
            return Ok(request);
        };
        let given = request
            .metadata()
            .get("authorization")
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.strip_prefix("Bearer "));
        match given {
            Some(token) if constant_time_eq(token.as_bytes(), expected.as_bytes()) => Ok(request),
            Some(_) => Err(Status::unauthenticated(
                "the bearer token is wrong: send the server's --token as `authorization: Bearer <token>`",
            )),
            None => Err(Status::unauthenticated(
                "this server needs a token: send `authorization: Bearer <token>` metadata",
            )),
        }
    }
}

fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

/// Serves on `listener` until `shutdown` completes, then drains in-flight
/// requests and returns.
pub async fn serve(
    listener: TcpListener,
    config: ServerConfig,
    shutdown: impl Future<Output = ()> + Send,
) -> anyhow::Result<()> {
    let sessions = Arc::new(Sessions::new(config.max_sessions));

    // Idle sessions expire.
    let expiring = Arc::clone(&sessions);
    let timeout = config.idle_timeout;
    let reaper = tokio::spawn(async move {
        let mut tick = tokio::time::interval(
            (timeout / 4).clamp(Duration::from_millis(10), Duration::from_secs(5)),
        );
        loop {
            tick.tick().await;
            let n = expiring.expire(timeout);
            if n > 0 {
                tracing::info!(expired = n, "closed idle sessions");
            }
        }
    });

    let simulator = SimulatorServer::new(SimulatorService::new(Arc::clone(&sessions)))
        .max_decoding_message_size(MAX_REQUEST_BYTES);
    let check = TokenCheck {
        expected: config.token.as_deref().map(Arc::from),
    };
    let (health, health_service) = tonic_health::server::health_reporter();
    health
        .set_serving::<SimulatorServer<SimulatorService>>()
        .await;
    // Both reflection versions: grpcio's Python client still asks v1alpha.
    let reflection = || {
        tonic_reflection::server::Builder::configure()
            .register_encoded_file_descriptor_set(affordance_proto::FILE_DESCRIPTOR_SET)
            .register_encoded_file_descriptor_set(tonic_health::pb::FILE_DESCRIPTOR_SET)
    };
    let reflection_v1 = reflection().build_v1()?;
    let reflection_v1alpha = reflection().build_v1alpha()?;

    let mut builder = Server::builder();
    if let Some((cert, key)) = &config.tls {
        builder =
            builder.tls_config(ServerTlsConfig::new().identity(Identity::from_pem(cert, key)))?;
    }
    // Nagle's algorithm with delayed ACKs costs 40 ms a call: set nodelay on
    // the incoming stream itself (the builder's setting does not reach it).
    let incoming = TcpIncoming::from(listener).with_nodelay(Some(true));
    let result = builder
        .add_service(InterceptedService::new(simulator, check))
        .add_service(health_service)
        .add_service(reflection_v1)
        .add_service(reflection_v1alpha)
        .serve_with_incoming_shutdown(incoming, shutdown)
        .await;
    reaper.abort();
    result?;
    Ok(())
}

/// Checks a server address as the command lines take it (`--server`): an
/// `http://` or `https://` URL (the scheme in lower case) with a host, such
/// as `http://127.0.0.1:50051`. Returns it unchanged, or a message that says
/// how to write it.
pub fn parse_server_url(s: &str) -> Result<String, String> {
    let how = "give a URL such as http://127.0.0.1:50051 (or https://… with TLS)";
    let uri: tonic::transport::Uri = s
        .parse()
        .map_err(|e| format!("{s:?} is not a URL ({e}): {how}"))?;
    let scheme_ok = s.starts_with("http://") || s.starts_with("https://");
    match uri.host() {
        _ if uri.scheme().is_none() => Err(format!(
            "{s:?} has no scheme: write http://{s}, or https://{s} for TLS"
        )),
        Some(host) if scheme_ok && !host.is_empty() => Ok(s.to_string()),
        _ => Err(format!("{s:?}: {how}")),
    }
}

/// Checks that a CA certificate to trust is given exactly when `url` (as
/// [`parse_server_url`] passed it) uses TLS; `option` names the setting in
/// the message (`--ca-cert`, `ca_cert`).
pub fn check_ca_cert(url: &str, has_ca_cert: bool, option: &str) -> Result<(), String> {
    match (url.starts_with("https://"), has_ca_cert) {
        (true, false) => Err(format!(
            "{url} uses TLS: give the CA certificate to trust with {option}"
        )),
        (false, true) => Err(format!(
            "{option} is for TLS, but {url} is plain http://: use https://, or drop {option}"
        )),
        _ => Ok(()),
    }
}

/// Whether logs on stderr should be coloured: only on a terminal, and not
/// when `NO_COLOR` is set (so a log redirected to a file stays plain).
pub fn stderr_wants_colour() -> bool {
    std::io::IsTerminal::is_terminal(&std::io::stderr())
        && std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn server_urls_need_a_scheme_and_a_host() {
        for good in [
            "http://127.0.0.1:50051",
            "https://sim.example.org:443",
            "http://localhost:50051/",
            "http://[::1]:50051",
            "http://sim-1",
        ] {
            assert_eq!(parse_server_url(good).as_deref(), Ok(good));
        }
        let e = parse_server_url("10.1.2.3:7000").unwrap_err();
        assert!(
            e.contains("no scheme") && e.contains("http://10.1.2.3:7000"),
            "{e}"
        );
        for bad in [
            "notaurl",
            "",
            "ftp://host:21",
            "http://",
            "http://:50051",
            "http:// space",
            "HTTPS://host:443",
        ] {
            assert!(parse_server_url(bad).is_err(), "{bad:?} accepted");
        }
    }

    #[test]
    fn a_ca_certificate_goes_with_tls_and_only_with_it() {
        assert_eq!(check_ca_cert("https://h:1", true, "--ca-cert"), Ok(()));
        assert_eq!(check_ca_cert("http://h:1", false, "--ca-cert"), Ok(()));
        let e = check_ca_cert("https://h:1", false, "--ca-cert").unwrap_err();
        assert!(
            e.contains("uses TLS") && e.contains("with --ca-cert"),
            "{e}"
        );
        let e = check_ca_cert("http://h:1", true, "ca_cert").unwrap_err();
        assert!(
            e.contains("plain http://") && e.contains("drop ca_cert"),
            "{e}"
        );
    }
}
