//! The `sim-server` binary: flags refused with exit 2, shutdown by its
//! deadline on SIGTERM with a silent connection open, accept errors that
//! back off instead of spinning, and `health` against a certificate that
//! TLS refuses.

#[path = "../../tests/tests/support/certificate.rs"]
mod certificate;

use std::io::{BufRead, BufReader};
use std::net::TcpStream;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_sim-server");

#[test]
fn a_token_that_could_never_match_is_refused_at_start() {
    for bad in ["héllo", "two words", ""] {
        let out = Command::new(BIN)
            .args(["--listen", "127.0.0.1:0", "--token", bad])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{bad:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("--token"), "{err}");
    }
}

/// Starts the server with `args` under `sh -c` prefix `shell` (e.g. a
/// ulimit); returns it and the address it listens on.
fn start(shell: &str, args: &[&str]) -> (Child, String) {
    let (child, addr, _) = start_logged(shell, args);
    (child, addr)
}

/// As [`start`], with the log lines before the one that says where it
/// listens.
fn start_logged(shell: &str, args: &[&str]) -> (Child, String, Vec<String>) {
    let mut child = Command::new("sh")
        .arg("-c")
        .arg(format!("{shell} exec \"$0\" \"$@\""))
        .arg(BIN)
        .args(["--listen", "127.0.0.1:0"])
        .args(args)
        .env("NO_COLOR", "1")
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    let mut before = Vec::new();
    let addr = loop {
        let line = lines.next().expect("the server stopped").unwrap();
        if let Some(rest) = line.split("addr=").nth(1) {
            break rest.split_whitespace().next().unwrap().to_string();
        }
        before.push(line);
    };
    // Keep reading its log, so that it never blocks on a full pipe.
    std::thread::spawn(move || for _ in lines {});
    (child, addr, before)
}

/// The soft and hard limits on open files of process `pid`.
#[cfg(target_os = "linux")]
fn open_files_limits(pid: u32) -> (String, String) {
    let limits = std::fs::read_to_string(format!("/proc/{pid}/limits")).unwrap();
    let line = limits
        .lines()
        .find(|l| l.starts_with("Max open files"))
        .unwrap()
        .to_string();
    let v: Vec<&str> = line.split_whitespace().collect();
    (v[3].to_string(), v[4].to_string())
}

#[test]
#[cfg(target_os = "linux")]
fn the_soft_limit_on_open_files_is_raised_and_caps_that_do_not_fit_are_said() {
    let (mut child, _, log) = start_logged("ulimit -S -n 64;", &[]);
    let (soft, hard) = open_files_limits(child.id());
    let _ = child.kill();
    let _ = child.wait();
    assert_eq!(soft, hard, "the soft limit stayed below the hard one");
    assert!(
        !log.iter().any(|l| l.contains("limit on open files")),
        "{log:?}"
    );
    // A hard limit below what --max-connections needs: said at start.
    let (mut child, _, log) = start_logged("ulimit -n 100;", &["--max-connections", "256"]);
    let _ = child.kill();
    let _ = child.wait();
    assert!(
        log.iter()
            .any(|l| l.contains("limit on open files is below what --max-connections needs")),
        "{log:?}"
    );
}

fn signal(child: &Child, sig: &str) {
    Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status()
        .unwrap();
}

#[test]
fn sigterm_ends_the_server_by_its_deadline_with_a_silent_connection_open() {
    let (mut child, addr) = start("", &["--shutdown-timeout", "1"]);
    let _silent = TcpStream::connect(&addr).unwrap();
    // An answer on a later connection: the server has accepted the silent
    // one, as it accepts connections in the order they came.
    let health = Command::new(BIN)
        .args(["health", "--server", &format!("http://{addr}")])
        .args(["--timeout", "60"])
        .output()
        .unwrap();
    assert!(
        health.status.success(),
        "{}",
        String::from_utf8_lossy(&health.stderr)
    );
    let t = Instant::now();
    signal(&child, "-TERM");
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            assert!(status.success(), "{status}");
            break;
        }
        if t.elapsed() > Duration::from_secs(10) {
            let _ = child.kill();
            panic!("still running 10 s after SIGTERM");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(t.elapsed() < Duration::from_secs(5), "{:?}", t.elapsed());
}

/// CPU seconds (user and system) the process has used.
fn cpu_seconds(pid: u32) -> f64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap();
    // Fields after the command name, which is in parentheses.
    let fields: Vec<&str> = stat
        .rsplit_once(')')
        .unwrap()
        .1
        .split_whitespace()
        .collect();
    let ticks: f64 = fields[11].parse::<f64>().unwrap() + fields[12].parse::<f64>().unwrap();
    ticks / 100.0
}

/// Waits until process `pid` holds `n` open file descriptors (its limit),
/// for at most 60 s.
fn wait_for_descriptors(pid: u32, n: usize) {
    let t = Instant::now();
    loop {
        let open = std::fs::read_dir(format!("/proc/{pid}/fd"))
            .unwrap()
            .count();
        if open >= n {
            return;
        }
        assert!(
            t.elapsed() < Duration::from_secs(60),
            "the server holds {open} descriptors after 60 s, not {n}"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
#[cfg(target_os = "linux")]
fn out_of_file_descriptors_the_server_waits_instead_of_spinning() {
    let (mut child, addr) = start("ulimit -n 48;", &[]);
    // More idle connections than the server has descriptors for.
    let held: Vec<TcpStream> = (0..80)
        .filter_map(|_| TcpStream::connect(&addr).ok())
        .collect();
    // Measured once the server holds every descriptor it may.
    wait_for_descriptors(child.id(), 48);
    let before = cpu_seconds(child.id());
    std::thread::sleep(Duration::from_secs(2));
    let used = cpu_seconds(child.id()) - before;
    drop(held);
    let _ = child.kill();
    let _ = child.wait();
    assert!(
        used < 0.5,
        "the server used {used:.2} s of CPU in 2 s while out of descriptors"
    );
}

#[test]
fn health_says_at_once_what_to_do_about_a_ca_certificate_used_as_the_servers_own() {
    let dir = std::env::temp_dir().join(format!("sim-server-tls-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for ca in [false, true] {
        let (cert, key) = certificate::certificate(ca);
        let (cert_path, key_path) = (
            dir.join(format!("{ca}.pem")),
            dir.join(format!("{ca}-key.pem")),
        );
        std::fs::write(&cert_path, cert).unwrap();
        std::fs::write(&key_path, key).unwrap();
        let (mut child, addr) = start(
            "",
            &[
                "--tls-cert",
                cert_path.to_str().unwrap(),
                "--tls-key",
                key_path.to_str().unwrap(),
            ],
        );
        let port = addr.rsplit(':').next().unwrap();
        let t = Instant::now();
        let out = Command::new(BIN)
            .args(["health", "--server", &format!("https://localhost:{port}")])
            .args(["--ca-cert", cert_path.to_str().unwrap()])
            .output()
            .unwrap();
        let _ = child.kill();
        let _ = child.wait();
        let err = String::from_utf8_lossy(&out.stderr);
        if ca {
            assert_eq!(out.status.code(), Some(1), "{err}");
            assert!(err.contains("CA:TRUE") && err.contains("CA:FALSE"), "{err}");
            assert!(t.elapsed() < Duration::from_secs(3), "{:?}", t.elapsed());
        } else {
            assert!(out.status.success(), "{err}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// An objects file in a fresh folder.
fn objects_file(name: &str, text: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    std::fs::write(&path, text).unwrap();
    (dir, path)
}

#[test]
fn a_bad_objects_file_stops_the_server_before_it_serves_and_names_the_field() {
    let good = "[[object]]\nname = \"t-bar\"\ncolor = [0.9, 0.5, 0.1]\n\
                [[object.box]]\nsize = [30, 2.5, 2.5]\nat = [0, 0]\n\
                [[object.box]]\nsize = [2.5, 12.5, 2.5]\nat = [13.75, 0]\n";
    let cases = [
        (good.replace("color", "colour"), "\"t-bar\"", "colour"),
        (
            good.replace("[0.9, 0.5, 0.1]", "[0.9, 2, 0.1]"),
            "\"t-bar\"",
            "color",
        ),
        (
            good.replace("at = [13.75, 0]", "at = [20, 0]"),
            "\"t-bar\"",
            "box[2]",
        ),
        (good.replace("\"t-bar\"", "\"all\""), "#1", "name"),
        // Longer than the table is deep: it cannot rest in the band.
        (
            good.replace("[30, 2.5, 2.5]", "[99, 2.5, 2.5]"),
            "\"t-bar\"",
            "placement band",
        ),
    ];
    for (text, object, field) in cases {
        let (_dir, path) = objects_file("mine.toml", &text);
        let out = Command::new(BIN)
            .args(["--listen", "127.0.0.1:0", "--objects"])
            .arg(&path)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains("mine.toml"), "{err}");
        assert!(err.contains(&format!("object {object}")), "{err}");
        assert!(err.contains(field), "{err}");
        assert!(!err.contains("serving"), "{err}");
    }
    let out = Command::new(BIN)
        .args([
            "--listen",
            "127.0.0.1:0",
            "--objects",
            "/nonexistent/objects.toml",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot be read"));
}

#[test]
fn with_a_good_objects_file_the_server_starts_listening() {
    let text = "[[object]]\nname = \"thick-stick\"\ncolor = [0.5, 0.5, 0.5]\n\
                [[object.box]]\nsize = [30, 4, 4]\nat = [0, 0]\n";
    let (_dir, path) = objects_file("thick.toml", text);
    let (mut child, _addr) = start("", &["--objects", path.to_str().unwrap()]);
    let _ = child.kill();
    let _ = child.wait();
}
