//! What big frames cost a server: starts `sim-server` (the binary given as
//! the first argument, e.g. `target/release/sim-server`; further arguments
//! go to it), asks one Step for frames at 2048 × 2048 raw RGB, then four at
//! once on four sessions, then four after those sessions are closed, and
//! prints each request's answer and the server's peak and resident memory.
//!
//! ```sh
//! cargo build --release -p sim-server
//! cargo run --release -p e2e-tests --example frame_memory -- target/release/sim-server
//! ```

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};

use affordance_proto::v1::{self, simulator_client::SimulatorClient, step_request::Action};

/// The `VmHWM` and `VmRSS` lines of process `pid`, in MB.
fn memory(pid: u32) -> (f64, f64) {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    let field = |name: &str| {
        status
            .lines()
            .find(|l| l.starts_with(name))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|kb| kb.parse::<f64>().ok())
            .map_or(f64::NAN, |kb| kb / 1000.0)
    };
    (field("VmHWM:"), field("VmRSS:"))
}

fn big_frames(session_id: &str, request_id: u64) -> v1::StepRequest {
    v1::StepRequest {
        session_id: session_id.into(),
        action: Some(Action::Discrete(8)),
        request_id,
        frames: Some(v1::FrameRequest {
            every: 1,
            settings: Some(v1::RenderSettings {
                width: 2048,
                height: 2048,
                format: v1::ImageFormat::Rgb as i32,
                ..Default::default()
            }),
        }),
        ..Default::default()
    }
}

#[tokio::main]
async fn main() {
    let mut args = std::env::args().skip(1);
    let Some(bin) = args.next() else {
        eprintln!("usage: frame_memory PATH-TO-sim-server [server flags]");
        std::process::exit(2);
    };
    let mut server = Command::new(&bin)
        .args(["--listen", "127.0.0.1:0"])
        .args(args)
        .env("NO_COLOR", "1")
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{bin}: {e}"));
    let mut lines = BufReader::new(server.stderr.take().unwrap()).lines();
    let addr = loop {
        let line = lines.next().expect("the server stopped").unwrap();
        if let Some(rest) = line.split("addr=").nth(1) {
            break rest.split_whitespace().next().unwrap().to_string();
        }
    };
    std::thread::spawn(move || for _ in lines {});
    let pid = server.id();
    let channel = tonic::transport::Endpoint::from_shared(format!("http://{addr}"))
        .unwrap()
        .connect()
        .await
        .unwrap();
    let client = SimulatorClient::new(channel).max_decoding_message_size(512 << 20);
    let create = |mut c: SimulatorClient<tonic::transport::Channel>| async move {
        c.create_session(v1::CreateSessionRequest {
            object: "stick".into(),
            seed: 1,
            ..Default::default()
        })
        .await
        .unwrap()
        .into_inner()
        .session_id
    };
    let (hwm, rss) = memory(pid);
    println!("start: peak {hwm:.0} MB, resident {rss:.0} MB");
    for (phase, n) in [
        ("one Step", 1usize),
        ("four at once", 4),
        ("four more at once", 4),
    ] {
        let mut ids = Vec::new();
        for _ in 0..n {
            ids.push(create(client.clone()).await);
        }
        let calls: Vec<_> = ids
            .iter()
            .map(|id| {
                let mut c = client.clone();
                let req = big_frames(id, 1);
                tokio::spawn(async move {
                    match c.step(req).await {
                        Ok(r) => {
                            let r = r.into_inner();
                            let bytes: usize = r.frames.iter().map(|f| f.data.len()).sum();
                            format!(
                                "OK, {} frames, {:.0} MB",
                                r.frames.len(),
                                bytes as f64 / 1e6
                            )
                        }
                        Err(s) => format!("{:?}: {}", s.code(), s.message()),
                    }
                })
            })
            .collect();
        for call in calls {
            println!("  {phase}: {}", call.await.unwrap());
        }
        let (hwm, rss) = memory(pid);
        println!("after {phase}: peak {hwm:.0} MB, resident {rss:.0} MB");
        for id in ids {
            let mut c = client.clone();
            let _ = c
                .close_session(v1::CloseSessionRequest { session_id: id })
                .await;
        }
    }
    let _ = server.kill();
    let _ = server.wait();
}
