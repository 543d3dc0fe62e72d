//! Operator edits over Zenoh, without a browser (the world started with
//! `--edits-from-network`; without it they are refused, see
//! `plausible_forgeries.rs`): the world schedules them as
//! versioned density updates, refuses bad ones, every robot computes with
//! the new version from the same tick (so `swarm compare` on the scenario
//! the world wrote reproduces the run), and a robot that joins later
//! fetches the updates it missed.

mod common;

use std::time::Duration;

use common::*;
use coverage_density::{Bump, Density, Weight};
use coverage_wire::{encode, EditMsg, Message};

fn bump(x: f64, y: f64, width: f64) -> Bump {
    Bump {
        center: [x, y],
        width,
        weight: Weight::constant(250.0),
        orbit: None,
    }
}

fn edit(version: u32, bumps: &[Bump]) -> Vec<u8> {
    encode(&Message::Edit(EditMsg::new(version, 0.5, bumps)))
}

#[test]
fn edits_become_versioned_updates_that_every_robot_takes_at_the_same_tick() {
    let dir = tmp("edits");
    let scenario = paper(&dir, 5.0, "min_energy");
    let mut procs = Procs::default();
    let world = start_swarm(
        &mut procs,
        &dir,
        &scenario,
        &["--pace", "2", "--edits-from-network"],
        6,
    );
    world.wait_for_tick(20);
    let paper_bumps = Density::paper().bumps;
    let mut added = paper_bumps.clone();
    added.push(bump(1.15, 0.65, 0.1));
    let mut moved = added.clone();
    moved[2].center = [1.2, -0.6];
    with_session(&world, async |s, keys| {
        // Refused by the world: a negative width, then a payload that is
        // not an edit at all.
        s.put(keys.edit(), edit(0, &[bump(0.0, 0.0, -1.0)]))
            .await
            .unwrap();
        s.put(keys.edit(), b"not an edit".to_vec()).await.unwrap();
        tokio::time::sleep(Duration::from_millis(200)).await;
        s.put(keys.edit(), edit(0, &added)).await.unwrap();
        tokio::time::sleep(Duration::from_millis(600)).await;
        s.put(keys.edit(), edit(1, &moved)).await.unwrap();
    });
    wait_world(&mut procs, Duration::from_secs(120));

    let log = std::fs::read_to_string(dir.join("world.log")).unwrap();
    assert!(log.contains("operator edit refused"), "{log}");
    let written = std::fs::read_to_string(world.out.join("scenario.toml")).unwrap();
    let ended = coverage_scenario::Scenario::from_toml(&written, "scenario.toml").unwrap();
    let updates = &ended.density.updates;
    assert_eq!(updates.len(), 2, "{written}");
    assert_eq!(updates[0].bumps, added);
    assert_eq!(updates[1].bumps, moved);
    assert!(updates[1].start >= updates[0].end());

    // Every robot computed with each version from the tick it started.
    let rec = coverage_record::read(&world.out.join("run.mcap")).unwrap();
    assert_eq!(rec.density, ended.density);
    for f in &rec.frames {
        // A frame shows each robot's last command: the one of tick k - 1.
        let previous = (f.tick as f64 - 1.0) * ended.time.dt;
        let expected = ended.density.version_at(previous);
        for r in &f.robots {
            if f.tick > 0 {
                assert_eq!(
                    r.density_version, expected,
                    "robot {} at tick {}",
                    r.id, f.tick
                );
            }
        }
    }
    // The MCAP project's own reader (Python, independent of the Rust
    // writer) accepts the recording: summary, schemas, JSON, log times.
    let has_reader = std::process::Command::new("python3")
        .args(["-c", "import mcap"])
        .output()
        .is_ok_and(|o| o.status.success());
    if has_reader {
        let o = std::process::Command::new(root().join("scripts/check-mcap"))
            .arg(world.out.join("run.mcap"))
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
    } else {
        skip(
            "the independent MCAP check",
            "COVERAGE_REQUIRE_MCAP_READER",
            "python3 cannot import mcap (pip install mcap)",
        );
    }
    // The Fig. 3-like figures from the recording, at the run's fractions.
    let figs = dir.join("figures");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_swarm"))
        .arg("replay")
        .arg(world.out.join("run.mcap"))
        .arg("--plots")
        .arg(&figs)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let pngs: Vec<String> = std::fs::read_dir(&figs)
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.starts_with("snapshot_min_energy_t") && n.ends_with(".png"))
        .collect();
    assert_eq!(pngs.len(), 4, "{pngs:?}");
    // And the run is the in-process run on the scenario the world wrote.
    let expected = compare_poses(&dir, &world.out.join("scenario.toml"), "min_energy");
    assert!(
        std::fs::read(world.out.join("poses.csv")).unwrap() == std::fs::read(expected).unwrap(),
        "the edited run differs from compare on its scenario.toml"
    );
}

#[test]
fn a_robot_joining_after_an_edit_fetches_the_updates_it_missed() {
    let dir = tmp("edits-join");
    let scenario = paper(&dir, 5.0, "min_energy");
    let mut procs = Procs::default();
    let world = start_world(
        &mut procs,
        &dir,
        &scenario,
        &["--pace", "2", "--expect", "5", "--edits-from-network"],
    );
    for id in 0..5 {
        start_robot(&mut procs, &dir, &scenario, &world, id, &[]);
    }
    world.wait_for_tick(10);
    let mut added = Density::paper().bumps;
    added.push(bump(1.15, 0.65, 0.1));
    with_session(&world, async |s, keys| {
        s.put(keys.edit(), edit(0, &added)).await.unwrap();
    });
    world.wait_for_tick(40);
    start_robot(&mut procs, &dir, &scenario, &world, 5, &[]);
    wait_world(&mut procs, Duration::from_secs(120));
    let rec = coverage_record::read(&world.out.join("run.mcap")).unwrap();
    let last = rec.frames.last().unwrap();
    let late = last
        .robots
        .iter()
        .find(|r| r.id == 5)
        .expect("robot 5 joined");
    assert_eq!(late.density_version, 1, "the late robot computes with v1");
    assert!(last.robots.iter().all(|r| r.density_version == 1));
}

#[test]
fn replay_names_a_bad_recording_and_a_bad_flag() {
    let dir = tmp("replay-bad");
    let swarm = || std::process::Command::new(env!("CARGO_BIN_EXE_swarm"));
    let missing = dir.join("missing.mcap");
    let o = swarm().arg("replay").arg(&missing).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains(&missing.display().to_string()));
    let junk = dir.join("junk.mcap");
    std::fs::write(&junk, b"not a recording").unwrap();
    let o = swarm()
        .args(["replay", "--no-view"])
        .arg(&junk)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("junk.mcap"));
    let o = swarm()
        .args(["replay", "--speed=0"])
        .arg(&junk)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--speed"));
}

#[test]
fn in_real_time_every_robot_takes_an_edit_before_it_starts() {
    let dir = tmp("edits-realtime");
    let scenario = paper(&dir, 4.0, "min_energy");
    let mut procs = Procs::default();
    let world = start_swarm(
        &mut procs,
        &dir,
        &scenario,
        &["--clock", "realtime", "--edits-from-network"],
        6,
    );
    world.wait_for_tick(15);
    let mut added = Density::paper().bumps;
    added.push(bump(1.15, 0.65, 0.1));
    with_session(&world, async |s, keys| {
        s.put(keys.edit(), edit(0, &added)).await.unwrap();
    });
    wait_world(&mut procs, Duration::from_secs(120));
    let rec = coverage_record::read(&world.out.join("run.mcap")).unwrap();
    let start = rec.density.updates[0].start;
    // A robot's command answers the pose of its tick, and a late robot's
    // last command is shown for up to 3 ticks (`--hold-ticks`): from six
    // ticks after the start on, every command shown used version 1.
    let dt = 0.033;
    let after: Vec<_> = rec
        .frames
        .iter()
        .filter(|f| f.time > start + 6.0 * dt)
        .collect();
    assert!(
        after.len() > 30,
        "only {} frames after the edit",
        after.len()
    );
    for f in after {
        for r in &f.robots {
            assert_eq!(r.density_version, 1, "robot {} at t = {}", r.id, f.time);
        }
    }
    for id in 0..6 {
        let log = std::fs::read_to_string(dir.join(format!("robot-{id}.log"))).unwrap();
        assert!(!log.contains("gave up"), "robot {id}: {log}");
    }
}
