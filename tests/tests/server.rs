//! The gRPC server end to end: a server in this process on port 0 (with a
//! shutdown channel), real clients over loopback. Proves sessions for every
//! object, every action, the observation layout, trajectories on request,
//! every error case with its status code, tokens, closing and expiry, and
//! that concurrent sessions give what the same sessions give one by one;
//! StepSequence against the same Steps, its refusals and its retry; Render
//! and the frames of a Step.

use std::time::Duration;

use affordance_proto::v1::simulator_client::SimulatorClient;
use affordance_proto::v1::{self, step_request::Action};
use e2e_tests::health::{HealthCheckRequest, HealthClient};
use e2e_tests::{TestServer, create};
use sim_server::server::ServerConfig;
use tonic::transport::Channel;
use tonic::{Code, Request};

const OBJECTS: [(&str, u32); 7] = [
    ("stick", 8),
    ("spindle", 16),
    ("mallet", 16),
    ("dumbbell", 24),
    ("beam", 8),
    ("h-frame", 24),
    ("pi-frame", 24),
];

fn discrete(session_id: &str, index: u32, include_trajectory: bool) -> v1::StepRequest {
    v1::StepRequest {
        request_id: 0,
        session_id: session_id.into(),
        action: Some(Action::Discrete(index)),
        include_trajectory,
        frames: None,
    }
}

fn behavior(session_id: &str, kind: i32, parameter: f64) -> v1::StepRequest {
    v1::StepRequest {
        request_id: 0,
        session_id: session_id.into(),
        action: Some(Action::Behavior(v1::Behavior { kind, parameter })),
        include_trajectory: false,
        frames: None,
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_spec_describes_actions_objects_and_the_layout() {
    let server = TestServer::start(ServerConfig::default()).await;
    let spec = server
        .client()
        .await
        .get_spec(v1::GetSpecRequest {})
        .await
        .unwrap()
        .into_inner();
    assert_eq!(spec.actions.len(), 14);
    assert_eq!(spec.actions[8].text, "touch-object(0)");
    assert_eq!(spec.behaviors.len(), 9);
    let rotate = &spec.behaviors[1];
    assert_eq!(
        (rotate.name.as_str(), rotate.unit.as_str()),
        ("rotate-arm", "deg")
    );
    assert!(rotate.min < -20.0 && rotate.max > 20.0);
    assert_eq!(rotate.time_limit_steps, 1200);
    assert_eq!(spec.behaviors[4].time_limit_steps, 2400, "touch-object");
    let objects: Vec<(&str, u32)> = spec
        .objects
        .iter()
        .map(|o| (o.name.as_str(), o.corner_count))
        .collect();
    assert_eq!(objects, OBJECTS);
    assert_eq!(spec.low.len(), 149);
    assert_eq!(spec.high.len(), 149);
    assert!(spec.low.iter().zip(&spec.high).all(|(l, h)| l < h));
    assert_eq!(spec.marker_names.len(), 23);
    assert_eq!(spec.tactile_names[4], "palm");
    let frames: Vec<&str> = spec.frames.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(frames, ["arm", "wrist"]);
    assert_eq!(spec.dt, 0.005);
    assert_eq!(spec.camera_position, [0.35, 0.0, 1.5]);
    assert_eq!(spec.max_sequence, 64);
    assert_eq!(spec.max_sequence_trajectory_bytes, 3 << 20);
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sessions_for_every_object_by_seed_and_by_placement() {
    let server = TestServer::start(ServerConfig::default()).await;
    let mut c = server.client().await;
    for (object, corners) in OBJECTS {
        let by_seed = create(&mut c, object, 11).await;
        let obs = by_seed.observation.unwrap();
        assert_eq!(obs.values.len(), 149, "{object}");
        assert_eq!(obs.corner_count, corners, "{object}");
        let placed = c
            .create_session(v1::CreateSessionRequest {
                object: object.into(),
                seed: 0,
                sample_every: 0,
                placement: Some(v1::Placement {
                    x: 0.3,
                    y: 0.05,
                    yaw: 0.4,
                }),
                request_id: 0,
            })
            .await
            .unwrap()
            .into_inner();
        let step = c
            .step(discrete(&placed.session_id, 0, false))
            .await
            .unwrap()
            .into_inner();
        let origin = step.true_state.unwrap().object_position;
        assert!(
            (origin[0] - 0.3).abs() < 0.01 && (origin[1] - 0.05).abs() < 0.01,
            "{object}: {origin:?}"
        );
    }
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_discrete_action_runs_and_trajectories_come_only_when_asked() {
    let server = TestServer::start(ServerConfig::default()).await;
    let mut c = server.client().await;
    let s = create(&mut c, "stick", 3).await;
    let mut previous = s.observation.unwrap();
    for index in 0..14 {
        let with = index % 2 == 0;
        let r = c
            .step(discrete(&s.session_id, index, with))
            .await
            .unwrap()
            .into_inner();
        let obs = r.observation.unwrap();
        assert_eq!(obs.values.len(), 149);
        assert_ne!(r.outcome, v1::Outcome::Unspecified as i32, "action {index}");
        assert!(r.steps > 0);
        assert!(obs.sim_time > previous.sim_time);
        if with {
            let t = &r.trajectory;
            assert!(t.len() >= 2, "action {index}");
            assert_eq!(t[0], previous, "action {index}: first sample");
            assert_eq!(t[t.len() - 1], obs, "action {index}: last sample");
        } else {
            assert!(r.trajectory.is_empty(), "action {index}");
        }
        previous = obs;
    }
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_requests_get_their_status_codes() {
    let server = TestServer::start(ServerConfig {
        max_sessions: 3,
        ..Default::default()
    })
    .await;
    let mut c = server.client().await;
    let s = create(&mut c, "stick", 1).await.session_id;

    let code_of = |r: Result<tonic::Response<v1::StepResponse>, tonic::Status>| {
        let e = r.unwrap_err();
        assert!(!e.message().is_empty());
        (e.code(), e.message().to_string())
    };
    let cases: Vec<(v1::StepRequest, Code, &str)> = vec![
        (
            discrete(&s, 14, false),
            Code::InvalidArgument,
            "outside 0..=13",
        ),
        (behavior(&s, 0, 0.0), Code::InvalidArgument, "kind 0"),
        (behavior(&s, 42, 0.0), Code::InvalidArgument, "kind 42"),
        (
            behavior(&s, v1::BehaviorKind::RotateArm as i32, 91.0),
            Code::InvalidArgument,
            "-90..=90",
        ),
        (
            behavior(&s, v1::BehaviorKind::TouchObject as i32, f64::NAN),
            Code::InvalidArgument,
            "finite",
        ),
        (
            behavior(&s, v1::BehaviorKind::CloseGripper as i32, f64::INFINITY),
            Code::InvalidArgument,
            "finite",
        ),
        (
            v1::StepRequest {
                request_id: 0,
                session_id: s.clone(),
                action: None,
                include_trajectory: false,
                frames: None,
            },
            Code::InvalidArgument,
            "no action",
        ),
        (
            discrete("no-such-session", 0, false),
            Code::NotFound,
            "does not exist",
        ),
    ];
    for (req, code, needle) in cases {
        let (got, message) = code_of(c.step(req).await);
        assert_eq!(got, code, "{message}");
        assert!(message.contains(needle), "{message:?} lacks {needle:?}");
    }

    let create_err = |object: &str, sample_every: u32, placement: Option<v1::Placement>| {
        v1::CreateSessionRequest {
            object: object.into(),
            seed: 1,
            sample_every,
            placement,
            request_id: 0,
        }
    };
    let bad_creates = [
        (create_err("hammer", 0, None), "unknown object"),
        (create_err("stick", 5000, None), "sample_every"),
        (
            create_err(
                "stick",
                0,
                Some(v1::Placement {
                    x: 2.0,
                    y: 0.0,
                    yaw: 0.0,
                }),
            ),
            "placement",
        ),
        (
            create_err(
                "stick",
                0,
                Some(v1::Placement {
                    x: 0.3,
                    y: 0.0,
                    yaw: f64::NAN,
                }),
            ),
            "not finite",
        ),
    ];
    for (req, needle) in bad_creates {
        let e = c.create_session(req).await.unwrap_err();
        assert_eq!(e.code(), Code::InvalidArgument, "{}", e.message());
        assert!(
            e.message().contains(needle),
            "{:?} lacks {needle:?}",
            e.message()
        );
    }
    let e = c
        .reset(v1::ResetRequest {
            session_id: s.clone(),
            object: "anvil".into(),
            ..Default::default()
        })
        .await
        .unwrap_err();
    assert_eq!(e.code(), Code::InvalidArgument);

    // The session survived all of that.
    c.step(discrete(&s, 8, false)).await.unwrap();

    // Past --max-sessions.
    create(&mut c, "beam", 1).await;
    create(&mut c, "beam", 2).await;
    let e = c
        .create_session(create_err("beam", 0, None))
        .await
        .unwrap_err();
    assert_eq!(e.code(), Code::ResourceExhausted, "{}", e.message());

    // Closing frees a place; a closed session is gone.
    c.close_session(v1::CloseSessionRequest {
        session_id: s.clone(),
    })
    .await
    .unwrap();
    let e = c.step(discrete(&s, 0, false)).await.unwrap_err();
    assert_eq!(e.code(), Code::NotFound);
    let e = c
        .close_session(v1::CloseSessionRequest { session_id: s })
        .await
        .unwrap_err();
    assert_eq!(e.code(), Code::NotFound);
    create(&mut c, "beam", 3).await;
    server.shutdown().await;
}

fn sequence(session_id: &str, actions: Vec<v1::SequenceAction>) -> v1::StepSequenceRequest {
    v1::StepSequenceRequest {
        session_id: session_id.into(),
        actions,
        include_trajectory: true,
        request_id: 0,
    }
}

fn in_sequence(index: u32) -> v1::SequenceAction {
    v1::SequenceAction {
        action: Some(v1::sequence_action::Action::Discrete(index)),
    }
}

/// Runs action `index` in session `a` and in its twin `b`, and checks that
/// they answer alike: the same requests have run in both.
async fn assert_twins(c: &mut SimulatorClient<Channel>, a: &str, b: &str, index: u32) {
    let x = c
        .step(discrete(a, index, false))
        .await
        .unwrap()
        .into_inner();
    let y = c
        .step(discrete(b, index, false))
        .await
        .unwrap()
        .into_inner();
    assert_eq!(x, y, "action {index} in {a} and in its twin");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_step_sequence_answers_as_its_steps_would() {
    let server = TestServer::start(ServerConfig::default()).await;
    let mut c = server.client().await;
    let by_steps = create(&mut c, "stick", 5).await.session_id;
    let by_sequence = create(&mut c, "stick", 5).await.session_id;
    // The holding cycle, its lift given as a behavior with a parameter.
    let cycle = affordance_world::HOLDING_CYCLE;
    let mut steps = Vec::new();
    for &index in &cycle {
        let r = c.step(discrete(&by_steps, index, true)).await.unwrap();
        steps.push(r.into_inner());
    }
    let mut actions: Vec<v1::SequenceAction> = cycle.iter().map(|&i| in_sequence(i)).collect();
    actions[2] = v1::SequenceAction {
        action: Some(v1::sequence_action::Action::Behavior(v1::Behavior {
            kind: v1::BehaviorKind::LiftArm as i32,
            parameter: 20.0,
        })),
    };
    let r = c
        .step_sequence(sequence(&by_sequence, actions))
        .await
        .unwrap()
        .into_inner();
    assert_eq!(r.stopped, "");
    assert_eq!(r.steps.len(), cycle.len());
    for (i, (a, b)) in steps.iter().zip(&r.steps).enumerate() {
        assert_eq!(a, b, "behavior {i} of the cycle");
        assert!(b.trajectory.len() >= 2, "behavior {i}: its samples");
    }
    // The stick was up from the lift (2) to the lowering (7).
    for (i, step) in r.steps.iter().enumerate() {
        let z = step.true_state.as_ref().unwrap().object_position[2];
        assert_eq!(z > 0.1, (2..7).contains(&i), "behavior {i}: z {z}");
    }
    // Without include_trajectory, no samples; the session goes on from
    // where the sequence left it, as after the Steps.
    let mut once = sequence(&by_sequence, vec![in_sequence(0)]);
    once.include_trajectory = false;
    let r = c.step_sequence(once).await.unwrap().into_inner();
    assert!(r.steps[0].trajectory.is_empty());
    let after = c.step(discrete(&by_steps, 0, false)).await.unwrap();
    assert_eq!(r.steps[0], after.into_inner());
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_bad_step_sequence_is_refused_whole_and_runs_nothing() {
    let server = TestServer::start(ServerConfig::default()).await;
    let mut c = server.client().await;
    let s = create(&mut c, "stick", 2).await.session_id;
    let twin = create(&mut c, "stick", 2).await.session_id;
    let kind = |kind: v1::BehaviorKind, parameter: f64| v1::SequenceAction {
        action: Some(v1::sequence_action::Action::Behavior(v1::Behavior {
            kind: kind as i32,
            parameter,
        })),
    };
    let cases: Vec<(v1::StepSequenceRequest, Code, &str)> = vec![
        (
            sequence(&s, Vec::new()),
            Code::InvalidArgument,
            "has 0 behaviors",
        ),
        (
            sequence(&s, vec![in_sequence(0); 65]),
            Code::InvalidArgument,
            "has 65 behaviors: give 1 to 64",
        ),
        (
            sequence(&s, vec![in_sequence(8), in_sequence(13), in_sequence(14)]),
            Code::InvalidArgument,
            "behavior 2 of the sequence (from 0)",
        ),
        (
            sequence(
                &s,
                vec![in_sequence(8), kind(v1::BehaviorKind::RotateArm, 91.0)],
            ),
            Code::InvalidArgument,
            "-90..=90",
        ),
        (
            sequence(&s, vec![v1::SequenceAction { action: None }]),
            Code::InvalidArgument,
            "behavior 0 of the sequence (from 0): the request has no action",
        ),
        (
            sequence(&s, vec![kind(v1::BehaviorKind::Unspecified, 0.0)]),
            Code::InvalidArgument,
            "kind 0",
        ),
        (
            sequence("no-such-session", vec![in_sequence(0)]),
            Code::NotFound,
            "does not exist",
        ),
    ];
    for (req, code, needle) in cases {
        let e = c.step_sequence(req).await.unwrap_err();
        assert_eq!(e.code(), code, "{}", e.message());
        assert!(
            e.message().contains(needle),
            "{:?} lacks {needle:?}",
            e.message()
        );
    }
    // Nothing ran: the session's next behavior is its twin's first.
    assert_twins(&mut c, &s, &twin, 8).await;
    // 64 behaviors are taken; with their trajectories, 64 touches could
    // pass 3 MiB of samples and are refused before any runs.
    let mut touches = sequence(&s, vec![in_sequence(8); 64]);
    let e = c.step_sequence(touches.clone()).await.unwrap_err();
    assert_eq!(e.code(), Code::InvalidArgument, "{}", e.message());
    assert!(e.message().contains("at most 3 MiB"), "{}", e.message());
    assert_twins(&mut c, &s, &twin, 13).await;
    touches.include_trajectory = false;
    let r = c.step_sequence(touches).await.unwrap().into_inner();
    assert_eq!(r.steps.len(), 64);
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_retried_step_sequence_runs_once() {
    let server = TestServer::start(ServerConfig::default()).await;
    let mut c = server.client().await;
    let s = create(&mut c, "stick", 4).await.session_id;
    let twin = create(&mut c, "stick", 4).await.session_id;
    let mut req = sequence(&s, vec![in_sequence(8), in_sequence(13), in_sequence(10)]);
    req.request_id = 9;
    let first = c.step_sequence(req.clone()).await.unwrap().into_inner();
    let again = c.step_sequence(req.clone()).await.unwrap().into_inner();
    assert_eq!(first, again);
    // Another request under id 9 is refused, a Step or another sequence.
    let mut step = discrete(&s, 0, false);
    step.request_id = 9;
    assert_eq!(
        c.step(step).await.unwrap_err().code(),
        Code::InvalidArgument
    );
    let mut other = req.clone();
    other.actions.pop();
    let e = c.step_sequence(other).await.unwrap_err();
    assert_eq!(e.code(), Code::InvalidArgument, "{}", e.message());
    assert!(e.message().contains("request_id 9"), "{}", e.message());
    // The sequence ran once: the twin, run once, is where the session is.
    let mut once = sequence(&twin, req.actions.clone());
    once.request_id = 1;
    c.step_sequence(once).await.unwrap();
    assert_twins(&mut c, &s, &twin, 12).await;
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_token_guards_the_simulator_but_not_health() {
    let server = TestServer::start(ServerConfig {
        token: Some("s3cret".into()),
        ..Default::default()
    })
    .await;
    let mut c = server.client().await;
    let e = c.get_spec(v1::GetSpecRequest {}).await.unwrap_err();
    assert_eq!(e.code(), Code::Unauthenticated);
    assert!(e.message().contains("Bearer"), "{}", e.message());

    let with = |token: &str| {
        let mut r = Request::new(v1::GetSpecRequest {});
        r.metadata_mut()
            .insert("authorization", format!("Bearer {token}").parse().unwrap());
        r
    };
    let e = c.get_spec(with("wrong")).await.unwrap_err();
    assert_eq!(e.code(), Code::Unauthenticated);
    assert!(e.message().contains("wrong"), "{}", e.message());
    c.get_spec(with("s3cret")).await.unwrap();

    let channel = Channel::from_shared(format!("http://{}", server.addr))
        .unwrap()
        .connect()
        .await
        .unwrap();
    let mut health = HealthClient::new(channel);
    let status = health
        .check(HealthCheckRequest::default())
        .await
        .unwrap()
        .into_inner()
        .status;
    assert_eq!(status, 1, "SERVING");
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn idle_sessions_expire() {
    let idle = Duration::from_millis(200);
    let server = TestServer::start(ServerConfig {
        idle_timeout: idle,
        max_sessions: 1,
        ..Default::default()
    })
    .await;
    let mut c = server.client().await;
    let s = create(&mut c, "stick", 1).await.session_id;
    c.step(discrete(&s, 1, false)).await.unwrap();
    let last_used = std::time::Instant::now();
    // The one place is taken until the session expires: a new session is
    // refused until then (asking does not touch the idle one).
    let deadline = last_used + Duration::from_secs(60);
    loop {
        let request = v1::CreateSessionRequest {
            object: "stick".into(),
            seed: 2,
            ..Default::default()
        };
        match c.create_session(request).await {
            Ok(_) => break,
            Err(e) => assert_eq!(e.code(), Code::ResourceExhausted, "{}", e.message()),
        }
        assert!(std::time::Instant::now() < deadline, "never expired");
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    assert!(
        last_used.elapsed() >= idle,
        "expired before its idle timeout"
    );
    let e = c.step(discrete(&s, 0, false)).await.unwrap_err();
    assert_eq!(e.code(), Code::NotFound, "{}", e.message());
    server.shutdown().await;
}

/// Runs a fixed sequence in a new session; returns every observation.
async fn rollout(mut c: SimulatorClient<Channel>, object: &str, seed: u64) -> Vec<Vec<f32>> {
    let s = create(&mut c, object, seed).await;
    let mut out = vec![s.observation.unwrap().values];
    for index in [0, 8, 13, 10, 1, 12, 0] {
        let r = c
            .step(discrete(&s.session_id, index, true))
            .await
            .unwrap()
            .into_inner();
        out.extend(r.trajectory.into_iter().map(|o| o.values));
    }
    out
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn concurrent_sessions_match_the_same_sessions_run_one_by_one() {
    let server = TestServer::start(ServerConfig::default()).await;
    let runs: Vec<(&str, u64)> = OBJECTS
        .iter()
        .map(|o| o.0)
        .chain(["dumbbell"])
        .zip(20..)
        .collect();
    let mut sequential = Vec::new();
    for &(object, seed) in &runs {
        sequential.push(rollout(server.client().await, object, seed).await);
    }
    let mut tasks = Vec::new();
    for &(object, seed) in &runs {
        let c = server.client().await;
        tasks.push(tokio::spawn(async move { rollout(c, object, seed).await }));
    }
    for (i, t) in tasks.into_iter().enumerate() {
        assert_eq!(
            t.await.unwrap(),
            sequential[i],
            "session {i} differs when run concurrently"
        );
    }
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn tls_serves_clients_that_trust_the_certificate() {
    use tonic::transport::{Certificate, ClientTlsConfig};
    let cert = rcgen::generate_simple_self_signed(vec!["localhost".to_string()]).unwrap();
    let cert_pem = cert.cert.pem().into_bytes();
    let key_pem = cert.key_pair.serialize_pem().into_bytes();
    let server = TestServer::start(ServerConfig {
        tls: Some((cert_pem.clone(), key_pem)),
        ..Default::default()
    })
    .await;
    let url = format!("https://localhost:{}", server.addr.port());
    let tls = ClientTlsConfig::new()
        .ca_certificate(Certificate::from_pem(&cert_pem))
        .domain_name("localhost");
    let channel = Channel::from_shared(url.clone())
        .unwrap()
        .tls_config(tls)
        .unwrap()
        .connect()
        .await
        .unwrap();
    let spec = SimulatorClient::new(channel)
        .get_spec(v1::GetSpecRequest {})
        .await
        .unwrap();
    assert_eq!(spec.into_inner().actions.len(), 14);
    // A plain-text client gets nowhere.
    let plain = format!("http://{}", server.addr);
    let refused = match SimulatorClient::connect(plain).await {
        Ok(mut c) => c.get_spec(v1::GetSpecRequest {}).await.is_err(),
        Err(_) => true,
    };
    assert!(refused, "a plain-text client was served by a TLS server");
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn reset_places_again_keeps_or_changes_the_object_and_replays_a_seed() {
    let server = TestServer::start(ServerConfig::default()).await;
    let mut c = server.client().await;
    let fresh = create(&mut c, "stick", 77).await;
    let first = fresh.observation.unwrap();
    let id = fresh.session_id;
    c.step(discrete(&id, 8, false)).await.unwrap();
    let reset = |seed: Option<u64>, object: &str| v1::ResetRequest {
        session_id: id.clone(),
        seed,
        object: object.into(),
        placement: None,
        request_id: 0,
    };
    // The same seed gives the same placement and posture again.
    let again = c
        .reset(reset(Some(77), ""))
        .await
        .unwrap()
        .into_inner()
        .observation
        .unwrap();
    assert_eq!(again.values, first.values);
    assert!(again.sim_time > first.sim_time);
    // Without a seed, the next placement of the stream.
    let next = c
        .reset(reset(None, ""))
        .await
        .unwrap()
        .into_inner()
        .observation
        .unwrap();
    assert_ne!(next.values[77..], first.values[77..]);
    // Another object.
    let other = c
        .reset(reset(None, "dumbbell"))
        .await
        .unwrap()
        .into_inner()
        .observation
        .unwrap();
    assert_eq!(other.corner_count, 24);
    let e = c
        .reset(v1::ResetRequest {
            session_id: "nope".into(),
            ..Default::default()
        })
        .await
        .unwrap_err();
    assert_eq!(e.code(), Code::NotFound);
    server.shutdown().await;
}

fn decode_png(data: &[u8]) -> (u32, u32, Vec<u8>) {
    let mut reader = png::Decoder::new(std::io::Cursor::new(data))
        .read_info()
        .unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn render_draws_the_world_as_png_or_raw_rgb() {
    let server = TestServer::start(ServerConfig::default()).await;
    let mut c = server.client().await;
    let id = create(&mut c, "dumbbell", 3).await.session_id;
    let render = |camera: &str, width, height, format: v1::ImageFormat| v1::RenderRequest {
        session_id: id.clone(),
        settings: Some(v1::RenderSettings {
            camera: camera.into(),
            width,
            height,
            format: format as i32,
        }),
    };
    // Defaults: overhead, 320 × 240, PNG.
    let png = c
        .render(v1::RenderRequest {
            session_id: id.clone(),
            settings: None,
        })
        .await
        .unwrap()
        .into_inner()
        .image
        .unwrap();
    assert_eq!(
        (png.width, png.height, png.format),
        (320, 240, v1::ImageFormat::Png as i32)
    );
    let raw = c
        .render(render("overhead", 320, 240, v1::ImageFormat::Rgb))
        .await
        .unwrap()
        .into_inner()
        .image
        .unwrap();
    assert_eq!(raw.data.len(), 320 * 240 * 3);
    let (w, h, decoded) = decode_png(&png.data);
    assert_eq!((w, h), (320, 240));
    assert_eq!(decoded, raw.data, "PNG and raw RGB are the same picture");
    let oblique = c
        .render(render("oblique", 64, 48, v1::ImageFormat::Rgb))
        .await
        .unwrap()
        .into_inner()
        .image
        .unwrap();
    assert_eq!(
        (oblique.width, oblique.height, oblique.data.len()),
        (64, 48, 64 * 48 * 3)
    );
    for (req, needle) in [
        (render("sideways", 0, 0, v1::ImageFormat::Png), "camera"),
        (render("", 8, 240, v1::ImageFormat::Png), "16..=2048"),
        (render("", 320, 0, v1::ImageFormat::Png), "16..=2048"),
        (render("", 4000, 240, v1::ImageFormat::Png), "16..=2048"),
    ] {
        let e = c.render(req).await.unwrap_err();
        assert_eq!(e.code(), Code::InvalidArgument, "{e:?}");
        assert!(e.message().contains(needle), "{}", e.message());
    }
    let mut bad_format = render("", 0, 0, v1::ImageFormat::Png);
    bad_format.settings.as_mut().unwrap().format = 9;
    let e = c.render(bad_format).await.unwrap_err();
    assert_eq!(e.code(), Code::InvalidArgument);
    let e = c
        .render(v1::RenderRequest {
            session_id: "nope".into(),
            settings: None,
        })
        .await
        .unwrap_err();
    assert_eq!(e.code(), Code::NotFound);
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn step_returns_frames_from_inside_the_behavior() {
    let server = TestServer::start(ServerConfig::default()).await;
    let mut c = server.client().await;
    let id = create(&mut c, "stick", 2).await.session_id;
    let with_frames = |index: u32, every: u32| {
        let mut req = discrete(&id, index, true);
        req.frames = Some(v1::FrameRequest {
            every,
            settings: Some(v1::RenderSettings {
                camera: "oblique".into(),
                width: 80,
                height: 60,
                format: v1::ImageFormat::Rgb as i32,
            }),
        });
        req
    };
    // rotate-arm(+20): frames at the first sample, every 4th, and the last.
    let r = c.step(with_frames(1, 4)).await.unwrap().into_inner();
    let samples = r.trajectory.len();
    assert_eq!(
        r.frames.len(),
        samples.div_ceil(4) + usize::from((samples - 1) % 4 != 0)
    );
    assert!(r.frames.len() >= 3, "{} frames", r.frames.len());
    for f in &r.frames {
        assert_eq!((f.width, f.height, f.data.len()), (80, 60, 80 * 60 * 3));
    }
    let times: Vec<f64> = r.frames.iter().map(|f| f.sim_time).collect();
    assert!(times.windows(2).all(|w| w[0] < w[1]), "{times:?}");
    assert_eq!(times[0], r.trajectory[0].sim_time);
    assert_eq!(
        *times.last().unwrap(),
        r.observation.as_ref().unwrap().sim_time
    );
    assert_ne!(
        r.frames[0].data,
        r.frames.last().unwrap().data,
        "the arm moved"
    );
    // The frames do not change the physics: the same seed and behavior
    // without frames ends in the same observation.
    let other = create(&mut c, "stick", 2).await.session_id;
    let plain = c
        .step(discrete(&other, 1, false))
        .await
        .unwrap()
        .into_inner();
    assert_eq!(plain.observation, r.observation);
    assert!(plain.frames.is_empty());
    // Bad settings are refused before the behavior runs.
    let mut bad = with_frames(1, 1);
    bad.frames
        .as_mut()
        .unwrap()
        .settings
        .as_mut()
        .unwrap()
        .width = 5;
    let e = c.step(bad).await.unwrap_err();
    assert_eq!(e.code(), Code::InvalidArgument);
    server.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_step_retried_with_its_request_id_runs_once() {
    let server = TestServer::start(ServerConfig::default()).await;
    let mut c = server.client().await;
    let sim_time = |r: &v1::StepResponse| r.observation.as_ref().unwrap().sim_time;
    // A twin session runs touch-object(0) once, undisturbed.
    let twin = create(&mut c, "stick", 4).await.session_id;
    let once = c
        .step(discrete(&twin, 8, false))
        .await
        .unwrap()
        .into_inner();

    let id = create(&mut c, "stick", 4).await.session_id;
    let mut req = discrete(&id, 8, false);
    req.request_id = 41;
    // Frames drawn at every other sample keep the behavior (about 3 simulated
    // seconds, a few milliseconds of physics) busy well past the caller's
    // 10 ms, however fast the physics; they leave its end unchanged.
    req.frames = Some(v1::FrameRequest {
        every: 2,
        settings: Some(v1::RenderSettings {
            camera: "oblique".into(),
            width: 320,
            height: 240,
            format: v1::ImageFormat::Png as i32,
        }),
    });
    // The caller gives up 10 ms into the behavior; the world runs it to
    // its end all the same.
    let mut hasty = tonic::Request::new(req.clone());
    hasty.set_timeout(Duration::from_millis(10));
    let err = c.step(hasty).await.unwrap_err();
    assert!(
        matches!(
            err.code(),
            tonic::Code::DeadlineExceeded | tonic::Code::Cancelled
        ),
        "{err}"
    );
    // The retry, with the same id, gets that behavior's response: it ran once.
    let retried = c.step(req.clone()).await.unwrap().into_inner();
    assert_eq!(sim_time(&retried), sim_time(&once));
    assert_eq!(retried.observation, once.observation);
    // Again: still the same response, nothing more run.
    let again = c.step(req.clone()).await.unwrap().into_inner();
    assert_eq!(sim_time(&again), sim_time(&once));
    // A new id runs a new behavior; id 0 never repeats a response.
    req.request_id = 42;
    let next = c.step(req.clone()).await.unwrap().into_inner();
    assert!(sim_time(&next) > sim_time(&once));
    req.request_id = 0;
    let plain = c.step(req.clone()).await.unwrap().into_inner();
    let plain_again = c.step(req).await.unwrap().into_inner();
    assert!(sim_time(&plain_again) > sim_time(&plain));
    server.shutdown().await;
}

/// The session's state, by Snapshot.
async fn state_of(c: &mut SimulatorClient<Channel>, session_id: &str) -> Vec<u8> {
    c.snapshot(v1::SnapshotRequest {
        session_id: session_id.into(),
    })
    .await
    .unwrap()
    .into_inner()
    .state
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_restored_session_goes_on_as_the_snapshotted_one_and_bad_states_change_nothing() {
    let server = TestServer::start(ServerConfig::default()).await;
    let mut c = server.client().await;
    let spec = c
        .get_spec(v1::GetSpecRequest {})
        .await
        .unwrap()
        .into_inner();
    assert_eq!(spec.snapshot_format, affordance_world::STATE_FORMAT);
    assert!(spec.max_snapshot_bytes > 0 && spec.max_snapshot_bytes < 64 * 1024);

    let a = create(&mut c, "stick", 3).await.session_id;
    for index in [8, 13] {
        c.step(discrete(&a, index, false)).await.unwrap();
    }
    let snap = c
        .snapshot(v1::SnapshotRequest {
            session_id: a.clone(),
        })
        .await
        .unwrap()
        .into_inner();
    assert_eq!(snap.format, affordance_world::STATE_FORMAT);
    let mut expected = Vec::new();
    for index in [5, 1, 0, 8] {
        expected.push(
            c.step(discrete(&a, index, true))
                .await
                .unwrap()
                .into_inner(),
        );
    }

    // Another session, with a past of its own and a kept retry response.
    let b = create(&mut c, "stick", 9).await.session_id;
    let kept = c
        .step(v1::StepRequest {
            request_id: 41,
            ..discrete(&b, 10, true)
        })
        .await
        .unwrap()
        .into_inner();
    let b_before = state_of(&mut c, &b).await;
    let mut corrupt = snap.state.clone();
    let mid = corrupt.len() / 2;
    corrupt[mid] ^= 0x20;
    for (name, state) in [
        ("corrupt", corrupt),
        ("truncated", snap.state[..snap.state.len() - 3].to_vec()),
        ("empty", Vec::new()),
    ] {
        let e = c
            .restore(v1::RestoreRequest {
                session_id: b.clone(),
                state,
            })
            .await
            .unwrap_err();
        assert_eq!(e.code(), Code::InvalidArgument, "{name}: {}", e.message());
        let now = state_of(&mut c, &b).await;
        assert_eq!(now, b_before, "{name} changed the session");
    }
    let mallet = create(&mut c, "mallet", 1).await.session_id;
    let e = c
        .restore(v1::RestoreRequest {
            session_id: mallet,
            state: snap.state.clone(),
        })
        .await
        .unwrap_err();
    assert_eq!(e.code(), Code::FailedPrecondition, "{}", e.message());
    let e = c
        .snapshot(v1::SnapshotRequest {
            session_id: "no-such-session".into(),
        })
        .await
        .unwrap_err();
    assert_eq!(e.code(), Code::NotFound);

    let restored = c
        .restore(v1::RestoreRequest {
            session_id: b.clone(),
            state: snap.state.clone(),
        })
        .await
        .unwrap()
        .into_inner();
    assert!(restored.observation.is_some());
    // The kept response was forgotten: a retry of the request from before
    // the Restore is refused, not replayed, and the next request runs from
    // the restored world.
    let e = c
        .step(v1::StepRequest {
            request_id: 41,
            ..discrete(&b, 5, true)
        })
        .await
        .unwrap_err();
    assert_eq!(e.code(), Code::FailedPrecondition, "{}", e.message());
    let mut got = vec![
        c.step(v1::StepRequest {
            request_id: 42,
            ..discrete(&b, 5, true)
        })
        .await
        .unwrap()
        .into_inner(),
    ];
    assert_ne!(got[0], kept);
    for index in [1, 0, 8] {
        got.push(
            c.step(discrete(&b, index, true))
                .await
                .unwrap()
                .into_inner(),
        );
    }
    assert_eq!(got, expected);
    server.shutdown().await;
}
