//! The `babbler` binary end to end, each run with its embedded server:
//! learning the dumbbell on a short budget finds a grasp (and draws its
//! plots); an interrupted run resumes without losing or duplicating entries;
//! `run --json` prints what docs/babbler.md says; `run --video` writes a GIF;
//! mistakes in what is typed exit with code 2.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn babbler() -> Command {
    Command::new(env!("CARGO_BIN_EXE_babbler"))
}

/// Runs `c` and returns its output, failing with its stderr unless it
/// succeeded.
fn succeeds(c: &mut Command) -> std::process::Output {
    let output = c.output().unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    output
}

fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("babbler-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `babbler run --object stick --seed 3 --json` with `args` after it: its JSON.
fn run_json_stick(args: &[&str]) -> serde_json::Value {
    let output = succeeds(
        babbler()
            .args(["run", "--object", "stick", "--seed", "3", "--json"])
            .args(args),
    );
    serde_json::from_slice(&output.stdout).unwrap()
}

fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn sequences(table: &serde_json::Value) -> Vec<String> {
    list(table, "entries")
}

/// The sequences of a table's `entries` or `candidates`.
fn list(table: &serde_json::Value, key: &str) -> Vec<String> {
    table[key]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| {
            e["sequence"]
                .as_array()
                .unwrap()
                .iter()
                .map(|b| b.as_str().unwrap().to_string())
                .collect::<Vec<_>>()
                .join(" ")
        })
        .collect()
}

#[test]
fn learning_the_dumbbell_finds_a_grasp_at_its_middle() {
    let out = temp_dir("dumbbell");
    let status = learn("dumbbell", "8", "4", &out, &["--plots"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    // --plots: two valid PNGs, embedded in the report.
    for name in ["entries.png", "invariants.png"] {
        let file = std::fs::File::open(out.join("plots").join(name)).unwrap();
        let reader = png::Decoder::new(std::io::BufReader::new(file))
            .read_info()
            .unwrap();
        let info = reader.info();
        assert_eq!(
            (info.width, info.height),
            babbler::plots::PLOT_SIZE,
            "{name}"
        );
        let report = std::fs::read_to_string(out.join("report.md")).unwrap();
        assert!(
            report.contains(&format!("(plots/{name})")),
            "{name} not in the report"
        );
    }
    let table = read_json(&out.join("dumbbell.json"));
    assert_eq!(table["object"], "dumbbell");
    assert_eq!(table["complete"], true);
    assert!(table["sim_seconds"].as_f64().unwrap() >= 480.0);
    assert_eq!(table["provenance"]["epsilon_cm"], 2.0);
    // How the server ran its physics, as it says, not as this build would.
    assert_eq!(
        table["provenance"]["server_version"],
        env!("CARGO_PKG_VERSION")
    );
    let solver = table["provenance"]["solver"].as_str().unwrap();
    assert!(
        solver.starts_with(
            "rapier3d 0.36, 1 iteration, 0 stabilization iterations, contacts at 60 Hz and with the table at 30 Hz"
        ) && solver.contains("allowed error 0.5 mm, prediction distance 5 mm"),
        "{solver}"
    );
    let found = sequences(&table);
    assert!(
        found
            .iter()
            .any(|s| s.contains("touch-object(0)") && s.contains("close-gripper")),
        "no grasp at the middle among {found:?}"
    );
    let mut unique = found.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), found.len(), "duplicated entries: {found:?}");
    for e in table["entries"].as_array().unwrap() {
        assert!(e["invariant_cm"]["arm"].is_number() && e["invariant_cm"]["wrist"].is_number());
        assert!(e["reproduction_rate"].is_number());
    }
    assert!(out.join("dumbbell.csv").exists());
}

/// `learn` of `object` for `sim_minutes` with `seed`, one re-test a
/// candidate, into `out`, with `extra` flags.
fn learn(object: &str, sim_minutes: &str, seed: &str, out: &Path, extra: &[&str]) -> Command {
    let mut c = babbler();
    c.args(["learn", "--object", object, "--sim-minutes", sim_minutes])
        .args(["--seed", seed, "--retests", "1"])
        .args(extra)
        .arg("--out")
        .arg(out);
    c
}

/// The checkpoint `json` once it holds a candidate, while `child` still
/// runs; fails after `deadline`.
fn first_candidate(
    json: &Path,
    child: &mut std::process::Child,
    deadline: Duration,
) -> serde_json::Value {
    let started = Instant::now();
    loop {
        assert!(
            started.elapsed() < deadline,
            "no candidate was checkpointed"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before a candidate was checkpointed"
        );
        if let Ok(text) = std::fs::read_to_string(json)
            && let Ok(v) = serde_json::from_str::<serde_json::Value>(&text)
            && !v["candidates"].as_array().unwrap().is_empty()
        {
            return v;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn an_interrupted_run_resumes_without_losing_or_duplicating_entries() {
    let out = temp_dir("resume");
    let json = out.join("h-frame.json");
    let mut child = learn("h-frame", "30", "2", &out, &[])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Stop it once its checkpoint holds a candidate (a checkpoint's
    // candidates are not re-tested yet, so none is an entry).
    let before = first_candidate(&json, &mut child, Duration::from_secs(300));
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(before["complete"], false);
    assert!(sequences(&before).is_empty(), "{before}");
    // Resuming with another detection rule would mix two rules in one table.
    let output = babbler()
        .args([
            "learn",
            "--object",
            "h-frame",
            "--seed",
            "2",
            "--retests",
            "1",
            "--resume",
            "--detect",
            "follow",
        ])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&output.stderr).contains("other settings"));

    let status = learn("h-frame", "30", "2", &out, &["--resume"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    let after = read_json(&json);
    assert_eq!(after["complete"], true);
    let old = list(&before, "candidates");
    let mut new = sequences(&after);
    new.extend(list(&after, "candidates"));
    for s in &old {
        assert!(new.contains(s), "resuming lost {s:?}");
    }
    let mut unique = new.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), new.len(), "duplicated entries: {new:?}");
    assert!(after["sim_seconds"].as_f64().unwrap() >= 1800.0);
    assert!(after["behaviors_run"].as_u64() > before["behaviors_run"].as_u64());
}

#[test]
fn run_json_prints_one_object_with_a_step_per_behavior() {
    let v = run_json_stick(&["b3(0) close-gripper lift-arm(+20)"]);
    assert_eq!(v["object"], "stick");
    assert_eq!(v["seed"], 3);
    let steps = v["steps"].as_array().unwrap();
    let names: Vec<&str> = steps
        .iter()
        .map(|s| s["behavior"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["touch-object(0)", "close-gripper", "lift-arm(+20)"]);
    let lift = &steps[2];
    assert_eq!(lift["moved"], true);
    assert_eq!(lift["bound"], true);
    assert!(lift["invariant_cm"]["wrist"].as_f64().unwrap() < 2.0);
    assert_eq!(lift["frame_moved"]["wrist"], true);
    assert!(lift["i2"]["wrist"].as_f64().unwrap() < 0.5);
    assert_eq!(steps[0]["bound"], false);
    // close-gripper moves neither frame where the stick is: no binding,
    // whatever the stick did.
    assert_eq!(steps[1]["frame_moved"]["arm"], false);
    assert_eq!(steps[1]["frame_moved"]["wrist"], false);
    assert_eq!(steps[1]["bound"], false);
}

#[test]
fn run_detect_follow_also_asks_that_the_object_followed_the_frame() {
    let v = run_json_stick(&[
        "--detect",
        "follow",
        "b3(0) close-gripper lift-arm(+20) rotate-wrist(+20)",
    ]);
    assert_eq!(v["detect"], "follow");
    let steps = v["steps"].as_array().unwrap();
    for s in &steps[2..] {
        assert_eq!(s["bound"], true, "{s}");
        assert!(s["i2"]["wrist"].as_f64().unwrap() < 0.5, "{s}");
    }
}

#[test]
fn typing_mistakes_exit_with_code_2_and_say_what_is_wrong() {
    let cases: [&[&str]; 10] = [
        &["run", "--object", "anvil", "b3(0)"],
        &[
            "--server",
            "http://127.0.0.1:50051",
            "--ca-cert",
            "ca.pem",
            "run",
            "--object",
            "stick",
            "b3(0)",
        ],
        &["--ca-cert", "ca.pem", "run", "--object", "stick", "b3(0)"],
        &["run", "--object", "stick", "b3(0) grasp"],
        &["learn", "--object", "hammer"],
        &["learn", "--object", "stick", "--sim-minutes", "-3"],
        &["learn", "--object", "stick", "--bogus"],
        &["learn", "--object", "stick", "--detect", "strict"],
        &["learn", "--object", "stick", "--min-reproduction", "1.5"],
        &["run", "--object", "stick", "--i2-threshold", "0", "b3(0)"],
    ];
    for args in cases {
        let output = babbler().args(args).output().unwrap();
        assert_eq!(output.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&output.stderr);
        assert!(!err.trim().is_empty(), "{args:?}: no message");
        assert!(output.stdout.is_empty(), "{args:?}: wrote to stdout");
    }
    let output = babbler()
        .args(["run", "--object", "stick", "b3(0) grasp"])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&output.stderr).contains("behavior 2 (\"grasp\")"));
    // A server address without its scheme is refused at once, not retried.
    let output = babbler()
        .args([
            "--server",
            "10.1.2.3:7000",
            "run",
            "--object",
            "stick",
            "b3(0)",
        ])
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&output.stderr).contains("write http://10.1.2.3:7000"));
}

#[test]
fn verify_reports_which_sequences_still_bind() {
    let dir = temp_dir("verify");
    let table = serde_json::json!({
        "object": "stick", "seed": 1, "sim_seconds": 10.0, "retest_sim_seconds": 0.0,
        "behaviors_run": 3, "tests_run": 1, "restarts": 0, "complete": true,
        "entries": [
            {"sequence": ["touch-object(0)", "close-gripper", "lift-arm(+20)"],
             "invariant_cm": {"arm": 1.0, "wrist": 0.1}, "reproduction_rate": null, "retests": 0,
             "times_found": 1, "found_at_sim_seconds": 5.0},
            {"sequence": ["rotate-arm(+20)"],
             "invariant_cm": {"arm": 0.1, "wrist": 0.1}, "reproduction_rate": null, "retests": 0,
             "times_found": 1, "found_at_sim_seconds": 6.0}
        ],
        "behavior_counts": {}, "shared_by_all": [], "wrist_frame_detects_all": true,
        "wrist_at_most_arm": 2,
        "provenance": {"version": "0.1.0", "seed": 1, "base_seed": 0, "budget_sim_seconds": 10.0,
            "max_len": 4, "retests": 0, "epsilon_cm": 2.0, "moved_threshold_cm": 1.0,
            "sample_every": 10, "dt": 0.005, "solver": "s", "servers": []}
    });
    let path = dir.join("stick.json");
    std::fs::write(&path, table.to_string()).unwrap();
    let output = succeeds(
        babbler()
            .args(["verify", "--tries", "2", "--table"])
            .arg(&path),
    );
    let text = String::from_utf8_lossy(&output.stdout);
    assert!(
        text.contains("touch-object(0) close-gripper lift-arm(+20)") && text.contains("binds 2/2"),
        "{text}"
    );
    assert!(
        text.contains("rotate-arm(+20)") && text.contains("binds 0/2"),
        "{text}"
    );
    assert!(
        text.contains("stick: 1 of 2 entries still bind reliably"),
        "{text}"
    );
    std::fs::write(&path, "not json").unwrap();
    let output = babbler()
        .args(["verify", "--table"])
        .arg(&path)
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
}

/// Not a test on its own: with `BABBLER_TEST_SERVE=<port>` in its
/// environment, this test binary becomes a server on that port until it is
/// killed (so that a test can kill a server process), or, with
/// `BABBLER_TEST_EXIT_AFTER=<n>`, until it has run n behaviors, when it
/// exits at once (a crash).
#[test]
fn serve_when_asked() {
    use sim_server::server::{ServerConfig, serve};
    let Ok(port) = std::env::var("BABBLER_TEST_SERVE") else {
        return;
    };
    let port: u16 = port.parse().unwrap();
    let config = ServerConfig {
        exit_after_behaviors: std::env::var("BABBLER_TEST_EXIT_AFTER")
            .ok()
            .map(|n| n.parse().unwrap()),
        ..Default::default()
    };
    let rt = tokio::runtime::Runtime::new().unwrap();
    rt.block_on(async {
        let listener = tokio::net::TcpListener::bind(("127.0.0.1", port))
            .await
            .unwrap();
        serve(listener, config, std::future::pending())
            .await
            .unwrap();
    });
}

/// A server process on `port` (see [`serve_when_asked`]), once it accepts;
/// with `exit_after`, one that crashes after that many behaviors.
fn server_process(port: u16, exit_after: Option<u64>) -> std::process::Child {
    let mut c = Command::new(std::env::current_exe().unwrap());
    c.args(["--exact", "serve_when_asked", "--nocapture"])
        .env("BABBLER_TEST_SERVE", port.to_string())
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    if let Some(n) = exit_after {
        c.env("BABBLER_TEST_EXIT_AFTER", n.to_string());
    }
    let child = c.spawn().unwrap();
    let started = Instant::now();
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(started.elapsed() < Duration::from_secs(20), "no server");
        std::thread::sleep(Duration::from_millis(20));
    }
    child
}

/// Starts `first`'s server again on `port` each time it crashes, `times`
/// times (each crashing again after `exit_after` behaviors, but the last,
/// which stays up): the crashes counted, and the last server.
fn restarted(
    first: std::process::Child,
    port: u16,
    times: u32,
    exit_after: u64,
) -> std::thread::JoinHandle<(u32, std::process::Child)> {
    std::thread::spawn(move || {
        let mut server = first;
        let mut crashes = 0;
        while crashes < times {
            let status = server.wait().unwrap();
            if status.code() != Some(86) {
                break;
            }
            crashes += 1;
            server = server_process(port, (crashes < times).then_some(exit_after));
        }
        (crashes, server)
    })
}

#[test]
fn a_run_whose_server_crashes_three_times_writes_the_undisturbed_runs_table() {
    let learn_on = |port: u16, out: &Path| {
        learn("stick", "6", "4", out, &[])
            .args(["--server", &format!("http://127.0.0.1:{port}")])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    // Undisturbed.
    let port = free_port();
    let mut server = server_process(port, None);
    let calm = temp_dir("calm");
    let output = learn_on(port, &calm).wait_with_output().unwrap();
    let _ = server.kill();
    let _ = server.wait();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );

    // The same run while its server crashes after each quarter of the
    // run's behaviors (a server counts the ones it replays too, so all
    // three crashes come before the run ends: while babbling, testing or
    // re-testing, as they fall), started again each time on the same port.
    let quarter = read_json(&calm.join("stick.json"))["behaviors_run"]
        .as_u64()
        .unwrap()
        / 4;
    let port = free_port();
    let first = server_process(port, Some(quarter));
    let crashed = temp_dir("crashed");
    let child = learn_on(port, &crashed);
    // Each crashed server is started again; the last stays up.
    let supervisor = restarted(first, port, 3, quarter);
    let output = child.wait_with_output().unwrap();
    let (crashes, mut last) = supervisor.join().unwrap();
    let _ = last.kill();
    let _ = last.wait();
    let err = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{err}");
    assert_eq!(crashes, 3, "{err}");
    assert!(err.contains("rebuilding the world"), "{err}");
    let (a, b) = (
        read_json(&calm.join("stick.json")),
        read_json(&crashed.join("stick.json")),
    );
    for key in [
        "entries",
        "candidates",
        "behaviors_run",
        "tests_run",
        "sim_seconds",
        "behavior_counts",
    ] {
        assert_eq!(a[key], b[key], "{key} differs from the undisturbed run's");
    }
    assert_eq!(a["sessions_lost"], 0);
    assert_eq!(b["sessions_lost"], 3);
}

#[test]
fn a_study_over_two_servers_one_of_which_crashes_writes_the_undisturbed_study() {
    let dir = temp_dir("crash-study");
    let study = |out: &str, extra: &[&str]| {
        let mut c = babbler();
        c.args([
            "study",
            "--object",
            "stick,dumbbell",
            "--strategies",
            "random,progress",
            "--repeat",
            "2",
            "--sim-minutes",
            "0.5",
            "--seed",
            "5",
            "--jobs",
            "2",
            "--out",
        ])
        .arg(dir.join(out))
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
        c
    };
    succeeds(&mut study("calm", &[]));
    // The same study over two servers; the first crashes after every 40
    // behaviors it runs (replays included), twice, and is started again on
    // its port each time; the second stays up.
    let (p1, p2) = (free_port(), free_port());
    let first = server_process(p1, Some(40));
    let mut steady = server_process(p2, None);
    let supervisor = restarted(first, p1, 2, 40);
    let (u1, u2) = (
        format!("http://127.0.0.1:{p1}"),
        format!("http://127.0.0.1:{p2}"),
    );
    let output = study("crashed", &["--server", &u1, "--server", &u2])
        .spawn()
        .unwrap()
        .wait_with_output()
        .unwrap();
    let (crashes, mut last) = supervisor.join().unwrap();
    for s in [&mut last, &mut steady] {
        let _ = s.kill();
        let _ = s.wait();
    }
    let err = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{err}");
    assert_eq!(crashes, 2, "{err}");
    let calm = read_json(&dir.join("calm/study.json"));
    let crashed = read_json(&dir.join("crashed/study.json"));
    assert_eq!(calm["runs"].as_array().unwrap().len(), 8);
    for key in ["settings", "runs", "summary"] {
        assert_eq!(
            calm[key], crashed[key],
            "{key} differs from the undisturbed study's"
        );
    }
}

#[test]
fn run_video_writes_a_gif_with_frames_from_inside_every_behavior() {
    let out = temp_dir("video");
    let gif_path = out.join("grasp.gif");
    let output = succeeds(
        babbler()
            .args(["run", "--object", "stick", "--seed", "1"])
            .args(["--video-size", "96x72", "--frame-every", "3", "--video"])
            .arg(&gif_path)
            .arg("touch-object(0) close-gripper lift-arm(+20)"),
    );
    let stderr = String::from_utf8_lossy(&output.stderr);
    let said: usize = stderr
        .split("wrote ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|n| n.parse().ok())
        .expect("the frame count on stderr");
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options
        .read_info(std::io::BufReader::new(
            std::fs::File::open(&gif_path).unwrap(),
        ))
        .unwrap();
    let mut frames = Vec::new();
    while let Some(f) = decoder.read_next_frame().unwrap() {
        assert_eq!((f.width, f.height), (96, 72));
        assert!(f.delay >= 2);
        frames.push(f.buffer.to_vec());
    }
    assert_eq!(frames.len(), said);
    // h0 with its first and last sample, three behaviors with their last
    // at least (their first is the last of the one before).
    assert!(frames.len() >= 5, "{} frames", frames.len());
    assert_ne!(frames.first(), frames.last(), "the arm moved");
    // A bad size is a usage error.
    let status = babbler()
        .args(["run", "--object", "stick", "--video-size", "5x5", "--video"])
        .arg(&gif_path)
        .arg("h0")
        .stderr(Stdio::null())
        .status()
        .unwrap();
    assert_eq!(status.code(), Some(2));
    // Video options without --video are a usage error, not ignored.
    let status = babbler()
        .args(["run", "--object", "stick", "--camera", "overhead", "h0"])
        .stderr(Stdio::null())
        .status()
        .unwrap();
    assert_eq!(status.code(), Some(2));
}

/// Every sequence of a table, entries and candidates.
fn all_sequences(table: &serde_json::Value) -> Vec<String> {
    let mut v = sequences(table);
    v.extend(list(table, "candidates"));
    v
}

#[test]
fn killed_at_any_moment_a_run_leaves_whole_tables_and_resumes_without_loss() {
    let out = temp_dir("kills");
    let json = out.join("stick.json");
    let learn = || {
        let mut c = babbler();
        c.args([
            "learn",
            "--object",
            "stick",
            // Long enough that the kills below land before it finishes
            // (8 minutes did, until the world ran faster).
            "--sim-minutes",
            "20",
            "--seed",
            "4",
            "--retests",
            "1",
            "--resume",
        ])
        .arg("--out")
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::null());
        c
    };
    let mut seen: Vec<String> = Vec::new();
    let mut kills = 0;
    // Each kill leaves a table that parses and keeps what the last one held.
    let mut kill = |mut child: std::process::Child| {
        child.kill().unwrap();
        child.wait().unwrap();
        kills += 1;
        if let Ok(text) = std::fs::read_to_string(&json) {
            let table: serde_json::Value = serde_json::from_str(&text)
                .unwrap_or_else(|e| panic!("kill {kills} left a table that does not parse: {e}"));
            let now = all_sequences(&table);
            for s in &seen {
                assert!(now.contains(s), "kill {kills}: {s:?} was lost");
            }
            seen = now;
        }
    };
    // The first run is killed once its checkpoint holds a candidate; the
    // time that took is this machine's pace (0.2 to 0.4 s on a busy 2-core
    // one), the unit of the moments below, so that they fall over the run
    // alike on a slow machine and a fast one.
    let mut child = learn().spawn().unwrap();
    let started = Instant::now();
    first_candidate(&json, &mut child, Duration::from_secs(300));
    let pace = started.elapsed();
    kill(child);
    // Kills at moments spread over the run (a fixed pseudo-random series,
    // so a failure can be repeated).
    let mut state = 0x2545_f491_4f6c_dd1du64;
    for _ in 0..16 {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        // 150 to 1049 ms at a pace of 0.4 s.
        let wait = pace.mul_f64((150 + state % 900) as f64 / 400.0);
        let mut child = learn().spawn().unwrap();
        std::thread::sleep(wait);
        if child.try_wait().unwrap().is_some() {
            break; // It finished first.
        }
        kill(child);
    }
    assert!(
        kills >= 8,
        "only {kills} kills landed (at a pace of {pace:?})"
    );
    assert!(!seen.is_empty(), "no checkpoint held a candidate");
    assert!(learn().status().unwrap().success());
    let done = read_json(&json);
    assert_eq!(done["complete"], true);
    let last = all_sequences(&done);
    for s in &seen {
        assert!(last.contains(s), "the finished run lost {s:?}");
    }
}

const T_BAR: &str = "[[object]]\nname = \"t-bar\"\ncolor = [0.9, 0.5, 0.1]\n\
                     [[object.box]]\nsize = [30, 2.5, 2.5]\nat = [0, 0]\n\
                     [[object.box]]\nsize = [2.5, 12.5, 2.5]\nat = [13.75, 0]\n";

#[test]
fn objects_from_a_file_are_learned_by_the_embedded_server() {
    let dir = temp_dir("objects");
    let file = dir.join("objects.toml");
    std::fs::write(&file, T_BAR).unwrap();
    let out = dir.join("tables");
    succeeds(
        babbler()
            .arg("--objects")
            .arg(&file)
            .args([
                "learn",
                "--object",
                "t-bar",
                "--sim-minutes",
                "0.5",
                "--seed",
                "2",
                "--out",
            ])
            .arg(&out),
    );
    let table: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("t-bar.json")).unwrap()).unwrap();
    assert_eq!(table["object"], "t-bar");
    assert!(table["sim_seconds"].as_f64().unwrap() >= 30.0, "{table}");
    // `run` knows it too; without the file, nothing does.
    let run = succeeds(babbler().arg("--objects").arg(&file).args([
        "run",
        "--object",
        "t-bar",
        "--seed",
        "1",
        "--json",
        "touch-object(0) close-gripper",
    ]));
    let json: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(json["object"], "t-bar");
    let without = babbler()
        .args(["run", "--object", "t-bar", "--seed", "1", "close-gripper"])
        .output()
        .unwrap();
    assert_eq!(without.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&without.stderr).contains("unknown object"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_objects_file_or_one_with_a_remote_server_exits_2() {
    let dir = temp_dir("bad-objects");
    let file = dir.join("bad.toml");
    std::fs::write(&file, T_BAR.replace("color", "colour")).unwrap();
    let bad = babbler()
        .arg("--objects")
        .arg(&file)
        .args(["learn", "--object", "t-bar", "--sim-minutes", "0.5"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&bad.stderr);
    assert_eq!(bad.status.code(), Some(2), "{err}");
    assert!(
        err.contains("bad.toml") && err.contains("\"t-bar\"") && err.contains("colour"),
        "{err}"
    );
    std::fs::write(&file, T_BAR).unwrap();
    let remote = babbler()
        .arg("--objects")
        .arg(&file)
        .args([
            "--server",
            "http://127.0.0.1:9",
            "learn",
            "--object",
            "t-bar",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&remote.stderr);
    assert_eq!(remote.status.code(), Some(2), "{err}");
    assert!(err.contains("sim-server --objects"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_remote_servers_user_objects_are_read_from_its_spec() {
    let dir = temp_dir("remote-objects");
    let file = dir.join("objects.toml");
    std::fs::write(&file, T_BAR).unwrap();
    let rt = tokio::runtime::Runtime::new().unwrap();
    let config = sim_server::server::ServerConfig {
        catalogue: affordance_world::load_objects_files(&[&file]).unwrap(),
        ..Default::default()
    };
    let server = sim_server::server::Loopback::start_on(&rt, config).unwrap();
    let out = dir.join("tables");
    succeeds(
        babbler()
            .args(["--server", &server.url()])
            .args([
                "learn",
                "--object",
                "t-bar",
                "--sim-minutes",
                "0.3",
                "--seed",
                "5",
                "--out",
            ])
            .arg(&out),
    );
    let table = read_json(&out.join("t-bar.json"));
    assert_eq!(table["object"], "t-bar");
    let unknown = babbler()
        .args(["--server", &server.url()])
        .args(["run", "--object", "u-bar", "--seed", "1", "h0"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&unknown.stderr);
    assert_eq!(unknown.status.code(), Some(2), "{err}");
    assert!(
        err.contains("unknown object") && err.contains("t-bar"),
        "{err}"
    );
    drop(server);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A complete table of a familiar object with `entries`, as learn writes
/// it, with the shape of a 30 × 2.5 × 2.5 cm bar.
fn familiar_stick(entries: &[&[&str]]) -> serde_json::Value {
    let entries: Vec<serde_json::Value> = entries
        .iter()
        .map(|seq| {
            serde_json::json!({"sequence": seq, "invariant_cm": {"arm": 1.0, "wrist": 0.1},
                "reproduction_rate": 1.0, "retests": 5, "times_found": 1,
                "found_at_sim_seconds": 5.0})
        })
        .collect();
    serde_json::json!({
        "object": "stick", "seed": 1, "sim_seconds": 1800.0, "retest_sim_seconds": 0.0,
        "behaviors_run": 3, "tests_run": 1, "restarts": 0, "complete": true,
        "entries": entries,
        "behavior_counts": {}, "shared_by_all": [], "wrist_frame_detects_all": true,
        "wrist_at_most_arm": 1,
        "shape": {"boxes_cm": [[-15.0, 15.0, -1.25, 1.25, -1.25, 1.25]]},
        "provenance": {"version": "0.1.0", "seed": 1, "base_seed": 0, "budget_sim_seconds": 1800.0,
            "max_len": 4, "retests": 5, "epsilon_cm": 2.0, "moved_threshold_cm": 1.0,
            "sample_every": 10, "dt": 0.005, "solver": "s", "servers": []}
    })
}

const HAMMER: &str = "[[object]]\nname = \"hammer\"\ncolor = [0.3, 0.3, 0.6]\n\
                      [[object.box]]\nsize = [30, 2.5, 2.5]\nat = [0, 0]\n\
                      [[object.box]]\nsize = [4, 10, 4]\nat = [13, 0]\n";

#[test]
fn predict_carries_over_the_grasps_where_the_new_object_is_alike() {
    let dir = temp_dir("predict");
    let prior = dir.join("prior");
    std::fs::create_dir_all(&prior).unwrap();
    let grasp = |at: &'static str| -> [&'static str; 3] { [at, "close-gripper", "lift-arm(+20)"] };
    let table = familiar_stick(&[
        &grasp("touch-object(-10)"),
        &grasp("touch-object(0)"),
        &grasp("touch-object(+10)"),
    ]);
    std::fs::write(prior.join("stick.json"), table.to_string()).unwrap();
    let file = dir.join("objects.toml");
    std::fs::write(&file, HAMMER).unwrap();
    let out = succeeds(
        babbler()
            .arg("--objects")
            .arg(&file)
            .args(["predict", "--object", "hammer", "--json", "--prior"])
            .arg(&prior),
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["object"], "hammer");
    let predicted: Vec<String> = json["predictions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            assert_eq!(p["from"], "stick");
            assert!(p["similarity"].as_f64().unwrap() >= 0.5);
            // Why: the same situation for the hand, with its figures.
            assert_eq!(p["property"], "graspable");
            assert_eq!(p["likeness"], 1.0);
            let because = p["because"].as_str().unwrap();
            assert!(
                because.starts_with(
                    "graspable: a 2.5 cm section between the fingers at the 4 cm opening, as on the stick; held: "
                ),
                "{because}"
            );
            p["sequence"][0].as_str().unwrap().to_string()
        })
        .collect();
    // The hammer's head is at +10: only the other two grasps carry over.
    assert_eq!(predicted, ["touch-object(-10)", "touch-object(0)"]);
    // verify measures the prediction.
    let predictions = dir.join("hammer-predictions.json");
    std::fs::write(&predictions, &out.stdout).unwrap();
    let measured = succeeds(
        babbler()
            .arg("--objects")
            .arg(&file)
            .args(["verify", "--tries", "2", "--table"])
            .arg(&predictions),
    );
    let text = String::from_utf8_lossy(&measured.stdout);
    assert!(
        text.contains("touch-object(0) close-gripper lift-arm(+20)"),
        "{text}"
    );
    assert!(
        text.contains("hammer: ") && text.contains("of 2 entries still bind"),
        "{text}"
    );
    // Without a folder of tables, a usage error.
    let none = babbler()
        .args(["predict", "--object", "stick", "--prior"])
        .arg(dir.join("nowhere"))
        .output()
        .unwrap();
    assert_eq!(none.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn learn_with_a_prior_tests_the_carried_over_entries_first_on_the_budget() {
    let dir = temp_dir("prior");
    let prior = dir.join("prior");
    std::fs::create_dir_all(&prior).unwrap();
    let table = familiar_stick(&[&["touch-object(0)", "close-gripper", "lift-arm(+20)"]]);
    std::fs::write(prior.join("stick.json"), table.to_string()).unwrap();
    let file = dir.join("objects.toml");
    std::fs::write(&file, HAMMER).unwrap();
    let out = dir.join("tables");
    succeeds(
        babbler()
            .arg("--objects")
            .arg(&file)
            .args([
                "learn",
                "--object",
                "hammer",
                "--sim-minutes",
                "1",
                "--seed",
                "3",
            ])
            .args(["--retests", "3", "--out"])
            .arg(&out)
            .arg("--prior")
            .arg(&prior),
    );
    let t = read_json(&out.join("hammer.json"));
    let carried: Vec<&serde_json::Value> = t["entries"]
        .as_array()
        .unwrap()
        .iter()
        .chain(t["candidates"].as_array().unwrap())
        .filter(|e| e["from_prior"] == "stick")
        .collect();
    assert_eq!(carried.len(), 1, "{t}");
    let e = carried[0];
    assert_eq!(e["sequence"][0], "touch-object(0)");
    // Tested before babbling: found within the first minute, rated.
    assert!(e["found_at_sim_seconds"].as_f64().unwrap() < 60.0, "{e}");
    assert!(e["retests"].as_u64().unwrap() >= 1, "{e}");
    assert_eq!(t["provenance"]["prior"], prior.display().to_string());
    // Where the budget went: the carried-over test's runs on the budget.
    let carried = &t["aim"]["carried_over"];
    assert!(carried["count"].as_u64().unwrap() >= 1, "{}", t["aim"]);
    assert!(carried["seconds"].as_f64().unwrap() > 0.0, "{}", t["aim"]);
    assert_eq!(t["shape"]["boxes_cm"].as_array().unwrap().len(), 2);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn verify_on_a_deformed_variant_reports_which_entries_still_bind() {
    let dir = temp_dir("variant");
    let table = familiar_stick(&[&["touch-object(0)", "close-gripper", "lift-arm(+20)"]]);
    let path = dir.join("stick.json");
    std::fs::write(&path, table.to_string()).unwrap();
    // The stick made 6 cm wide: wider than the gripper's 4 cm opening.
    let file = dir.join("variants.toml");
    std::fs::write(
        &file,
        "[[object]]\nname = \"wide-stick\"\ncolor = [0.8, 0.2, 0.2]\n\
         [[object.box]]\nsize = [30, 6, 2.5]\nat = [0, 0]\n",
    )
    .unwrap();
    let verify = |object: &str| {
        let out = succeeds(
            babbler()
                .arg("--objects")
                .arg(&file)
                .args(["verify", "--tries", "2", "--object", object, "--table"])
                .arg(&path),
        );
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let same = verify("stick");
    assert!(same.contains("binds 2/2"), "{same}");
    let wide = verify("wide-stick");
    assert!(wide.contains("binds 0/2"), "{wide}");
    assert!(wide.contains("0 of 1 entries still bind"), "{wide}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn map_measures_the_binding_rate_along_a_short_sweep() {
    let out = succeeds(babbler().args([
        "map",
        "--object",
        "stick",
        "--sweep",
        "touch-object(-1..1 step 1)",
        "--then",
        "close-gripper lift-arm(+20)",
        "--tries",
        "2",
        "--json",
    ]));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["object"], "stick");
    assert_eq!(json["behavior"], "touch-object");
    let points = json["points"].as_array().unwrap();
    let at: Vec<f64> = points
        .iter()
        .map(|p| p["parameter"].as_f64().unwrap())
        .collect();
    assert_eq!(at, [-1.0, 0.0, 1.0]);
    for p in points {
        assert_eq!(p["tries"], 2, "{p}");
        assert_eq!(p["rate"], 1.0, "the stick's middle is graspable: {p}");
    }
    assert_eq!(json["intervals"], serde_json::json!([[-1.0, 1.0]]));
    assert_eq!(json["shape"]["boxes_cm"].as_array().unwrap().len(), 1);
    for (sweep, then) in [
        ("touch-object(-20..0)", "close-gripper"),
        ("close-gripper(0..1)", "close-gripper"),
        ("touch-object(0..1)", "fly"),
    ] {
        let bad = babbler()
            .args(["map", "--object", "stick", "--sweep", sweep, "--then", then])
            .output()
            .unwrap();
        assert_eq!(bad.status.code(), Some(2), "{sweep} {then}");
    }
}

/// A free port on the loopback.
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

#[test]
fn a_study_in_shards_over_two_servers_merges_into_the_unsharded_study() {
    let dir = temp_dir("study");
    let study_seeded = |seed: &str, out: &str, extra: &[&str]| {
        let mut c = babbler();
        c.args([
            "study",
            "--object",
            "stick,dumbbell",
            "--strategies",
            "random,progress,prerequisite",
            "--repeat",
            "2",
            "--sim-minutes",
            "0.5",
            "--seed",
            seed,
            "--out",
        ])
        .arg(dir.join(out))
        .args(extra);
        c
    };
    let study = |out: &str, extra: &[&str]| study_seeded("4", out, extra);
    succeeds(&mut study("whole", &[]));
    let (p1, p2) = (free_port(), free_port());
    let mut servers = [server_process(p1, None), server_process(p2, None)];
    let (u1, u2) = (
        format!("http://127.0.0.1:{p1}"),
        format!("http://127.0.0.1:{p2}"),
    );
    // Shard 0 on one server, shard 1 spread over both.
    succeeds(&mut study("s0", &["--shard", "0/2", "--server", &u1]));
    succeeds(&mut study(
        "s1",
        &["--shard", "1/2", "--server", &u1, "--server", &u2],
    ));
    for s in &mut servers {
        let _ = s.kill();
        let _ = s.wait();
    }
    succeeds(
        babbler()
            .args(["study", "merge"])
            .args([dir.join("s0"), dir.join("s1")])
            .arg("--out")
            .arg(dir.join("merged")),
    );
    let whole = read_json(&dir.join("whole/study.json"));
    let part = read_json(&dir.join("s0/study.json"));
    let merged = read_json(&dir.join("merged/study.json"));
    assert_eq!(whole["runs"].as_array().unwrap().len(), 12);
    assert_eq!(part["runs"].as_array().unwrap().len(), 6);
    assert_eq!(part["complete"], false);
    assert_eq!(merged["complete"], true);
    assert_eq!(merged["shards"], serde_json::json!(["0/2", "1/2"]));
    // The same runs, entries and summary: only the servers differ.
    for key in ["settings", "runs", "summary"] {
        assert_eq!(whole[key], merged[key], "{key}");
    }
    let runs = whole["runs"].as_array().unwrap();
    // Sorted by object, strategy and seed (docs/babbler.md, studies).
    let order: Vec<(String, String, u64)> = runs
        .iter()
        .map(|r| {
            (
                r["object"].as_str().unwrap().to_string(),
                r["strategy"].as_str().unwrap().to_string(),
                r["seed"].as_u64().unwrap(),
            )
        })
        .collect();
    let mut sorted = order.clone();
    sorted.sort();
    assert_eq!(order, sorted);
    // Run r has learn --repeat's seed for run r, under every strategy.
    let seed_of = |strategy: &str, run: u64| {
        runs.iter()
            .find(|r| r["object"] == "stick" && r["strategy"] == strategy && r["run"] == run)
            .unwrap()["seed"]
            .clone()
    };
    assert_eq!(seed_of("random", 1), seed_of("progress", 1));
    assert_ne!(seed_of("random", 0), seed_of("random", 1));
    // Each run's table came along into the merged folder.
    for r in runs {
        let table = dir.join("merged").join(r["table"].as_str().unwrap());
        assert_eq!(read_json(&table)["complete"], true, "{}", table.display());
    }
    assert!(dir.join("merged/study.md").exists());
    // One shard alone is an incomplete study: refused unless --partial.
    let alone = |extra: &[&str]| {
        babbler()
            .args(["study", "merge"])
            .arg(dir.join("s0"))
            .arg("--out")
            .arg(dir.join("alone"))
            .args(extra)
            .output()
            .unwrap()
    };
    assert_eq!(alone(&[]).status.code(), Some(1));
    assert!(alone(&["--partial"]).status.success());
    assert_eq!(read_json(&dir.join("alone/study.json"))["complete"], false);
    assert!(dir.join("merged/plots/entries.png").exists());
    // A part of another study is refused with exit code 2.
    succeeds(&mut study_seeded("5", "other", &["--shard", "0/2"]));
    let out = babbler()
        .args(["study", "merge"])
        .args([dir.join("s1"), dir.join("other")])
        .arg("--out")
        .arg(dir.join("bad"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("other settings"));
    for bad in [&["--shard", "2/2"][..], &["--object", "nothing"][..]] {
        let out = study("bad", bad).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{bad:?}");
    }
}

#[test]
fn continuous_parameters_are_drawn_on_their_grid_and_replayed_exactly() {
    let dir = temp_dir("continuous");
    succeeds(&mut learn(
        "stick",
        "4",
        "2",
        &dir,
        &["--parameters", "continuous"],
    ));
    let table = read_json(&dir.join("stick.json"));
    let p = &table["provenance"];
    assert_eq!(p["parameters"], "continuous");
    let ranges = p["parameter_ranges"].as_array().unwrap();
    assert_eq!(ranges.len(), 11, "{ranges:?}");
    let all = all_sequences(&table);
    assert!(!table["entries"].as_array().unwrap().is_empty(), "{table}");
    // Every parameter is on the 0.1 grid, inside its slot's range, and some
    // are not among the paper's values.
    let paper = [-20.0, -10.0, 0.0, 10.0, 20.0];
    let mut off_paper = 0;
    for s in &all {
        for b in affordance_world::parse_sequence(s).unwrap() {
            if !b.kind.has_parameter() {
                continue;
            }
            let t = b.parameter * 10.0;
            assert!((t - t.round()).abs() < 1e-9, "{b}");
            let inside = ranges.iter().any(|r| {
                r["action"]
                    .as_str()
                    .unwrap()
                    .starts_with(b.kind.spec().name)
                    && r["min"].as_f64().unwrap() <= b.parameter
                    && b.parameter <= r["max"].as_f64().unwrap()
            });
            assert!(inside, "{b} outside its ranges");
            off_paper += usize::from(!paper.contains(&b.parameter));
        }
    }
    assert!(off_paper > 0, "{all:?}");
    // The entries replay from their printed form, exact values and all:
    // the server runs (and reports) each behavior with the value printed.
    let first: Vec<String> = table["entries"][0]["sequence"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b.as_str().unwrap().to_string())
        .collect();
    let run = run_json_stick(&[&first.join(" ")]);
    let ran: Vec<String> = run["steps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["behavior"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(ran, first, "{run}");
    assert!(!table["merged"].as_array().unwrap().is_empty());
}
