//! `sim-server --metrics`: Prometheus text metrics over HTTP/1 that count
//! what the server did — behaviors (a retried Step's kept answer not
//! again), simulated seconds, sessions open, failed requests by method and
//! code (a refused token included), Step latency and the frame budget.

use affordance_proto::v1::{self, step_request::Action};
use e2e_tests::TestServer;
use sim_server::server::ServerConfig;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tonic::{Code, Request};

const TOKEN: &str = "metrics-s3cret";

fn authorized<T>(message: T) -> Request<T> {
    let mut r = Request::new(message);
    r.metadata_mut()
        .insert("authorization", format!("Bearer {TOKEN}").parse().unwrap());
    r
}

/// `GET path` on `addr`: the status line and the body.
async fn get(addr: std::net::SocketAddr, path: &str) -> (String, String) {
    let mut s = tokio::net::TcpStream::connect(addr).await.unwrap();
    s.write_all(
        format!("GET {path} HTTP/1.1\r\nHost: metrics\r\nConnection: close\r\n\r\n").as_bytes(),
    )
    .await
    .unwrap();
    let mut text = String::new();
    s.read_to_string(&mut text).await.unwrap();
    let (head, body) = text.split_once("\r\n\r\n").unwrap();
    (head.lines().next().unwrap().to_string(), body.to_string())
}

/// The value of the sample `name` (with its labels, as printed).
fn sample(body: &str, name: &str) -> f64 {
    body.lines()
        .find_map(|l| l.strip_prefix(name).and_then(|v| v.strip_prefix(' ')))
        .unwrap_or_else(|| panic!("no sample {name} in\n{body}"))
        .trim()
        .parse()
        .unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn metrics_count_behaviors_errors_sessions_and_step_latency() {
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap();
    let server = TestServer::start(ServerConfig {
        token: Some(TOKEN.into()),
        metrics: Some(port),
        ..Default::default()
    })
    .await;
    let mut c = server.client().await;
    // An answer proves the server has passed binding its metrics listener
    // (it binds it before it serves).
    c.get_spec(authorized(v1::GetSpecRequest {})).await.unwrap();
    let (_, before) = get(port, "/metrics").await;
    assert_eq!(sample(&before, "sim_server_behaviors_total"), 0.0);
    assert_eq!(sample(&before, "sim_server_sessions_open"), 0.0);

    let created = c
        .create_session(authorized(v1::CreateSessionRequest {
            object: "stick".into(),
            seed: 3,
            ..Default::default()
        }))
        .await
        .unwrap()
        .into_inner();
    let session = created.session_id.clone();
    let start = created.observation.unwrap().sim_time;
    let step = |request_id: u64, index: u32| v1::StepRequest {
        request_id,
        session_id: session.clone(),
        action: Some(Action::Discrete(index)),
        include_trajectory: false,
        frames: None,
    };
    let first = c.step(authorized(step(0, 8))).await.unwrap().into_inner();
    let second = c.step(authorized(step(77, 13))).await.unwrap().into_inner();
    // A retry gets the kept answer: no behavior runs again.
    let retried = c.step(authorized(step(77, 13))).await.unwrap().into_inner();
    assert_eq!(retried, second);
    let lost = c
        .step(authorized(v1::StepRequest {
            session_id: "no-such-session".into(),
            ..step(0, 8)
        }))
        .await
        .unwrap_err();
    assert_eq!(lost.code(), Code::NotFound);
    let refused = c.get_spec(v1::GetSpecRequest {}).await.unwrap_err();
    assert_eq!(refused.code(), Code::Unauthenticated);

    let (status, body) = get(port, "/metrics").await;
    assert!(status.contains("200"), "{status}");
    assert_eq!(sample(&body, "sim_server_behaviors_total"), 2.0);
    assert_eq!(sample(&body, "sim_server_sessions_open"), 1.0);
    let sim = |s: &v1::StepResponse| s.observation.as_ref().unwrap().sim_time;
    // The two behaviors' time, from the session's clock after its placement.
    let simulated = sample(&body, "sim_server_simulated_seconds_total");
    assert!(sim(&first) > start);
    assert!(
        (simulated - (sim(&second) - start)).abs() < 1e-6,
        "{simulated} simulated s counted; the behaviors took {}",
        sim(&second) - start
    );
    assert_eq!(
        sample(
            &body,
            "sim_server_rpc_errors_total{method=\"Step\",code=\"NotFound\"}"
        ),
        1.0
    );
    assert_eq!(
        sample(
            &body,
            "sim_server_rpc_errors_total{method=\"\",code=\"Unauthenticated\"}"
        ),
        1.0
    );
    assert_eq!(sample(&body, "sim_server_step_duration_seconds_count"), 4.0);
    assert_eq!(
        sample(&body, "sim_server_frame_budget_bytes"),
        (256u64 << 20) as f64
    );
    assert_eq!(sample(&body, "sim_server_frame_budget_bytes_in_use"), 0.0);

    let (status, _) = get(port, "/elsewhere").await;
    assert!(status.contains("404"), "{status}");
    server.shutdown().await;
}
