//! The swarm's processes over loopback Zenoh: a robot started by hand
//! joins, garbage on every key is refused and counted, signals stop every
//! process, a second claim of a running id is refused, robots stop without
//! a world, and killed, failed and restarted robots are survived.

mod common;

use std::process::Command;
use std::time::Duration;

use common::*;

#[test]
fn a_robot_started_by_hand_joins_a_running_swarm() {
    let dir = tmp("join");
    let scenario = paper(&dir, 6.0, "lloyd");
    let mut procs = Procs::default();
    let world = start_swarm(&mut procs, &dir, &scenario, &[], 6);
    // Once the run is under way, a seventh robot joins near a corner.
    world.wait_for_tick(20);
    start_robot(
        &mut procs,
        &dir,
        &scenario,
        &world,
        6,
        &["--pose", "1.4,0.8,3.14"],
    );
    wait_world(&mut procs, Duration::from_secs(120));
    let m = json(&world.out.join("metrics.json"));
    let law = &m["laws"]["lloyd"];
    let joins = law["joins"].as_array().unwrap();
    assert_eq!(joins.len(), 1, "{joins:?}");
    assert_eq!(joins[0]["id"], 6);
    assert!(law["robots_final"]
        .as_array()
        .unwrap()
        .contains(&serde_json::json!(6)));
    // It moved: the swarm covered for it and it covered its own cell.
    let poses = std::fs::read_to_string(world.out.join("poses.csv")).unwrap();
    let mine: Vec<(f64, f64)> = poses
        .lines()
        .filter(|l| l.split(',').nth(1) == Some("6"))
        .map(|l| {
            let f: Vec<f64> = l
                .split(',')
                .skip(2)
                .take(2)
                .map(|v| v.parse().unwrap())
                .collect();
            (f[0], f[1])
        })
        .collect();
    assert!(mine.len() > 20, "robot 6 took part in {} ticks", mine.len());
    let (first, last) = (mine[0], mine[mine.len() - 1]);
    assert!(
        (first.0 - last.0).hypot(first.1 - last.1) > 0.01,
        "robot 6 did not move"
    );
    let net = json(&world.out.join("network.json"));
    let r6 = net["robots"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["id"] == 6)
        .expect("robot 6 in network.json");
    assert!(
        r6["mean_delaunay_degree"].as_f64().unwrap() >= 1.0,
        "robot 6 has no neighbours"
    );
}

#[test]
fn garbage_on_every_key_is_rejected_and_counted_and_the_run_goes_on() {
    use coverage_wire::{CellKey, Keys, NeighbourGrid};

    let dir = tmp("garbage");
    let scenario = paper(&dir, 3.0, "min_energy");
    let mut procs = Procs::default();
    let world = start_swarm(&mut procs, &dir, &scenario, &[], 6);
    let keys = Keys::new(&world.prefix);
    let grid = NeighbourGrid::for_arena([-1.6, 1.6], [-1.0, 1.0], 6);
    let mut targets = vec![keys.clock()];
    for id in 0..6 {
        targets.extend([keys.pose(id), keys.command(id), keys.hello(id)]);
    }
    for y in 0..grid.ny {
        for x in 0..grid.nx {
            targets.push(keys.neighbourhood(CellKey { x, y }, 99));
        }
    }
    let valid = coverage_wire::encode(&coverage_wire::Message::Position(
        coverage_wire::PositionMsg::new(99, 0, [0.0, 0.0]),
    ));
    let payloads: Vec<Vec<u8>> = vec![
        b"garbage".to_vec(),
        vec![0xff; 40],
        valid[..valid.len() - 3].to_vec(),
        [valid.as_slice(), &[7u8]].concat(),
        Vec::new(),
    ];
    let sent = with_session(&world, async |s, _| {
        let mut sent = 0;
        // Keep injecting while the world runs (it finishes by itself).
        for _ in 0..400 {
            for t in &targets {
                for p in &payloads {
                    s.put(t.clone(), p.clone()).await.unwrap();
                    sent += 1;
                }
            }
            tokio::time::sleep(Duration::from_millis(10)).await;
            if world.progress.try_iter().last().is_some_and(|k| k >= 90) {
                break;
            }
        }
        sent
    });
    assert!(sent > 0);
    wait_world(&mut procs, Duration::from_secs(120));
    let net = json(&world.out.join("network.json"));
    assert!(
        net["world_rejected_payloads"].as_u64().unwrap() > 0,
        "the world counted no rejected payload"
    );
    for r in net["robots"].as_array().unwrap() {
        assert!(
            r["rejected_payloads"].as_u64().unwrap() > 0,
            "robot {} counted no rejected payload",
            r["id"]
        );
    }
    // And nothing of it changed the run.
    let expected = compare_poses(&dir, &scenario, "min_energy");
    assert!(
        std::fs::read(world.out.join("poses.csv")).unwrap() == std::fs::read(expected).unwrap()
    );
}

#[test]
fn ctrl_c_stops_every_process_of_the_run() {
    signal_stops_every_process_of_the_run("-INT");
}

#[test]
fn sigterm_stops_every_process_of_the_run_too() {
    // What a test harness or a supervisor sends: the robots must not be
    // left orphaned.
    signal_stops_every_process_of_the_run("-TERM");
}

fn signal_stops_every_process_of_the_run(signal: &str) {
    let dir = tmp(&format!("interrupt{signal}"));
    let scenario = paper(&dir, 600.0, "min_energy");
    let out = dir.join("run");
    let mut child = Command::new(env!("CARGO_BIN_EXE_swarm"))
        .args([
            "run",
            "--no-view",
            "--clock",
            "realtime",
            "--no-plots",
            "--scenario",
        ])
        .arg(&scenario)
        .arg("--out")
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let needle = out.to_str().unwrap().to_owned();
    // Wait until the world and the robots are up.
    let start = std::time::Instant::now();
    while processes_mentioning(&needle).len() < 7 {
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "the run never started"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(500));
    let status = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let end = std::time::Instant::now() + Duration::from_secs(20);
    let code = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s.code();
        }
        if std::time::Instant::now() > end {
            let _ = child.kill();
            panic!("swarm run did not stop on {signal}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    assert_eq!(code, Some(130));
    let mut err = String::new();
    std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut err).unwrap();
    assert!(err.contains("interrupted"), "{err}");
    std::thread::sleep(Duration::from_millis(200));
    let left = processes_mentioning(&needle);
    assert!(left.is_empty(), "processes left behind: {left:?}");
}

#[test]
fn a_second_process_claiming_a_running_robots_id_is_refused() {
    let dir = tmp("duplicate");
    let scenario = paper(&dir, 4.0, "lloyd");
    let mut procs = Procs::default();
    let world = start_swarm(&mut procs, &dir, &scenario, &[], 6);
    let k = world
        .progress
        .recv_timeout(Duration::from_secs(60))
        .expect("the world never started");
    assert!(k < 120);
    let out = Command::new(common::bin("robot-node"))
        .args(["--id", "3"])
        .arg("--scenario")
        .arg(&scenario)
        .args([
            "--connect",
            &world.endpoint,
            "--no-multicast-scouting",
            "--prefix",
            &world.prefix,
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("id 3") && err.contains("already taken"),
        "{err}"
    );
    // The swarm was not disturbed.
    wait_world(&mut procs, Duration::from_secs(120));
    let m = json(&world.out.join("metrics.json"));
    assert_eq!(
        m["laws"]["lloyd"]["robots_final"].as_array().unwrap().len(),
        6
    );
}

#[test]
fn robots_stop_when_the_world_is_lost_and_resume_when_it_returns() {
    let dir = tmp("world-loss");
    let scenario = paper(&dir, 20.0, "lloyd");
    let mut procs = Procs::default();
    let world = start_swarm(&mut procs, &dir, &scenario, &[], 6);
    world.wait_for_tick(30);
    // The world dies.
    procs.0[0].kill().unwrap();
    procs.0[0].wait().unwrap();
    std::thread::sleep(Duration::from_millis(2500));
    for (i, r) in procs.0.iter_mut().enumerate().skip(1) {
        assert!(
            r.try_wait().unwrap().is_none(),
            "robot process {i} exited when the world went away"
        );
    }
    for id in 0..6 {
        let log = std::fs::read_to_string(dir.join(format!("robot-{id}.log"))).unwrap();
        assert!(
            log.contains("no word from the world"),
            "robot {id} did not notice: {log}"
        );
    }
    // A new world on the same endpoint and prefix picks the robots up where
    // they stood, and its run completes.
    let port = world.endpoint.rsplit(':').next().unwrap().to_owned();
    let out2 = dir.join("out2");
    let mut second = Command::new(common::bin("sim-world"))
        .arg("--scenario")
        .arg(&scenario)
        .arg("--out")
        .arg(&out2)
        .args([
            "--listen",
            &format!("tcp/127.0.0.1:{port}"),
            "--no-multicast-scouting",
            "--prefix",
            &world.prefix,
            "--poses",
        ])
        .args(["--set", "time.duration=3"])
        .stdout(std::process::Stdio::null())
        .stderr(std::fs::File::create(dir.join("world2.log")).unwrap())
        .spawn()
        .unwrap();
    let end = std::time::Instant::now() + Duration::from_secs(90);
    let status = loop {
        if let Some(s) = second.try_wait().unwrap() {
            break s;
        }
        if std::time::Instant::now() > end {
            let _ = second.kill();
            panic!("the second world did not finish");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(status.success());
    let m = json(&out2.join("metrics.json"));
    assert_eq!(
        m["laws"]["lloyd"]["robots_final"].as_array().unwrap().len(),
        6
    );
    // Tick 0 of the second world is where the robots were, not the scenario's start.
    let poses = std::fs::read_to_string(out2.join("poses.csv")).unwrap();
    let first: Vec<&str> = poses.lines().skip(1).take(6).collect();
    let moved = first.iter().any(|l| {
        let y: f64 = l.split(',').nth(3).unwrap().parse().unwrap();
        (y + 0.8).abs() > 1e-3
    });
    assert!(
        moved,
        "the second world started from the scenario's poses: {first:?}"
    );
}

#[test]
fn killing_three_of_twelve_robots_in_real_time_is_survived() {
    let dir = tmp("faults");
    let out = dir.join("run");
    let o = Command::new(env!("CARGO_BIN_EXE_swarm"))
        .args([
            "run",
            "--no-view",
            // `--mode`: the documented alias of `--clock` on `swarm run`.
            "--mode",
            "realtime",
            "--no-plots",
            "--kill",
            "2@20,5@20,9@20",
            "--set",
            "time.duration=32",
            "--scenario",
        ])
        .arg(root().join("configs/faults.toml"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    // swarm run fails if any process it did not kill exits.
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m = json(&out.join("metrics.json"));
    let law = &m["laws"]["lloyd"];
    let failures = law["failures"].as_array().unwrap();
    assert_eq!(failures.len(), 3, "{failures:?}");
    for f in failures {
        let killed = f["killed_at"].as_f64().unwrap();
        assert!((20.0..20.5).contains(&killed), "{f}");
        let detected = f["detected_after_s"]
            .as_f64()
            .expect("every survivor dropped it");
        assert!(
            detected <= 0.5,
            "robot {} dropped only after {detected} s",
            f["id"]
        );
    }
    let recovery = law["recovery_time_s"]
        .as_f64()
        .expect("J came back within the margin");
    assert!(recovery <= 15.0, "recovery took {recovery} s");
    println!(
        "recovery after killing 3 of 12 robots: {recovery:.2} s (margin {} m²)",
        law["recovery_margin"]
    );
    let survivors: Vec<u64> = law["robots_final"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    assert_eq!(survivors, vec![0, 1, 3, 4, 6, 7, 8, 10, 11]);
}

#[test]
fn after_failures_at_random_times_the_survivors_cells_still_partition_the_arena() {
    // Seeded "random" kill times; lockstep, so the robots' own cells are
    // computed from one snapshot and must partition the arena exactly.
    let dir = tmp("partition-after-failures");
    let out = dir.join("run");
    let o = Command::new(env!("CARGO_BIN_EXE_swarm"))
        .args([
            "run",
            "--no-view",
            "--no-plots",
            "--kill",
            "7@1.35,1@2.47,10@3.05",
            "--set",
            "time.duration=5",
            "--tick-timeout",
            "1",
            "--scenario",
        ])
        .arg(root().join("configs/faults.toml"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m = json(&out.join("metrics.json"));
    let law = &m["laws"]["lloyd"];
    assert_eq!(law["failures"].as_array().unwrap().len(), 3);
    assert_eq!(law["robots_final"].as_array().unwrap().len(), 9);
    let checked = law["partition_checked_ticks"].as_u64().unwrap();
    let gap = law["partition_error_max"].as_f64().unwrap();
    assert!(checked > 30, "only {checked} ticks were checked");
    assert!(
        gap <= 1e-9,
        "the survivors' own cells leave a relative gap of {gap}"
    );
    // The world recounts a tick in which a robot is lost: no survivor
    // waits out its timeout for the dead robot's position.
    for id in 0..12 {
        let log =
            std::fs::read_to_string(out.join(format!("logs/robot-{id}.log"))).unwrap_or_default();
        assert!(
            !log.contains("still missing robots"),
            "robot {id} waited for a lost robot:\n{log}"
        );
    }
}

#[test]
fn a_robot_restarted_with_the_same_id_rejoins() {
    let dir = tmp("restart");
    let scenario = paper(&dir, 8.0, "lloyd");
    let mut procs = Procs::default();
    let world = start_swarm(&mut procs, &dir, &scenario, &["--tick-timeout", "1"], 6);
    world.wait_for_tick(20);
    // Robot 3 crashes (procs: the world, then robots 0..6).
    procs.0[4].kill().unwrap();
    procs.0[4].wait().unwrap();
    let end = std::time::Instant::now() + Duration::from_secs(20);
    while !std::fs::read_to_string(dir.join("world.log"))
        .unwrap()
        .contains("robot 3 is gone")
    {
        assert!(std::time::Instant::now() < end, "the world never noticed");
        std::thread::sleep(Duration::from_millis(20));
    }
    // ... and is started again with the same id.
    start_robot(&mut procs, &dir, &scenario, &world, 3, &[]);
    wait_world(&mut procs, Duration::from_secs(120));
    let m = json(&world.out.join("metrics.json"));
    let law = &m["laws"]["lloyd"];
    assert_eq!(law["failures"].as_array().unwrap().len(), 1);
    assert!(
        law["joins"]
            .as_array()
            .unwrap()
            .iter()
            .any(|j| j["id"] == 3),
        "{}",
        law["joins"]
    );
    assert_eq!(law["robots_final"].as_array().unwrap().len(), 6);
}
