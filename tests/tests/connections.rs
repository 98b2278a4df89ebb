//! The server's connection rules end to end: a flood of idle or tokenless
//! connections locks out neither authenticated clients nor health checks;
//! past the caps (total and per peer) a client is answered at once; and
//! connections that never authenticate, or never begin HTTP/2, are closed.

use std::time::{Duration, Instant};

use affordance_proto::v1;
use affordance_proto::v1::simulator_client::SimulatorClient;
use e2e_tests::health::{HealthCheckRequest, HealthClient};
use e2e_tests::{TestServer, create};
use sim_server::server::ServerConfig;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;
use tonic::transport::{Channel, Endpoint};
use tonic::{Code, Request};

const TOKEN: &str = "s3cret-token";

/// The HTTP/2 connection preface (RFC 9113 §3.4).
const PREFACE: &[u8] = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n";

/// A channel on a connection of its own, opened now.
async fn channel(server: &TestServer) -> Channel {
    Endpoint::from_shared(server.url())
        .unwrap()
        .timeout(Duration::from_secs(5))
        .connect()
        .await
        .unwrap()
}

fn with_token<T>(message: T) -> Request<T> {
    let mut r = Request::new(message);
    r.metadata_mut()
        .insert("authorization", format!("Bearer {TOKEN}").parse().unwrap());
    r
}

/// `n` clients, each on a connection of its own, that have made a call.
async fn callers(server: &TestServer, n: usize) -> Vec<SimulatorClient<Channel>> {
    let mut held = Vec::new();
    for _ in 0..n {
        let mut c = server.client().await;
        c.get_spec(v1::GetSpecRequest {}).await.unwrap();
        held.push(c);
    }
    held
}

async fn healthy(server: &TestServer) -> bool {
    let mut health = HealthClient::new(channel(server).await);
    matches!(
        health.check(HealthCheckRequest::default()).await,
        Ok(r) if r.get_ref().status == 1
    )
}

/// Reads until the server closes `tcp` (EOF or reset), or `limit` passes;
/// whether it closed.
async fn closed_within(tcp: &mut TcpStream, limit: Duration) -> bool {
    let mut buf = [0u8; 256];
    tokio::time::timeout(limit, async {
        loop {
            match tcp.read(&mut buf).await {
                Ok(0) | Err(_) => break,
                Ok(_) => {}
            }
        }
    })
    .await
    .is_ok()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_flood_of_tokenless_connections_locks_out_neither_clients_nor_health() {
    // Grace and handshake timeouts far beyond the test: what lets the
    // client in is the cap's rule, not a timer.
    let server = TestServer::start(ServerConfig {
        token: Some(TOKEN.into()),
        max_connections: 4,
        auth_grace: Duration::from_secs(600),
        handshake_timeout: Duration::from_secs(600),
        ..Default::default()
    })
    .await;
    // Idle TCP connections that began HTTP/2 and said nothing more, and
    // HTTP/2 clients that asked without a token: twice the cap.
    let mut idle = Vec::new();
    for _ in 0..4 {
        let mut tcp = TcpStream::connect(server.addr).await.unwrap();
        tcp.write_all(PREFACE).await.unwrap();
        idle.push(tcp);
    }
    let mut tokenless = Vec::new();
    for _ in 0..4 {
        let mut c = SimulatorClient::new(channel(&server).await);
        let e = c.get_spec(v1::GetSpecRequest {}).await.unwrap_err();
        assert_eq!(e.code(), Code::Unauthenticated, "{}", e.message());
        tokenless.push(c);
    }
    // An authenticated client gets in and works, and health is answered.
    let mut c = SimulatorClient::new(channel(&server).await);
    let s = c
        .create_session(with_token(v1::CreateSessionRequest {
            object: "stick".into(),
            seed: 1,
            ..Default::default()
        }))
        .await
        .unwrap()
        .into_inner()
        .session_id;
    let step = v1::StepRequest {
        session_id: s,
        action: Some(v1::step_request::Action::Discrete(8)),
        ..Default::default()
    };
    c.step(with_token(step)).await.unwrap();
    assert!(healthy(&server).await, "health was not answered");
    // The idle connections made way: the oldest were closed for newcomers.
    for tcp in &mut idle {
        assert!(closed_within(tcp, Duration::from_secs(5)).await);
    }
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn past_the_cap_a_client_is_answered_at_once_and_health_still_is() {
    let server = TestServer::start(ServerConfig {
        max_connections: 2,
        ..Default::default()
    })
    .await;
    // Two clients that have called hold their places.
    let mut held = callers(&server, 2).await;
    let t = Instant::now();
    let mut late = server.client().await;
    let e = late.get_spec(v1::GetSpecRequest {}).await.unwrap_err();
    assert_eq!(e.code(), Code::Unavailable, "{}", e.message());
    assert!(e.message().contains("--max-connections"), "{}", e.message());
    // Answered, not left waiting for a place (generous, for a loaded machine).
    assert!(t.elapsed() < Duration::from_secs(3), "{:?}", t.elapsed());
    for _ in 0..(2 * sim_server::connections::HEALTH_RESERVE) {
        assert!(healthy(&server).await, "health was not answered at the cap");
    }
    // The places held still work.
    for c in &mut held {
        create(c, "stick", 2).await;
    }
    // A place given up is a place for the next client (which retries, as
    // clients do, until the server has seen the connection close).
    drop(held.pop());
    let deadline = Instant::now() + Duration::from_secs(5);
    loop {
        let mut c = server.client().await;
        match c.get_spec(v1::GetSpecRequest {}).await {
            Ok(_) => break,
            Err(e) if e.code() == Code::Unavailable && Instant::now() < deadline => {
                tokio::task::yield_now().await;
            }
            Err(e) => panic!("a freed place was not given: {e}"),
        }
    }
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_per_peer_cap_answers_at_once_and_names_itself() {
    let server = TestServer::start(ServerConfig {
        max_connections: 16,
        max_connections_per_peer: 2,
        ..Default::default()
    })
    .await;
    let _held = callers(&server, 2).await;
    let e = server
        .client()
        .await
        .get_spec(v1::GetSpecRequest {})
        .await
        .unwrap_err();
    assert_eq!(e.code(), Code::Unavailable, "{}", e.message());
    assert!(
        e.message().contains("--max-connections-per-peer"),
        "{}",
        e.message()
    );
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_connection_that_never_authenticates_is_closed_at_the_grace() {
    let server = TestServer::start(ServerConfig {
        token: Some(TOKEN.into()),
        auth_grace: Duration::from_millis(300),
        ..Default::default()
    })
    .await;
    let t = Instant::now();
    let mut tcp = TcpStream::connect(server.addr).await.unwrap();
    tcp.write_all(PREFACE).await.unwrap();
    assert!(closed_within(&mut tcp, Duration::from_secs(10)).await);
    assert!(
        t.elapsed() >= Duration::from_millis(250),
        "{:?}",
        t.elapsed()
    );
    // A client that authenticates is served after the grace as before.
    let mut c = SimulatorClient::new(channel(&server).await);
    c.get_spec(with_token(v1::GetSpecRequest {})).await.unwrap();
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_connection_that_never_begins_http2_is_closed() {
    let server = TestServer::start(ServerConfig {
        handshake_timeout: Duration::from_millis(300),
        ..Default::default()
    })
    .await;
    let t = Instant::now();
    let mut tcp = TcpStream::connect(server.addr).await.unwrap();
    tcp.write_all(b"PRI *").await.unwrap();
    assert!(closed_within(&mut tcp, Duration::from_secs(10)).await);
    assert!(
        t.elapsed() >= Duration::from_millis(250),
        "{:?}",
        t.elapsed()
    );
    server.shutdown().await;
}
