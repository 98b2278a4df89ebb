//! Reliability end to end: retries that do no work twice (a response lost
//! on a cut connection, for Step, Reset and CreateSession, through the
//! babbler's own client), one request at a time per session, sessions
//! released however a request ends, the server-wide frame budget, short
//! error messages for long input, the token's rules, the connection cap
//! and the shutdown deadline.

#[path = "support/certificate.rs"]
mod certificate;

use std::net::SocketAddr;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use affordance_proto::v1::{self, step_request::Action};
use affordance_world::ACTIONS;
use babbler::client::{GrpcEnv, Target};
use babbler::learner::{Env, EnvError};
use e2e_tests::{Proxy, TestServer, create};
use sim_server::server::ServerConfig;
use tonic::{Code, Request};

fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap()
}

fn step(session_id: &str, index: u32, request_id: u64) -> v1::StepRequest {
    v1::StepRequest {
        session_id: session_id.into(),
        action: Some(Action::Discrete(index)),
        request_id,
        ..Default::default()
    }
}

/// A Step that draws a frame at every sample: slow enough (a few hundred
/// milliseconds) to be caught while it runs.
fn slow_step(session_id: &str, request_id: u64) -> v1::StepRequest {
    let mut r = step(session_id, 8, request_id);
    r.frames = Some(v1::FrameRequest {
        every: 1,
        settings: Some(v1::RenderSettings {
            width: 160,
            height: 120,
            ..Default::default()
        }),
    });
    r
}

/// A free loopback address for a server's metrics.
fn metrics_addr() -> SocketAddr {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
}

/// The sessions the server whose metrics are at `metrics` holds now: read
/// from its `sim_server_sessions_open`, which touches none of them.
async fn sessions_open(metrics: SocketAddr) -> f64 {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let mut s = tokio::net::TcpStream::connect(metrics).await.unwrap();
    s.write_all(b"GET /metrics HTTP/1.1\r\nHost: metrics\r\nConnection: close\r\n\r\n")
        .await
        .unwrap();
    let mut text = String::new();
    s.read_to_string(&mut text).await.unwrap();
    text.lines()
        .find_map(|l| l.strip_prefix("sim_server_sessions_open "))
        .unwrap_or_else(|| panic!("no sim_server_sessions_open in\n{text}"))
        .trim()
        .parse()
        .unwrap()
}

/// Waits until the server whose metrics are at `metrics` holds no session
/// (its idle ones expired), for at most 60 s.
async fn until_no_session_is_open(metrics: SocketAddr) {
    let t = Instant::now();
    loop {
        let open = sessions_open(metrics).await;
        if open == 0.0 {
            return;
        }
        assert!(
            t.elapsed() < Duration::from_secs(60),
            "{open} sessions still open after 60 s"
        );
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
}

/// Sends `request` (a slow Step) on a clone of `c` in a task, sent again if
/// it met one of the probes, and returns once it is seen running: a Render
/// of its session (which changes nothing) is refused as busy.
async fn step_seen_running(
    c: &mut v1::simulator_client::SimulatorClient<tonic::transport::Channel>,
    request: v1::StepRequest,
) -> tokio::task::JoinHandle<Result<tonic::Response<v1::StepResponse>, tonic::Status>> {
    let render = v1::RenderRequest {
        session_id: request.session_id.clone(),
        settings: Some(v1::RenderSettings {
            width: 16,
            height: 16,
            ..Default::default()
        }),
    };
    let mut sender = c.clone();
    let running = tokio::spawn(async move {
        loop {
            match sender.step(request.clone()).await {
                Err(e) if e.code() == Code::Aborted => continue,
                r => break r,
            }
        }
    });
    loop {
        match c.render(render.clone()).await {
            Err(e) if e.code() == Code::Aborted => return running,
            Ok(_) => assert!(
                !running.is_finished(),
                "the slow Step ended before it was seen running"
            ),
            Err(e) => panic!("{e}"),
        }
    }
}

/// The sim_time and observation after each behavior of `actions`, run by
/// the babbler's client on `url`; before action `lose` (an index into
/// `actions`) the proxy loses the next response. Also what the client told.
fn run_env(
    url: &str,
    actions: &[usize],
    lose: Option<(&Proxy, usize)>,
) -> (Vec<(f64, Vec<f32>)>, Vec<String>) {
    let told = Arc::new(Mutex::new(Vec::new()));
    let t = Arc::clone(&told);
    let conn = Target {
        url: url.to_string(),
        token: None,
        ca_cert: None,
        ca_option: "--ca-cert",
    };
    let notify = Box::new(move |m: &str| t.lock().unwrap().push(m.to_string()));
    let mut env = GrpcEnv::new(&conn, "stick", 3, 0, notify).unwrap();
    let mut out = Vec::new();
    for (i, &a) in actions.iter().enumerate() {
        if let Some((proxy, at)) = lose
            && at == i
        {
            proxy.lose_next_response();
        }
        if a == usize::MAX {
            env.new_placement().unwrap();
            out.push((env.sim_time(), Vec::new()));
            continue;
        }
        let r = env.step_raw(ACTIONS[a]).unwrap();
        let o = r.observation.unwrap();
        out.push((env.sim_time(), o.values));
    }
    drop(env);
    let told = told.lock().unwrap().clone();
    (out, told)
}

#[test]
fn a_lost_response_is_retried_without_doing_the_work_twice() {
    let rt = runtime();
    let server = rt.block_on(TestServer::start(ServerConfig::default()));
    let proxy = rt.block_on(Proxy::start(server.addr));
    // h0, touch-object(0), close-gripper, lift-arm, a new placement, h0,
    // touch-object(0): usize::MAX stands for the new placement (a Reset).
    let actions = [0, 8, 13, 10, usize::MAX, 0, 8];
    let (twin, _) = run_env(&server.url(), &actions, None);
    for lose in [2, 4] {
        let (cut, told) = run_env(&proxy.url(), &actions, Some((&proxy, lose)));
        assert_eq!(proxy.cuts(), if lose == 2 { 1 } else { 2 });
        assert!(
            told.iter().any(|m| m.contains("retry 1/10")),
            "the client did not retry: {told:?}"
        );
        for (i, (a, b)) in twin.iter().zip(&cut).enumerate() {
            assert_eq!(a.0, b.0, "sim_time after action {i} (lost at {lose})");
            assert_eq!(a.1, b.1, "observation after action {i} (lost at {lose})");
        }
    }
}

#[test]
fn a_retried_create_session_leaves_no_session_behind() {
    let rt = runtime();
    rt.block_on(async {
        // With room for one session, a second one made by the retry would
        // be refused.
        let server = TestServer::start(ServerConfig {
            max_sessions: 1,
            ..Default::default()
        })
        .await;
        let proxy = Proxy::start(server.addr).await;
        let channel = tonic::transport::Endpoint::from_shared(proxy.url())
            .unwrap()
            .connect_lazy();
        let mut c = v1::simulator_client::SimulatorClient::new(channel);
        c.get_spec(v1::GetSpecRequest {}).await.unwrap();
        let req = v1::CreateSessionRequest {
            object: "mallet".into(),
            seed: 5,
            request_id: 0x5eed_0fc0_ffee,
            ..Default::default()
        };
        proxy.lose_next_response();
        let lost = c.create_session(req.clone()).await.unwrap_err();
        assert_eq!(proxy.cuts(), 1, "{lost}");
        // Retried while the channel connects again.
        let t = Instant::now();
        let first = loop {
            match c.create_session(req.clone()).await {
                Ok(r) => break r.into_inner(),
                Err(s) if s.code() == Code::Unavailable => {
                    assert!(
                        t.elapsed() < Duration::from_secs(60),
                        "the retry never got through: {s}"
                    );
                    tokio::time::sleep(Duration::from_millis(20)).await
                }
                Err(s) => panic!("{s}"),
            }
        };
        // Asked again: the same session, not a new one.
        let again = c.create_session(req).await.unwrap().into_inner();
        assert_eq!(again.session_id, first.session_id);
        assert_eq!(again.observation, first.observation);
        c.step(step(&first.session_id, 0, 0)).await.unwrap();
        server.shutdown().await;
    });
}

#[test]
fn a_session_runs_one_request_at_a_time() {
    let rt = runtime();
    rt.block_on(async {
        let server = TestServer::start(ServerConfig::default()).await;
        let mut c = server.client().await;
        let id = create(&mut c, "stick", 2).await.session_id;
        let running = step_seen_running(&mut c, slow_step(&id, 9)).await;
        // Another request is refused, not queued behind it (a queued one
        // would run once the slow Step ends, and succeed).
        let busy = c.step(step(&id, 13, 10)).await.unwrap_err();
        assert_eq!(busy.code(), Code::Aborted, "{busy}");
        assert!(busy.message().contains("one at a time"), "{busy}");
        let busy = c.step(step(&id, 13, 0)).await.unwrap_err();
        assert_eq!(busy.code(), Code::Aborted, "{busy}");
        // A retry of the running Step waits for it and gets its response.
        let retried = c.step(slow_step(&id, 9)).await.unwrap().into_inner();
        let done = running.await.unwrap().unwrap().into_inner();
        assert_eq!(retried.observation, done.observation);
        assert_eq!(retried.frames.len(), done.frames.len());
        // Then the world is free again.
        c.step(step(&id, 13, 11)).await.unwrap();
        server.shutdown().await;
    });
}

#[test]
fn a_session_is_released_however_a_request_ends() {
    let rt = runtime();
    rt.block_on(async {
        let metrics = metrics_addr();
        let server = TestServer::start(ServerConfig {
            idle_timeout: Duration::from_millis(600),
            max_sessions: 3,
            metrics: Some(metrics),
            ..Default::default()
        })
        .await;
        let proxy = Proxy::start(server.addr).await;
        let mut c = server.client().await;
        let mut ids = Vec::new();
        // A deadline.
        let a = create(&mut c, "stick", 1).await.session_id;
        let mut hasty = Request::new(slow_step(&a, 1));
        hasty.set_timeout(Duration::from_millis(20));
        let e = c.step(hasty).await.unwrap_err();
        assert!(
            matches!(e.code(), Code::DeadlineExceeded | Code::Cancelled),
            "{e}"
        );
        ids.push(a);
        // A cancel: the caller drops the call while it runs.
        let b = create(&mut c, "stick", 1).await.session_id;
        let call = step_seen_running(&mut c, slow_step(&b, 1)).await;
        call.abort();
        ids.push(b);
        // A connection cut under the call.
        let channel = tonic::transport::Endpoint::from_shared(proxy.url())
            .unwrap()
            .connect_lazy();
        let mut cut = v1::simulator_client::SimulatorClient::new(channel);
        let d = create(&mut cut, "stick", 1).await.session_id;
        proxy.lose_next_response();
        assert!(cut.step(slow_step(&d, 1)).await.is_err());
        ids.push(d);
        // Every one expires once idle (seen in the server's count of its
        // sessions, which touches none of them); the server has room again.
        until_no_session_is_open(metrics).await;
        for id in &ids {
            let e = c.step(step(id, 0, 0)).await.unwrap_err();
            assert_eq!(e.code(), Code::NotFound, "{id} leaked: {e}");
        }
        for seed in 0..3 {
            create(&mut c, "stick", seed).await;
        }
        server.shutdown().await;
    });
}

#[test]
fn frames_past_the_servers_budget_are_refused_and_given_back() {
    let rt = runtime();
    rt.block_on(async {
        let server = TestServer::start(ServerConfig {
            frame_budget_mib: 8,
            ..Default::default()
        })
        .await;
        let mut c = server.client().await;
        let id = create(&mut c, "stick", 1).await.session_id;
        // 240 frames of 160 × 120 at most: 13.2 MiB raw, past 8 MiB.
        let e = c.step(slow_step(&id, 1)).await.unwrap_err();
        assert_eq!(e.code(), Code::ResourceExhausted, "{e}");
        assert!(e.message().contains("frame budget"), "{e}");
        assert!(e.message().contains("--frame-budget-mib"), "{e}");
        // Small frames fit; kept for a retry, they hold only what they are.
        let mut small = slow_step(&id, 2);
        small.frames.as_mut().unwrap().settings = Some(v1::RenderSettings {
            width: 64,
            height: 48,
            ..Default::default()
        });
        let r = c.step(small.clone()).await.unwrap().into_inner();
        assert!(r.frames.len() > 10);
        // Many sessions each keeping such a response stay within budget.
        for seed in 0..4 {
            let s = create(&mut c, "stick", seed).await.session_id;
            let mut req = small.clone();
            req.session_id = s;
            c.step(req).await.unwrap();
        }
        server.shutdown().await;
    });
}

#[test]
fn long_input_comes_back_cut_short_under_its_own_status() {
    let rt = runtime();
    rt.block_on(async {
        let server = TestServer::start(ServerConfig::default()).await;
        let mut c = server.client().await;
        let long = "x".repeat(60_000);
        let e = c.step(step(&long, 0, 0)).await.unwrap_err();
        assert_eq!(e.code(), Code::NotFound, "{}", e.message().len());
        assert!(e.message().len() < 400, "{}", e.message().len());
        let e = c
            .create_session(v1::CreateSessionRequest {
                object: long.clone(),
                ..Default::default()
            })
            .await
            .unwrap_err();
        assert_eq!(e.code(), Code::InvalidArgument);
        assert!(e.message().len() < 400, "{}", e.message().len());
        assert!(e.message().contains("60000 bytes"), "{}", e.message());
        server.shutdown().await;
    });
}

#[test]
fn the_bearer_scheme_is_read_in_any_case_and_only_the_token_matches() {
    let rt = runtime();
    rt.block_on(async {
        let server = TestServer::start(ServerConfig {
            token: Some("s3cret-token".into()),
            ..Default::default()
        })
        .await;
        let mut c = server.client().await;
        let with = |auth: &str| {
            let mut r = Request::new(v1::CreateSessionRequest {
                object: "stick".into(),
                ..Default::default()
            });
            r.metadata_mut()
                .insert("authorization", auth.parse().unwrap());
            r
        };
        for good in [
            "Bearer s3cret-token",
            "bearer s3cret-token",
            "BEARER s3cret-token",
        ] {
            c.create_session(with(good)).await.unwrap();
        }
        for bad in [
            "Bearer s3cret-toke",
            "Bearer s3cret-tokenx",
            "Bearer ",
            "Basic s3cret-token",
            "s3cret-token",
        ] {
            let e = c.create_session(with(bad)).await.unwrap_err();
            assert_eq!(e.code(), Code::Unauthenticated, "{bad:?}");
            // Another scheme is named as the fault, and no part of what was
            // sent is echoed.
            let scheme = !bad.to_ascii_lowercase().starts_with("bearer");
            assert_eq!(
                e.message().contains("not of the Bearer scheme"),
                scheme,
                "{bad:?}: {}",
                e.message()
            );
            assert!(!e.message().contains("s3cret"), "{}", e.message());
        }
        server.shutdown().await;
    });
}

#[test]
fn shutdown_ends_by_its_deadline_despite_a_silent_connection() {
    let rt = runtime();
    rt.block_on(async {
        let server = TestServer::start(ServerConfig {
            shutdown_timeout: Duration::from_millis(500),
            ..Default::default()
        })
        .await;
        // A client that connects and never says a word.
        let _silent = tokio::net::TcpStream::connect(server.addr).await.unwrap();
        // An answer on a later connection: the server has accepted the
        // silent one, as it accepts connections in the order they came.
        let mut c = server.client().await;
        c.get_spec(v1::GetSpecRequest {}).await.unwrap();
        let t = Instant::now();
        tokio::time::timeout(Duration::from_secs(5), server.shutdown())
            .await
            .expect("shutdown hung");
        assert!(t.elapsed() < Duration::from_secs(3), "{:?}", t.elapsed());
    });
}

#[test]
fn a_lost_session_is_rebuilt_bit_for_bit() {
    let rt = runtime();
    let metrics = metrics_addr();
    let server = rt.block_on(TestServer::start(ServerConfig {
        idle_timeout: Duration::from_millis(300),
        metrics: Some(metrics),
        ..Default::default()
    }));
    let conn = Target {
        url: server.url(),
        token: None,
        ca_cert: None,
        ca_option: "--ca-cert",
    };
    let mut env = GrpcEnv::new(&conn, "stick", 3, 0, Box::new(|_| {})).unwrap();
    env.step_raw(ACTIONS[8]).unwrap();
    // Left idle, the env's session (the server's only one) expires.
    rt.block_on(until_no_session_is_open(metrics));
    // The session expired: the env rebuilds its world in a new session
    // (its checkpoint restored, the touch replayed) and runs the behavior.
    let r = env.step_raw(ACTIONS[13]).unwrap();
    assert_eq!(env.recovered, 1);
    assert!(!r.object_out_of_reach);
    // What an undisturbed session of the same seed gives, bit for bit.
    let mut twin = GrpcEnv::new(&conn, "stick", 3, 0, Box::new(|_| {})).unwrap();
    twin.step_raw(ACTIONS[8]).unwrap();
    let expected = twin.step_raw(ACTIONS[13]).unwrap();
    let bits = |o: &Option<affordance_proto::v1::Observation>| {
        o.as_ref()
            .map(|o| o.values.iter().map(|v| v.to_bits()).collect::<Vec<_>>())
    };
    assert_eq!(bits(&r.observation), bits(&expected.observation));
    assert_eq!(
        r.observation.as_ref().map(|o| o.sim_time.to_bits()),
        expected.observation.as_ref().map(|o| o.sim_time.to_bits())
    );
}

#[test]
fn a_ca_certificate_used_as_the_servers_own_fails_at_once_with_what_to_do() {
    let rt = runtime();
    for ca in [false, true] {
        let (cert, key) = certificate::certificate(ca);
        let server = rt.block_on(TestServer::start(ServerConfig {
            tls: Some((cert.clone(), key)),
            ..Default::default()
        }));
        let conn = Target {
            url: format!("https://localhost:{}", server.addr.port()),
            token: None,
            ca_cert: Some(cert),
            ca_option: "--ca-cert",
        };
        let t = Instant::now();
        let result = GrpcEnv::new(&conn, "stick", 1, 0, Box::new(|_| {}));
        match (ca, result) {
            (false, Ok(mut env)) => {
                env.step_raw(ACTIONS[0]).unwrap();
            }
            (true, Err(EnvError::Certificate(m))) => {
                assert!(m.contains("CA:TRUE"), "{m}");
                assert!(m.contains("basicConstraints=critical,CA:FALSE"), "{m}");
                assert!(t.elapsed() < Duration::from_secs(5), "{:?}", t.elapsed());
            }
            (ca, r) => panic!("CA {ca}: {:?}", r.err()),
        }
        drop(server);
    }
}

#[test]
fn a_connection_that_says_nothing_is_closed() {
    use tokio::io::AsyncReadExt;
    let rt = runtime();
    rt.block_on(async {
        // The handshake's timeout far beyond the test: what closes the
        // connection is its silence.
        let server = TestServer::start(ServerConfig {
            connection_silence: Duration::from_millis(500),
            handshake_timeout: Duration::from_secs(600),
            max_connections: 1,
            ..Default::default()
        })
        .await;
        let mut silent = tokio::net::TcpStream::connect(server.addr).await.unwrap();
        {
            use tokio::io::AsyncWriteExt;
            silent
                .write_all(b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n")
                .await
                .unwrap();
        }
        let mut buf = [0u8; 64];
        let t = Instant::now();
        // The server closes it: the read ends (EOF or reset) instead of
        // waiting for ever.
        let closed = tokio::time::timeout(Duration::from_secs(5), async {
            loop {
                match silent.read(&mut buf).await {
                    Ok(0) | Err(_) => break,
                    Ok(_) => {}
                }
            }
        })
        .await;
        assert!(closed.is_ok(), "a silent connection held its place");
        assert!(
            t.elapsed() >= Duration::from_millis(250),
            "{:?}",
            t.elapsed()
        );
        // Its place is free for a real client, which keeps its connection
        // while it talks.
        let mut c = server.client().await;
        for _ in 0..3 {
            c.get_spec(v1::GetSpecRequest {}).await.unwrap();
            tokio::time::sleep(Duration::from_millis(200)).await;
        }
        server.shutdown().await;
    });
}

#[test]
fn a_request_id_answers_only_a_repeat_of_its_own_request() {
    let rt = runtime();
    rt.block_on(async {
        let server = TestServer::start(ServerConfig::default()).await;
        let mut c = server.client().await;
        let id = create(&mut c, "stick", 2).await.session_id;
        c.step(step(&id, 8, 5)).await.unwrap();
        // Another behavior under the same id is not answered with the kept
        // response, nor run: it is refused.
        let e = c.step(step(&id, 13, 5)).await.unwrap_err();
        assert_eq!(e.code(), Code::InvalidArgument, "{e}");
        assert!(e.message().contains("request_id 5"), "{e}");
        let reset = v1::ResetRequest {
            session_id: id.clone(),
            request_id: 5,
            ..Default::default()
        };
        assert_eq!(
            c.reset(reset).await.unwrap_err().code(),
            Code::InvalidArgument
        );
        // A CreateSession id likewise.
        let made = |object: &str| v1::CreateSessionRequest {
            object: object.into(),
            request_id: 77,
            ..Default::default()
        };
        c.create_session(made("stick")).await.unwrap();
        let e = c.create_session(made("mallet")).await.unwrap_err();
        assert_eq!(e.code(), Code::InvalidArgument, "{e}");
        server.shutdown().await;
    });
}

#[test]
fn an_older_request_id_is_refused_and_so_is_a_retry_from_before_a_restore() {
    let rt = runtime();
    rt.block_on(async {
        let server = TestServer::start(ServerConfig::default()).await;
        let mut c = server.client().await;
        let id = create(&mut c, "stick", 2).await.session_id;
        c.step(step(&id, 8, 50)).await.unwrap();
        let kept = c.step(step(&id, 13, 51)).await.unwrap().into_inner();
        // 50 again, delayed behind 51: refused, not run.
        let e = c.step(step(&id, 8, 50)).await.unwrap_err();
        assert_eq!(e.code(), Code::FailedPrecondition, "{e}");
        assert!(
            e.message()
                .contains("older than the session's last request (51)"),
            "{e}"
        );
        // 51 again is a retry: its kept response, nothing run.
        let again = c.step(step(&id, 13, 51)).await.unwrap().into_inner();
        assert_eq!(again, kept);
        // After a Restore, a retry of a request from before it is refused.
        let state = c
            .snapshot(v1::SnapshotRequest {
                session_id: id.clone(),
            })
            .await
            .unwrap()
            .into_inner()
            .state;
        c.restore(v1::RestoreRequest {
            session_id: id.clone(),
            state,
        })
        .await
        .unwrap();
        let e = c.step(step(&id, 13, 51)).await.unwrap_err();
        assert_eq!(e.code(), Code::FailedPrecondition, "{e}");
        assert!(e.message().contains("no longer kept"), "{e}");
        c.step(step(&id, 10, 52)).await.unwrap();
        server.shutdown().await;
    });
}

#[test]
fn kept_frames_give_way_to_a_new_request_that_needs_the_budget() {
    let rt = runtime();
    rt.block_on(async {
        let server = TestServer::start(ServerConfig {
            frame_budget_mib: 9,
            ..Default::default()
        })
        .await;
        let mut c = server.client().await;
        // 240 frames of 128 × 96 at most: 8.4 MiB asked of 9.
        let framed = |session: &str, request_id: u64| {
            let mut r = slow_step(session, request_id);
            r.frames.as_mut().unwrap().settings = Some(v1::RenderSettings {
                width: 128,
                height: 96,
                format: v1::ImageFormat::Rgb as i32,
                ..Default::default()
            });
            r
        };
        let a = create(&mut c, "stick", 1).await.session_id;
        let first = c.step(framed(&a, 1)).await.unwrap().into_inner();
        let held: usize = first.frames.iter().map(|f| f.data.len()).sum();
        assert!(
            held > 1 << 20,
            "the kept response holds {held} bytes: too few to need the budget"
        );
        // Another session's request needs bytes the kept response holds: the
        // kept frames are let go and the request runs.
        let b = create(&mut c, "stick", 2).await.session_id;
        c.step(framed(&b, 1)).await.unwrap();
        // A retry of the first is refused, its request having run once.
        let e = c.step(framed(&a, 1)).await.unwrap_err();
        assert_eq!(e.code(), Code::FailedPrecondition, "{e}");
        assert!(e.message().contains("no longer kept"), "{e}");
        server.shutdown().await;
    });
}
