//! A real-time swarm on a lossy network: `swarm run` inside a private
//! network namespace whose loopback drops a share of the packets it
//! receives at random (iptables' `statistic` match on INPUT: every packet,
//! both directions). Over `--transport udp` the per-tick messages go best
//! effort, so a loss costs one message; over `--transport tcp` a lost
//! segment holds back everything behind it until it is resent.
//!
//! Needs root, `ip` and `iptables`: SKIPPED otherwise, unless
//! COVERAGE_REQUIRE_NETNS=1 (as CI sets it) makes that a failure. Nothing
//! here times anything: the figures compared are shares and counts of one
//! run each, side by side (BENCHMARKS.md, "Lossy networks", has the table).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use common::*;

/// The share of packets the namespace's loopback drops.
const LOSS: f64 = 0.05;
/// Simulated seconds of each run.
const SECONDS: f64 = 8.0;

/// A network namespace with its loopback up, deleted on drop.
struct Namespace(String);

impl Namespace {
    /// A namespace dropping `loss` of what it receives, or why none can be
    /// made here.
    fn new(tag: &str, loss: f64) -> Result<Self, String> {
        let name = format!("coverage-test-{}-{tag}", std::process::id());
        let run = |args: &[&str]| -> Result<(), String> {
            let out = Command::new(args[0])
                .args(&args[1..])
                .output()
                .map_err(|e| format!("cannot run {}: {e}", args[0]))?;
            if out.status.success() {
                Ok(())
            } else {
                Err(format!(
                    "`{}` failed: {}",
                    args.join(" "),
                    String::from_utf8_lossy(&out.stderr).trim()
                ))
            }
        };
        run(&["ip", "netns", "add", &name])?;
        let ns = Namespace(name);
        let exec = |rest: &[&str]| {
            let mut args = vec!["ip", "netns", "exec", &ns.0];
            args.extend_from_slice(rest);
            run(&args)
        };
        exec(&["ip", "link", "set", "lo", "up"])?;
        let p = format!("{loss:.4}");
        exec(&[
            "iptables",
            "-A",
            "INPUT",
            "-m",
            "statistic",
            "--mode",
            "random",
            "--probability",
            &p,
            "-j",
            "DROP",
        ])?;
        Ok(ns)
    }

    /// `command` with `args`, to run inside the namespace.
    fn command(&self, command: &str) -> Command {
        let mut c = Command::new("ip");
        c.args(["netns", "exec", &self.0, command]);
        c
    }
}

impl Drop for Namespace {
    fn drop(&mut self) {
        let _ = Command::new("ip").args(["netns", "del", &self.0]).status();
    }
}

/// `configs/faults.toml` (12 robots, Lloyd) cut to [`SECONDS`].
fn faults(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(root().join("configs/faults.toml")).unwrap();
    let text = text.replace("duration = 40.0", &format!("duration = {SECONDS}"));
    let p = dir.join("faults.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// One real-time run of `scenario` over `transport` in `ns`; its law's
/// metrics.
fn run(ns: &Namespace, dir: &Path, scenario: &Path, transport: &str) -> serde_json::Value {
    let out = dir.join(transport);
    let mut procs = Procs::default();
    let child = ns
        .command(env!("CARGO_BIN_EXE_swarm"))
        .args(["run", "--mode", "realtime", "--no-view", "--no-plots"])
        .arg("--transport")
        .arg(transport)
        .arg("--scenario")
        .arg(scenario)
        .arg("--out")
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::fs::File::create(dir.join(format!("{transport}.log"))).unwrap())
        .spawn()
        .unwrap();
    procs.0.push(child);
    wait_world(&mut procs, Duration::from_secs(240));
    let m = json(&out.join("metrics.json"));
    m["laws"]["lloyd"].clone()
}

fn share(law: &serde_json::Value) -> f64 {
    law["robot_on_time_share"]
        .as_f64()
        .expect("robot_on_time_share")
}

fn lost(law: &serde_json::Value, kind: &str) -> u64 {
    law["messages_lost"][kind].as_u64().expect("messages_lost")
}

#[test]
fn a_lossy_loopback_costs_udp_single_messages_and_drops_nobody() {
    let test = "a_lossy_loopback_costs_udp_single_messages_and_drops_nobody";
    let ns = match Namespace::new("loss", LOSS) {
        Ok(ns) => ns,
        Err(why) => return skip(test, "COVERAGE_REQUIRE_NETNS", &why),
    };
    let dir = tmp("lossy");
    let scenario = faults(&dir);
    let udp = run(&ns, &dir, &scenario, "udp");
    let tcp = run(&ns, &dir, &scenario, "tcp");
    for (name, law) in [("udp", &udp), ("tcp", &tcp)] {
        assert_eq!(robots_final_of(law), 12, "{name}: robots left {law}");
        assert_eq!(law["failures"], serde_json::json!([]), "{name}: {law}");
        assert_eq!(law["joins"], serde_json::json!([]), "{name}: {law}");
    }
    // The loss was there, and counted per kind: UDP loses single clocks
    // (one copy each) and, rarely, both copies of a command, where TCP
    // resends them late.
    assert!(lost(&udp, "clock") > 0, "udp lost no clock: {udp}");
    assert!(lost(&udp, "command") > 0, "udp lost no command: {udp}");
    assert_eq!(
        lost(&tcp, "clock"),
        0,
        "tcp loses nothing, it delays: {tcp}"
    );
    assert!(
        tcp["late_robot_ticks"].as_u64().unwrap() > 0,
        "tcp was never late at {LOSS} loss: {tcp}"
    );
    // Measured side by side in one test: UDP keeps more robot-ticks on
    // time than TCP does on the same lossy link.
    assert!(
        share(&udp) > share(&tcp),
        "robot_on_time_share: udp {} not above tcp {}",
        share(&udp),
        share(&tcp)
    );
}

fn robots_final_of(law: &serde_json::Value) -> usize {
    law["robots_final"].as_array().map_or(0, Vec::len)
}
