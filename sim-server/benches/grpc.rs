//! What the network costs: one of each discrete action in-process versus
//! over loopback gRPC (trajectories included); the round trip of a cheap rpc
//! to a separate `sim-server` process; and two concurrent sessions against
//! one. Prints ratios measured in this one run.
//!
//! `cargo bench -p sim-server --bench grpc`

use std::time::{Duration, Instant};

use affordance_proto::v1::simulator_client::SimulatorClient;
use affordance_proto::v1::{self, step_request::Action};
use affordance_world::{ObjectKind, World, WorldConfig};
use sim_server::server::{Loopback, ServerConfig};
use tonic::transport::Channel;

const ROUNDS: usize = 6;

fn main() {
    // The server runs on its own multi-thread runtime, like a real one;
    // clients use current-thread runtimes, as the babbler does.
    let server_rt = tokio::runtime::Runtime::new().unwrap();
    let server = Loopback::start_on(&server_rt, ServerConfig::default()).unwrap();
    let url = server.url();

    overhead(&url);
    latency();
    scaling(&url);
}

fn client_rt() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap()
}

async fn connect(url: &str) -> SimulatorClient<Channel> {
    SimulatorClient::connect(url.to_string()).await.unwrap()
}

/// Per action: in-process time, gRPC time (summed over the rounds).
fn overhead(url: &str) {
    let mut local = [Duration::ZERO; 14];
    let mut remote = [Duration::ZERO; 14];
    let rt = client_rt();
    let mut c = rt.block_on(connect(url));
    // Round 0 warms both paths up (threads of the blocking pool, allocator
    // arenas, connection) and is not counted.
    for round in 0..=ROUNDS {
        if round == 1 {
            local = [Duration::ZERO; 14];
            remote = [Duration::ZERO; 14];
        }
        let seed = round as u64;
        let mut w = World::new(WorldConfig::new(ObjectKind::Stick).seed(seed)).unwrap();
        for (i, t) in local.iter_mut().enumerate() {
            let start = Instant::now();
            std::hint::black_box(w.step_action(i as u32).unwrap());
            *t += start.elapsed();
        }
        let id = rt
            .block_on(c.create_session(v1::CreateSessionRequest {
                object: "stick".into(),
                seed,
                ..Default::default()
            }))
            .unwrap()
            .into_inner()
            .session_id;
        for (i, t) in remote.iter_mut().enumerate() {
            let req = v1::StepRequest {
                request_id: 0,
                session_id: id.clone(),
                action: Some(Action::Discrete(i as u32)),
                include_trajectory: true,
                frames: None,
            };
            let start = Instant::now();
            std::hint::black_box(rt.block_on(c.step(req)).unwrap());
            *t += start.elapsed();
        }
        rt.block_on(c.close_session(v1::CloseSessionRequest { session_id: id }))
            .unwrap();
    }
    let total_local: Duration = local.iter().sum();
    let total_remote: Duration = remote.iter().sum();
    println!(
        "step over loopback gRPC vs in-process, 14 actions x {ROUNDS} rounds, trajectories included: {:.1} ms vs {:.1} ms, ratio {:.3}",
        total_remote.as_secs_f64() * 1e3,
        total_local.as_secs_f64() * 1e3,
        total_remote.as_secs_f64() / total_local.as_secs_f64()
    );
    for i in 0..14 {
        println!(
            "  {:<20} in-process {:>7.2} ms, gRPC {:>7.2} ms per call",
            affordance_world::ACTIONS[i].to_string(),
            local[i].as_secs_f64() * 1e3 / ROUNDS as f64,
            remote[i].as_secs_f64() * 1e3 / ROUNDS as f64
        );
    }
    let (worst, ratio) = (0..14)
        .map(|i| (i, remote[i].as_secs_f64() / local[i].as_secs_f64()))
        .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
    println!(
        "  worst single action: {} ({}), ratio {ratio:.3}",
        worst,
        affordance_world::ACTIONS[worst]
    );
}

/// p50 and p99 of GetSpec against a separate sim-server process.
fn latency() {
    let exe = env!("CARGO_BIN_EXE_sim-server");
    let port = {
        let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        l.local_addr().unwrap().port()
    };
    let mut child = std::process::Command::new(exe)
        .args(["--listen", &format!("127.0.0.1:{port}")])
        .env("RUST_LOG", "warn")
        .spawn()
        .unwrap();
    let url = format!("http://127.0.0.1:{port}");
    let rt = client_rt();
    let mut c = rt.block_on(async {
        for _ in 0..100 {
            if let Ok(c) = SimulatorClient::connect(url.clone()).await {
                return c;
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
        panic!("the sim-server process did not start");
    });
    let quantiles = |mut times: Vec<Duration>| {
        times.sort();
        let at = |q: f64| times[((times.len() - 1) as f64 * q) as usize].as_secs_f64() * 1e6;
        (at(0.5), at(0.99))
    };
    let (p50, p99) = quantiles(
        (0..3000)
            .map(|_| {
                let start = Instant::now();
                rt.block_on(c.close_session(v1::CloseSessionRequest {
                    session_id: "none".into(),
                }))
                .unwrap_err();
                start.elapsed()
            })
            .skip(500)
            .collect(),
    );
    println!(
        "cheap rpc (CloseSession of an unknown id) to a separate sim-server process: p50 {p50:.0} µs, p99 {p99:.0} µs (client: tokio current-thread; server: tokio multi-thread)"
    );
    // A Step that takes one physics step (open-gripper with the gripper
    // already open), asked again as soon as it is answered: the network and
    // the session's thread, nearly no physics.
    let session = rt
        .block_on(c.create_session(v1::CreateSessionRequest {
            object: "stick".into(),
            seed: 1,
            ..Default::default()
        }))
        .unwrap()
        .into_inner()
        .session_id;
    let open = |c: &mut SimulatorClient<Channel>| {
        let start = Instant::now();
        let r = rt
            .block_on(c.step(v1::StepRequest {
                session_id: session.clone(),
                action: Some(Action::Discrete(12)),
                ..Default::default()
            }))
            .unwrap()
            .into_inner();
        (start.elapsed(), r.steps)
    };
    open(&mut c);
    let mut steps = 0;
    let (p50, p99) = quantiles(
        (0..3000)
            .map(|_| {
                let (t, n) = open(&mut c);
                steps = steps.max(n);
                t
            })
            .skip(500)
            .collect(),
    );
    println!(
        "a Step of {steps} physics step(s), asked again at once, to the same process: p50 {p50:.0} µs, p99 {p99:.0} µs"
    );
    let _ = child.kill();
    let _ = child.wait();
}

/// Simulated seconds per wall second: one session alone, then two at once.
fn scaling(url: &str) {
    let run = |sessions: usize| {
        let start = Instant::now();
        let threads: Vec<_> = (0..sessions)
            .map(|k| {
                let url = url.to_string();
                std::thread::spawn(move || {
                    let rt = client_rt();
                    rt.block_on(async {
                        let mut c = connect(&url).await;
                        let id = c
                            .create_session(v1::CreateSessionRequest {
                                object: "dumbbell".into(),
                                seed: k as u64,
                                ..Default::default()
                            })
                            .await
                            .unwrap()
                            .into_inner()
                            .session_id;
                        let mut sim = 0.0;
                        for round in 0..4 {
                            for i in 0..14u32 {
                                let r = c
                                    .step(v1::StepRequest {
                                        request_id: 0,
                                        session_id: id.clone(),
                                        action: Some(Action::Discrete((i + round) % 14)),
                                        include_trajectory: false,
                                        frames: None,
                                    })
                                    .await
                                    .unwrap()
                                    .into_inner();
                                sim = r.observation.unwrap().sim_time;
                            }
                        }
                        sim
                    })
                })
            })
            .collect();
        let sim: f64 = threads.into_iter().map(|t| t.join().unwrap()).sum();
        sim / start.elapsed().as_secs_f64()
    };
    // The same work with no server: what the machine itself gives.
    let local = |sessions: usize| {
        let start = Instant::now();
        let threads: Vec<_> = (0..sessions)
            .map(|k| {
                std::thread::spawn(move || {
                    let mut w =
                        World::new(WorldConfig::new(ObjectKind::Dumbbell).seed(k as u64)).unwrap();
                    for round in 0..4 {
                        for i in 0..14u32 {
                            w.step_action((i + round) % 14).unwrap();
                        }
                    }
                    w.sim_time()
                })
            })
            .collect();
        let sim: f64 = threads.into_iter().map(|t| t.join().unwrap()).sum();
        sim / start.elapsed().as_secs_f64()
    };
    let (l1, l2) = (local(1), local(2));
    println!(
        "in-process threads, no server: one world {l1:.0}, two worlds {l2:.0} simulated s per wall s, ratio {:.2}",
        l2 / l1
    );
    let one = run(1);
    let two = run(2);
    println!(
        "simulated seconds per wall second: one session {one:.0}, two concurrent sessions {two:.0}, ratio {:.2}",
        two / one
    );
}
