//! What a careless user or a crash does to `swarm run` and the processes:
//! a launcher killed by SIGKILL leaves no process of its run behind, no
//! numeric flag, however absurd, panics a binary; and what Zenoh says of
//! a process's links (`RUST_LOG`) is in that process's log.

mod common;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::*;

#[test]
fn a_launcher_killed_by_sigkill_leaves_no_process_of_its_run() {
    let dir = tmp("orphans");
    let scenario = paper(&dir, 60.0, "min_energy");
    let out = dir.join("run");
    let mut swarm = Command::new(env!("CARGO_BIN_EXE_swarm"))
        .arg("run")
        .arg("--scenario")
        .arg(&scenario)
        .args([
            "--no-view",
            "--no-record",
            "--no-plots",
            "--pace",
            "1",
            "--out",
        ])
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let needle = out.to_string_lossy().into_owned();
    let end = Instant::now() + Duration::from_secs(60);
    while processes_mentioning(&needle).len() < 7 {
        assert!(
            Instant::now() < end,
            "the run never started its 7 processes"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    swarm.kill().unwrap(); // SIGKILL
    swarm.wait().unwrap();
    let killed = Instant::now();
    while !processes_mentioning(&needle).is_empty() && killed.elapsed() < Duration::from_secs(5) {
        std::thread::sleep(Duration::from_millis(50));
    }
    let left = processes_mentioning(&needle);
    let took = killed.elapsed();
    // Clean up whatever is left before failing.
    for p in &left {
        if let Some(pid) = p.split(':').next() {
            let _ = Command::new("kill").args(["-KILL", pid]).status();
        }
    }
    assert!(left.is_empty(), "left behind after {took:?}: {left:#?}");
    assert!(
        took <= Duration::from_secs(2),
        "the run's processes took {took:?} to go"
    );
}

/// A flag's value and what the binary may do with it: refuse it (exit 2)
/// or take it (exit 0, or still running when the test stops it).
fn try_flag(bin: &str, args: &[String]) -> (Option<i32>, String) {
    let mut child = Command::new(bin)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let end = Instant::now() + Duration::from_secs(3);
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s.code();
        }
        if Instant::now() > end {
            let _ = child.kill();
            let _ = child.wait();
            break None; // taken: it was running
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut err = String::new();
    if let Some(mut e) = child.stderr.take() {
        use std::io::Read;
        let _ = e.read_to_string(&mut err);
    }
    (status, err)
}

#[test]
fn no_numeric_flag_panics_whatever_its_value() {
    let dir = tmp("flags");
    let scenario = paper(&dir, 0.5, "min_energy");
    let s = scenario.to_string_lossy().into_owned();
    let out = dir.join("out").to_string_lossy().into_owned();
    let world = common::bin("sim-world");
    let robot = common::bin("robot-node");
    let swarm = env!("CARGO_BIN_EXE_swarm");
    // What each binary runs with besides the flag under test (a fresh port
    // each time: a refused value exits at once, a taken one runs).
    let base = |bin: &str, sub: &str| -> Vec<String> {
        let listen = format!("tcp/127.0.0.1:{}", free_port());
        let v: Vec<&str> = if bin == world {
            vec![
                "--scenario",
                &s,
                "--out",
                &out,
                "--listen",
                &listen,
                "--no-multicast-scouting",
                "--no-record",
                "--expect",
                "0",
            ]
        } else if bin == robot {
            vec![
                "--id",
                "0",
                "--scenario",
                &s,
                "--connect",
                &listen,
                "--no-multicast-scouting",
            ]
        } else {
            match sub {
                "run" => vec![
                    "run",
                    "--scenario",
                    &s,
                    "--no-view",
                    "--no-record",
                    "--no-plots",
                ],
                "snapshot" => vec![
                    "snapshot",
                    "--scenario",
                    &s,
                    "--positions",
                    "/nonexistent.json",
                ],
                "faultsim" => vec!["faultsim", "--set", "time.duration=0.1"],
                _ => vec!["replay", "/nonexistent.mcap", "--no-view"],
            }
        };
        v.into_iter().map(str::to_owned).collect()
    };
    let table = [
        (world, "", "--start-timeout"),
        (world, "", "--tick-timeout"),
        (world, "", "--hold-ticks"),
        (world, "", "--first-tick-wait"),
        (world, "", "--start-ticks"),
        (world, "", "--pace"),
        (world, "", "--view-linger"),
        (world, "", "--expect"),
        (robot, "", "--realtime-wait"),
        (robot, "", "--position-every"),
        (swarm, "run", "--tick-timeout"),
        (swarm, "run", "--pace"),
        (swarm, "run", "--view-linger"),
        (swarm, "run", "--realtime-wait"),
        (swarm, "run", "--position-every"),
        (swarm, "run", "--start-ticks"),
        (swarm, "run", "--first-tick-wait"),
        (swarm, "snapshot", "--time"),
        (swarm, "faultsim", "--seeds"),
        (swarm, "replay", "--speed"),
        (swarm, "replay", "--linger"),
    ];
    for (bin, sub, flag) in table {
        for v in ["0", "-1", "NaN", "1e300", "1e-300", "inf"] {
            let mut args = base(bin, sub);
            args.push(format!("{flag}={v}"));
            let (status, err) = try_flag(bin, &args);
            let name = format!("{} {sub} {flag}={v}", bin.rsplit('/').next().unwrap_or(bin));
            assert!(!err.contains("panicked"), "{name} panicked:\n{err}");
            assert!(
                matches!(status, None | Some(0) | Some(1) | Some(2)),
                "{name}: exit {status:?}\n{err}"
            );
            if ["NaN", "1e300", "inf", "-1"].contains(&v) {
                assert_eq!(status, Some(2), "{name} was not refused:\n{err}");
                assert!(
                    err.contains(flag),
                    "{name}: the error does not name the flag:\n{err}"
                );
                let lines = err.lines().filter(|l| l.starts_with("error")).count();
                assert_eq!(lines, 1, "{name}: one error line expected:\n{err}");
            }
        }
    }
}

#[test]
fn a_view_port_out_of_range_is_bad_input() {
    let dir = tmp("view-port");
    let scenario = paper(&dir, 0.5, "min_energy");
    let o = Command::new(common::bin("sim-world"))
        .arg("--scenario")
        .arg(&scenario)
        .args(["--view", "127.0.0.1:99999"])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn zenohs_own_log_goes_into_each_processs_log() {
    let dir = tmp("zenoh-log");
    let scenario = paper(&dir, 0.5, "lloyd");
    let out = dir.join("run");
    let status = Command::new(env!("CARGO_BIN_EXE_swarm"))
        .arg("run")
        .arg("--scenario")
        .arg(&scenario)
        .args(["--no-view", "--no-record", "--no-plots", "--out"])
        .arg(&out)
        .env("RUST_LOG", "zenoh::net::runtime=info")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success(), "swarm run failed: {status}");
    let names = (0..6)
        .map(|id| format!("robot-{id}"))
        .chain(["sim-world".into()]);
    for name in names {
        let log = std::fs::read_to_string(out.join(format!("logs/{name}.log"))).unwrap();
        assert!(
            log.contains("Using ZID"),
            "{name}'s log has no line of Zenoh's own:\n{log}"
        );
    }
}
