//! `swarm router` and the Zenoh configuration files shipped in configs/zenoh.

mod common;

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::Duration;

use common::*;

#[test]
fn every_shipped_zenoh_config_loads() {
    let dir = root().join("configs/zenoh");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let path = e.unwrap().path();
        if path.extension().is_some_and(|x| x == "json5") {
            coverage_zenoh::zenoh::Config::from_file(&path)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            n += 1;
        }
    }
    assert!(n >= 3, "only {n} configs in {}", dir.display());
}

#[test]
fn the_router_serves_until_sigterm_and_exits_cleanly() {
    let port = free_port();
    let mut child = Command::new(env!("CARGO_BIN_EXE_swarm"))
        .args(["router", "--no-multicast-scouting", "--listen"])
        .arg(format!("tcp/127.0.0.1:{port}"))
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let stdout = child.stdout.take().unwrap();
    let pid = child.id();
    let mut procs = Procs::default();
    procs.0.push(child);
    let mut line = String::new();
    BufReader::new(stdout).read_line(&mut line).unwrap();
    assert!(
        line.contains(&format!("listening on [\"tcp/127.0.0.1:{port}\"]")),
        "{line}"
    );
    // It accepts a connection.
    assert!(std::net::TcpStream::connect(("127.0.0.1", port)).is_ok());
    let kill = Command::new("kill")
        .args(["-TERM", &pid.to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let status = wait_bounded(&mut procs.0[0], Duration::from_secs(10));
    assert!(status.success(), "router exited with {status} on SIGTERM");
}

#[test]
fn the_router_refuses_a_bad_config_with_status_2() {
    let dir = tmp("router-bad");
    let bad = dir.join("bad.json5");
    std::fs::write(&bad, "{ mode: \"router\", listen: { endpoints: 7 } }").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_swarm"))
        .args(["router", "--config"])
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("bad.json5"), "{err}");
}

#[test]
fn robot_node_rejects_a_bad_id_naming_the_flag() {
    let o = Command::new(common::bin("robot-node"))
        .args(["--id", "seven", "--scenario"])
        .arg(root().join("configs/paper.toml"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--id") && err.contains("auto"), "{err}");
}

fn wait_bounded(child: &mut std::process::Child, limit: Duration) -> std::process::ExitStatus {
    let end = std::time::Instant::now() + limit;
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s;
        }
        if std::time::Instant::now() > end {
            let _ = child.kill();
            panic!("the router did not exit within {limit:?} of SIGTERM");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}
