//! The decentralized swarm over loopback Zenoh reproduces the in-process
//! simulation bit for bit in lockstep: every law that runs on robots, with
//! safety constraints, with obstacles, with ids granted by the world, and
//! when a robot is lost between its pose and its position.

mod common;

use std::process::Command;
use std::time::Duration;

use common::*;

fn run_and_compare(law: &str) {
    run_and_compare_with(law, &[], None);
}

/// `transport`: `swarm run --transport`, or `None` for its default (a Unix
/// socket).
fn run_and_compare_with(law: &str, sets: &[&str], transport: Option<&str>) {
    let dir = tmp(&format!("lockstep-{law}"));
    let scenario = root().join("configs/paper.toml");
    let out = dir.join("run");
    let o = Command::new(env!("CARGO_BIN_EXE_swarm"))
        .args([
            "run",
            "--no-view",
            "--law",
            law,
            "--poses",
            "--no-plots",
            "--out",
        ])
        .arg(&out)
        .args(sets.iter().flat_map(|s| ["--set", s]))
        .args(transport.iter().flat_map(|t| ["--transport", t]))
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "swarm run failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let left = processes_mentioning(out.to_str().unwrap());
    assert!(left.is_empty(), "swarm run left processes behind: {left:?}");
    let expected = compare_poses_with(&dir, &scenario, law, sets);
    let a = std::fs::read(out.join("poses.csv")).unwrap();
    let b = std::fs::read(&expected).unwrap();
    assert_eq!(a.len(), b.len(), "{law}: different number of pose rows");
    assert!(
        a == b,
        "{law}: the lockstep run differs from the in-process run"
    );
    // Same figures too: the same time series, byte for byte, and every
    // field of metrics.json that both write (the run adds its timing).
    let series = |d: &std::path::Path| std::fs::read(d.join("timeseries.csv")).unwrap();
    assert!(
        series(&out) == series(&dir.join("compare")),
        "{law}: timeseries.csv differs"
    );
    let m = json(&out.join("metrics.json"));
    let c = json(&dir.join("compare/metrics.json"));
    let (mine, theirs) = (&m["laws"][law], &c["laws"][law]);
    let common = theirs.as_object().unwrap();
    assert!(common.len() > 15, "{common:?}");
    for (key, value) in common {
        assert_eq!(&mine[key], value, "{law}: metrics.json's {key} differs");
    }
    for key in ["robots", "dt", "steps", "dynamics", "scenario"] {
        assert_eq!(m[key], c[key], "metrics.json's {key} differs");
    }
    let net = json(&out.join("network.json"));
    assert_eq!(net["robots"].as_array().unwrap().len(), 6);
    for r in net["robots"].as_array().unwrap() {
        for key in [
            "id",
            "position_msgs_per_tick_mean",
            "position_msgs_per_tick_max",
            "delaunay_share",
            "bytes_in",
            "bytes_out",
        ] {
            assert!(r.get(key).is_some(), "network.json robot lacks {key}");
        }
    }
    assert!(net["mean_delaunay_degree"].as_f64().unwrap() > 1.0);
}

#[test]
fn lockstep_min_energy_reproduces_the_in_process_run() {
    run_and_compare("min_energy");
}

#[test]
fn lockstep_lee_neumann_reproduces_the_in_process_run_over_tcp_too() {
    // Bit for bit whatever the transport: this one over TCP on loopback.
    run_and_compare_with("lee_neumann", &[], Some("tcp"));
}

/// With the neighbours' feed-forward (the default, set here so that the
/// test keeps covering it), whose `∂G_j/∂t` must travel too.
#[test]
fn lockstep_min_energy_swarm_reproduces_the_in_process_run() {
    run_and_compare_with("min_energy_swarm", &["law.neighbour_feed_forward=1"], None);
}

/// `configs/<config>` cut to `seconds`, written into `dir`, run by `swarm
/// run` in lockstep with `args`: the scenario's path and the run's folder.
fn run_shortened(
    dir: &std::path::Path,
    config: &str,
    seconds: f64,
    args: &[&str],
) -> (std::path::PathBuf, std::path::PathBuf) {
    let text = std::fs::read_to_string(root().join("configs").join(config))
        .unwrap()
        .replace("duration = 60.0", &format!("duration = {seconds:?}"));
    let scenario = dir.join(config);
    std::fs::write(&scenario, text).unwrap();
    let out = dir.join("run");
    let o = Command::new(env!("CARGO_BIN_EXE_swarm"))
        .args(["run", "--no-view", "--poses", "--no-plots", "--scenario"])
        .arg(&scenario)
        .arg("--out")
        .arg(&out)
        .args(args)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "swarm run failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    (scenario, out)
}

#[test]
fn lockstep_with_safety_constraints_reproduces_the_in_process_run() {
    // 20 robots packed on a grid: many neighbours at exactly equal
    // distances, so the barrier rows' order must not depend on the order in
    // which a robot heard them.
    let dir = tmp("lockstep-safety");
    let (scenario, out) = run_shortened(&dir, "safety.toml", 2.0, &[]);
    let expected = compare_poses(&dir, &scenario, "min_energy");
    assert!(
        std::fs::read(out.join("poses.csv")).unwrap() == std::fs::read(expected).unwrap(),
        "the lockstep run with safety differs"
    );
    let m = json(&out.join("metrics.json"));
    assert!(
        m["laws"]["min_energy"]["min_pairwise_distance"]
            .as_f64()
            .unwrap()
            >= 0.15 - 2.0 * 0.2 * 0.033
    );
    assert!(m["laws"]["min_energy"]
        .get("safety_changed_share")
        .is_some());
}

#[test]
fn lockstep_with_obstacles_reproduces_the_in_process_run() {
    // Robots read the obstacles from the scenario; nothing new travels, and
    // every free region, integral and barrier is the in-process one.
    let dir = tmp("lockstep-obstacles");
    let law = "min_energy_swarm";
    let (scenario, out) = run_shortened(&dir, "obstacles.toml", 4.0, &["--law", law]);
    let expected = compare_poses(&dir, &scenario, law);
    assert!(
        std::fs::read(out.join("poses.csv")).unwrap() == std::fs::read(expected).unwrap(),
        "the lockstep run with obstacles differs"
    );
    let m = json(&out.join("metrics.json"));
    let c = json(&dir.join("compare/metrics.json"));
    let clearance = &m["laws"][law]["min_obstacle_clearance"];
    assert_eq!(clearance, &c["laws"][law]["min_obstacle_clearance"]);
    assert!(
        clearance.as_f64().unwrap() > 0.06 - 0.2 * 0.033,
        "{clearance}"
    );
    assert_eq!(m["scenario"], c["scenario"]);
}

#[test]
fn robots_started_with_id_auto_are_granted_distinct_ids_and_reproduce_the_run() {
    let dir = tmp("auto-id");
    let scenario = paper(&dir, 4.0, "min_energy");
    let mut procs = Procs::default();
    let world = start_world(&mut procs, &dir, &scenario, &[]);
    let logs: Vec<_> = (0..6).map(|k| dir.join(format!("auto-{k}.log"))).collect();
    for log in &logs {
        start_robot_as(&mut procs, log, &scenario, &world, "auto", &[]);
    }
    wait_world(&mut procs, Duration::from_secs(120));
    let mut granted: Vec<u32> = logs
        .iter()
        .filter_map(|l| {
            let text = std::fs::read_to_string(l).unwrap();
            text.split("the world granted id ")
                .nth(1)?
                .split_whitespace()
                .next()?
                .parse()
                .ok()
        })
        .collect();
    granted.sort_unstable();
    assert_eq!(granted, vec![0, 1, 2, 3, 4, 5]);
    let expected = compare_poses(&dir, &scenario, "min_energy");
    let a = std::fs::read(world.out.join("poses.csv")).unwrap();
    let b = std::fs::read(expected).unwrap();
    assert!(
        a == b,
        "the run with granted ids differs from the in-process run"
    );
}

#[test]
fn a_robot_lost_between_its_pose_and_its_position_is_recounted_without_a_wait() {
    // A seventh "robot" says hello, takes its first pose and vanishes
    // before publishing a position. The poses' counts announced it, so its
    // neighbours wait for it until the world, seeing its liveliness token
    // go, recounts the tick without it.
    use coverage_wire::{HelloMsg, Message};
    let dir = tmp("recount");
    let scenario = paper(&dir, 2.0, "lloyd");
    let mut procs = Procs::default();
    let world = start_swarm(&mut procs, &dir, &scenario, &["--expect", "7"], 6);
    with_session(&world, async |s, keys| {
        let pose = s.declare_subscriber(keys.pose(6)).await.unwrap();
        let _token = s.liveliness().declare_token(keys.alive(6)).await.unwrap();
        let hello = coverage_wire::encode(&Message::Hello(HelloMsg::new(6, Some([0.0, 0.0, 0.0]))));
        let end = std::time::Instant::now() + Duration::from_secs(60);
        loop {
            assert!(
                std::time::Instant::now() < end,
                "the world never sent robot 6 a pose"
            );
            s.put(keys.hello(6), hello.clone()).await.unwrap();
            if let Ok(Ok(_)) =
                tokio::time::timeout(Duration::from_millis(200), pose.recv_async()).await
            {
                break;
            }
        }
        s.close().await.unwrap();
    });
    wait_world(&mut procs, Duration::from_secs(120));
    let m = json(&world.out.join("metrics.json"));
    let law = &m["laws"]["lloyd"];
    assert_eq!(law["failures"].as_array().unwrap().len(), 1, "{law}");
    assert_eq!(robots_final(&m, "lloyd"), 6);
    for id in 0..6 {
        let log = std::fs::read_to_string(dir.join(format!("robot-{id}.log"))).unwrap();
        assert!(
            !log.contains("still missing robots"),
            "robot {id} waited for the lost robot:\n{log}"
        );
    }
}
