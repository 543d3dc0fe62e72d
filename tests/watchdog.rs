//! The tests' watchdog (`tests/common/watchdog.rs`) ends a test that hangs:
//! this binary runs itself on a test that starts a process and then waits
//! forever, and checks that it fails within seconds, names the test, and
//! leaves its process stopped.

mod common;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{Procs, Watchdog};

/// Set when this binary runs itself for the hanging test.
const HANG: &str = "COVERAGE_WATCHDOG_HANG";

#[test]
#[ignore = "run by a_hanging_test_is_ended_with_its_processes"]
fn hangs_with_a_child() {
    if std::env::var_os(HANG).is_none() {
        return;
    }
    let sleeper = Command::new("sleep").arg("300").spawn().unwrap();
    println!("child {}", sleeper.id());
    let _procs = Procs(vec![sleeper], Watchdog::arm(Duration::from_secs(1)));
    loop {
        std::thread::park();
    }
}

#[test]
fn a_hanging_test_is_ended_with_its_processes() {
    let started = Instant::now();
    let mut run = Command::new(std::env::current_exe().unwrap())
        .args(["--ignored", "--exact", "hangs_with_a_child", "--nocapture"])
        .env(HANG, "1")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Bounded here too: should the watchdog fail, this test must not hang.
    let end = started + Duration::from_secs(60);
    while run.try_wait().unwrap().is_none() {
        if Instant::now() > end {
            let _ = run.kill();
            panic!("the watchdog did not end the hanging test within 60 s");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let out = run.wait_with_output().unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert_eq!(out.status.code(), Some(101), "{stdout}\n{stderr}");
    assert!(
        stderr.contains("watchdog: hangs_with_a_child still running after 1 s"),
        "{stderr}"
    );
    let child: u32 = stdout
        .lines()
        .find_map(|l| l.strip_prefix("child ")?.trim().parse().ok())
        .unwrap_or_else(|| panic!("no child reported: {stdout}"));
    // Its child was stopped (and, orphaned, reaped by init): gone or a
    // zombie at most.
    let state = std::fs::read_to_string(format!("/proc/{child}/stat")).unwrap_or_default();
    let alive = state
        .rsplit_once(')')
        .and_then(|(_, rest)| rest.split_whitespace().next())
        .is_some_and(|s| s != "Z");
    assert!(
        !alive,
        "the hanging test's child {child} still runs: {state}"
    );
}
