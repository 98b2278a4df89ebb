//! How a client reaches a `sim-server`: the one check of a server URL, of
//! a CA certificate and of a token, the endpoint (TLS, keepalive, nodelay),
//! the bearer interceptor, and what to do about a refused certificate.
//! The babbler, the Python client and `sim-server health` all connect
//! through here.

use std::time::Duration;

use tonic::metadata::{Ascii, MetadataValue};
use tonic::service::interceptor::InterceptedService;
use tonic::transport::{Certificate, Channel, ClientTlsConfig, Endpoint};
use tonic::{Request, Status};

use crate::v1::simulator_client::SimulatorClient;

/// Largest response a client accepts (bytes): Steps with rendered frames
/// run to megabytes, and tonic's default bound is 4 MiB.
pub const MAX_RESPONSE_BYTES: usize = 256 << 20;

/// The simulator client with its bearer token.
pub type Client = SimulatorClient<InterceptedService<Channel, Bearer>>;

/// Why a connection could not be set up.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ConnectError {
    /// A setting is wrong (the URL, the token, a CA certificate without TLS).
    InvalidArgument(String),
    /// The CA certificate could not be used.
    Certificate(String),
}

impl std::fmt::Display for ConnectError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::InvalidArgument(m) | Self::Certificate(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for ConnectError {}

/// Where a server is and how to reach it.
#[derive(Clone, Debug)]
pub struct Target {
    /// `http://host:port` or `https://host:port`.
    pub url: String,
    /// Bearer token, if the server wants one.
    pub token: Option<String>,
    /// PEM certificate of the CA to trust for `https`.
    pub ca_cert: Option<Vec<u8>>,
    /// The name of the CA-certificate setting, for messages (`--ca-cert`,
    /// `ca_cert`).
    pub ca_option: &'static str,
}

impl Target {
    /// The endpoint: nodelay, a 5 s connect timeout, HTTP/2 pings every 20 s
    /// (idle too, so that a connection gone dead under a call is found by
    /// its unanswered pings, not waited on), TLS with the CA when the URL is
    /// `https://`.
    pub fn endpoint(&self) -> Result<Endpoint, ConnectError> {
        parse_server_url(&self.url).map_err(ConnectError::InvalidArgument)?;
        check_ca_cert(&self.url, self.ca_cert.is_some(), self.ca_option)
            .map_err(ConnectError::InvalidArgument)?;
        let mut endpoint = Endpoint::from_shared(self.url.clone())
            .map_err(|e| {
                ConnectError::InvalidArgument(format!(
                    "{:?} is not a valid server URL: {e}",
                    self.url
                ))
            })?
            .tcp_nodelay(true)
            .connect_timeout(Duration::from_secs(5))
            .http2_keep_alive_interval(Duration::from_secs(20))
            .keep_alive_timeout(Duration::from_secs(10))
            .keep_alive_while_idle(true);
        if let Some(pem) = &self.ca_cert {
            let tls = ClientTlsConfig::new().ca_certificate(Certificate::from_pem(pem));
            endpoint = endpoint
                .tls_config(tls)
                .map_err(|e| ConnectError::Certificate(format!("TLS for {}: {e}", self.url)))?;
        }
        Ok(endpoint)
    }

    /// The bearer interceptor of the token; `token_option` names the token's
    /// setting in the message (`--token`, `token`).
    pub fn bearer(&self, token_option: &str) -> Result<Bearer, ConnectError> {
        match &self.token {
            None => Ok(Bearer(None)),
            Some(t) => {
                check_token(t, token_option).map_err(ConnectError::InvalidArgument)?;
                let value = format!("Bearer {t}").parse().map_err(|_| {
                    ConnectError::InvalidArgument(format!("{token_option} is not valid metadata"))
                })?;
                Ok(Bearer(Some(value)))
            }
        }
    }

    /// The simulator client (lazy: the first call opens the connection).
    pub fn client(&self, token_option: &str) -> Result<Client, ConnectError> {
        let endpoint = self.endpoint()?;
        let bearer = self.bearer(token_option)?;
        Ok(
            SimulatorClient::with_interceptor(endpoint.connect_lazy(), bearer)
                .max_decoding_message_size(MAX_RESPONSE_BYTES),
        )
    }
}

/// Adds `authorization: Bearer <token>` to every request (nothing when
/// there is no token).
#[derive(Clone, Debug, Default)]
pub struct Bearer(Option<MetadataValue<Ascii>>);

impl tonic::service::Interceptor for Bearer {
    fn call(&mut self, mut request: Request<()>) -> Result<Request<()>, Status> {
        if let Some(v) = &self.0 {
            request.metadata_mut().insert("authorization", v.clone());
        }
        Ok(request)
    }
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

/// What to do about a TLS failure found in the causes of `err` (a failed
/// call's status, a failed connection), or `None` when it is not one: the
/// server's certificate refused, or the handshake failed.
/// `ca_option` names the client's setting (`--ca-cert`, `ca_cert`).
pub fn tls_failure(err: &(dyn std::error::Error + 'static), ca_option: &str) -> Option<String> {
    // Only the causes: a status's own message is the server's, and may
    // echo what the client sent ("session \"Expired\" does not exist").
    let (mut chain, mut root) = (String::new(), String::new());
    let mut e: Option<&(dyn std::error::Error + 'static)> = err.source();
    while let Some(x) = e {
        root = x.to_string();
        chain.push_str(&format!("{x} | {x:?} | "));
        e = x.source();
    }
    let advice = if chain.contains("CaUsedAsEndEntity") {
        format!(
            "the server's certificate is a CA certificate (basicConstraints CA:TRUE) used as the server's own, which TLS refuses. Make a leaf certificate: `openssl req -x509 -newkey rsa:2048 -nodes -days 365 -keyout server-key.pem -out server.pem -subj /CN=localhost -addext subjectAltName=DNS:localhost,IP:127.0.0.1 -addext basicConstraints=critical,CA:FALSE` (give server.pem as {ca_option}), or sign one with a CA and give the CA's certificate as {ca_option}"
        )
    } else if chain.contains("UnknownIssuer") {
        format!(
            "the server's certificate is not signed by the certificate given as {ca_option}: give the CA that signed it (or, for a self-signed one, the server's own certificate)"
        )
    } else if chain.contains("NotValidForName") {
        "the server's certificate is not for the host name in the URL: connect by a name or address in its subjectAltName".to_string()
    } else if chain.contains("Expired") || chain.contains("NotValidYet") {
        "the server's certificate is expired or not yet valid: renew it, or check the clocks"
            .to_string()
    } else if chain.contains("invalid peer certificate")
        || chain.contains("InvalidCertificate")
        || chain.contains("received fatal alert")
        || chain.contains("HandshakeFailure")
    {
        format!(
            "the TLS handshake failed: check that the server's certificate and key match and that {ca_option} is the CA that signed it"
        )
    } else {
        return None;
    };
    Some(format!("{advice} ({root})"))
}

/// Checks a bearer token, the server's or a client's: non-empty printable
/// ASCII without spaces (gRPC metadata carries nothing else, so any other
/// token could never match). `option` names the setting in the message
/// (`--token`, `token`).
pub fn check_token(token: &str, option: &str) -> Result<(), String> {
    if token.is_empty() {
        return Err(format!("{option} is empty: give a token, or leave it out"));
    }
    if let Some(bad) = token.chars().find(|c| !c.is_ascii_graphic()) {
        return Err(format!(
            "{option} holds {bad:?}: a token must be printable ASCII without spaces (gRPC metadata carries nothing else); e.g. make one with `openssl rand -hex 32`"
        ));
    }
    Ok(())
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
    fn tokens_are_printable_ascii_without_spaces() {
        assert!(check_token("abc-123_XYZ.~", "--token").is_ok());
        for bad in ["", "héllo", "two words", "tab\there", "nul\0"] {
            let e = check_token(bad, "token").unwrap_err();
            assert!(e.starts_with("token "), "{bad:?}: {e}");
        }
    }

    #[test]
    fn a_target_checks_its_url_certificate_and_token_before_connecting() {
        let target = |url: &str, token: Option<&str>, ca: bool| Target {
            url: url.into(),
            token: token.map(Into::into),
            ca_cert: ca.then(|| b"not a certificate".to_vec()),
            ca_option: "--ca-cert",
        };
        assert!(matches!(
            target("127.0.0.1:1", None, false).endpoint(),
            Err(ConnectError::InvalidArgument(m)) if m.contains("no scheme")
        ));
        assert!(matches!(
            target("http://h:1", None, true).endpoint(),
            Err(ConnectError::InvalidArgument(m)) if m.contains("plain http://")
        ));
        assert!(matches!(
            target("http://h:1", Some("two words"), false).bearer("--token"),
            Err(ConnectError::InvalidArgument(m)) if m.starts_with("--token holds ' '")
        ));
        let mut with_token = target("http://h:1", Some("s3cret"), false)
            .bearer("--token")
            .unwrap();
        let request = tonic::service::Interceptor::call(&mut with_token, Request::new(())).unwrap();
        assert_eq!(
            request.metadata().get("authorization").unwrap(),
            "Bearer s3cret"
        );
        let mut without = Bearer::default();
        let request = tonic::service::Interceptor::call(&mut without, Request::new(())).unwrap();
        assert!(request.metadata().get("authorization").is_none());
    }

    #[derive(Debug)]
    struct Chain(&'static str, Option<Box<Chain>>);

    impl std::fmt::Display for Chain {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str(self.0)
        }
    }

    impl std::error::Error for Chain {
        fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
            self.1.as_deref().map(|c| c as _)
        }
    }

    #[test]
    fn tls_failures_are_found_anywhere_in_an_error_chain_and_named() {
        let wrapped =
            |root: &'static str| Chain("transport error", Some(Box::new(Chain(root, None))));
        // A message of the error itself is not a cause: a session named
        // "Expired" is not a certificate problem.
        assert!(tls_failure(&Chain("session \"Expired\" does not exist", None), "x").is_none());
        let ca = wrapped("invalid peer certificate: Other(OtherError(CaUsedAsEndEntity))");
        let m = tls_failure(&ca, "--ca-cert").unwrap();
        assert!(
            m.contains("CA:TRUE") && m.contains("CA:FALSE") && m.contains("--ca-cert"),
            "{m}"
        );
        let m = tls_failure(
            &wrapped("invalid peer certificate: UnknownIssuer"),
            "ca_cert",
        )
        .unwrap();
        assert!(m.contains("not signed by") && m.contains("ca_cert"), "{m}");
        let m = tls_failure(&wrapped("invalid peer certificate: NotValidForName"), "x").unwrap();
        assert!(m.contains("host name"), "{m}");
        assert!(tls_failure(&wrapped("tcp connect error: Connection refused"), "x").is_none());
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

/// What a failed call's status means to a client: one reading for every
/// client of this project (the babbler and the Python package map it to
/// their own errors).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Failing {
    /// The TLS handshake refused the server's certificate: what to do.
    Certificate(String),
    /// The server is down, restarting, at its connection caps, or the
    /// connection was cut (UNAVAILABLE, CANCELLED, a transport error).
    Unreachable,
    /// No answer within the call's deadline (DEADLINE_EXCEEDED).
    TimedOut,
    /// The session is running another request (ABORTED).
    SessionBusy,
    /// No token, or the wrong one (UNAUTHENTICATED, PERMISSION_DENIED).
    Unauthenticated,
    /// The request is wrong (INVALID_ARGUMENT, OUT_OF_RANGE).
    InvalidArgument,
    /// No such session: closed, expired, or the server restarted (NOT_FOUND).
    SessionGone,
    /// Sessions, frames or threads used up (RESOURCE_EXHAUSTED).
    Exhausted,
    /// The session cannot do it now (FAILED_PRECONDITION).
    Precondition,
    /// Anything else (INTERNAL, UNIMPLEMENTED, …).
    Other,
}

impl Failing {
    /// How `s` reads; `ca_option` names the client's CA option in the
    /// certificate's advice.
    pub fn of(s: &Status, ca_option: &str) -> Failing {
        use tonic::Code;
        if let Some(advice) = tls_failure(s, ca_option) {
            return Failing::Certificate(advice);
        }
        match s.code() {
            Code::Unavailable | Code::Cancelled => Failing::Unreachable,
            // A connection cut under a call.
            Code::Unknown => {
                let m = s.message();
                if m.contains("transport") || m.contains("connection") || m.contains("h2 protocol")
                {
                    Failing::Unreachable
                } else {
                    Failing::Other
                }
            }
            Code::DeadlineExceeded => Failing::TimedOut,
            Code::Aborted => Failing::SessionBusy,
            Code::Unauthenticated | Code::PermissionDenied => Failing::Unauthenticated,
            Code::InvalidArgument | Code::OutOfRange => Failing::InvalidArgument,
            Code::NotFound => Failing::SessionGone,
            Code::ResourceExhausted => Failing::Exhausted,
            Code::FailedPrecondition => Failing::Precondition,
            _ => Failing::Other,
        }
    }

    /// Whether the same call, with the same request id, may succeed when
    /// tried again: the server was unreachable, or the session was still
    /// busy with the call's first try. A deadline already waited its time.
    pub fn retryable(&self) -> bool {
        matches!(self, Failing::Unreachable | Failing::SessionBusy)
    }
}

#[cfg(test)]
mod failing_tests {
    use super::Failing;
    use tonic::{Code, Status};

    #[test]
    fn every_status_reads_one_way_and_only_unreachable_or_busy_is_retried() {
        let cases = [
            (Code::Unavailable, Failing::Unreachable),
            (Code::Cancelled, Failing::Unreachable),
            (Code::DeadlineExceeded, Failing::TimedOut),
            (Code::Aborted, Failing::SessionBusy),
            (Code::Unauthenticated, Failing::Unauthenticated),
            (Code::PermissionDenied, Failing::Unauthenticated),
            (Code::InvalidArgument, Failing::InvalidArgument),
            (Code::OutOfRange, Failing::InvalidArgument),
            (Code::NotFound, Failing::SessionGone),
            (Code::ResourceExhausted, Failing::Exhausted),
            (Code::FailedPrecondition, Failing::Precondition),
            (Code::Internal, Failing::Other),
            (Code::Unknown, Failing::Other),
        ];
        for (code, reading) in cases {
            let f = Failing::of(&Status::new(code, "why"), "--ca-cert");
            assert_eq!(f, reading, "{code:?}");
            assert_eq!(
                f.retryable(),
                matches!(code, Code::Unavailable | Code::Cancelled | Code::Aborted),
                "{code:?}"
            );
        }
        let cut = Status::unknown("transport error");
        assert_eq!(Failing::of(&cut, "--ca-cert"), Failing::Unreachable);
    }
}
