//! One forged packet must not stall, stop or change a swarm: messages put
//! without credentials (the far-future and far-past ticks, the early
//! `Finished` clock and the future command that once wedged or stopped a
//! run) into a running lockstep swarm leave its poses equal to `swarm
//! compare`'s byte for byte, and into a real-time one leave every tick on
//! time.

mod common;

use std::time::Duration;

use common::*;
use coverage_scenario::Scenario;
use coverage_wire::{
    encode, ClockMsg, CommandMsg, Message, NeighbourGrid, Phase, PoseMsg, PositionMsg,
};

/// A radius that reaches every cell of the paper's arena.
const EVERYWHERE: f64 = 100.0;

fn load(path: &std::path::Path) -> Scenario {
    let text = std::fs::read_to_string(path).unwrap();
    Scenario::from_toml(&text, "scenario.toml").unwrap()
}

/// Every forgery the issue lists, as (key, payload).
fn forgeries(scenario: &Scenario, keys: &coverage_wire::Keys) -> Vec<(String, Vec<u8>)> {
    let steps = scenario.steps() as u64;
    let grid = NeighbourGrid::for_arena(scenario.arena.x, scenario.arena.y, scenario.robot_count());
    let mut out = Vec::new();
    for id in 0..scenario.robot_count() as u32 {
        let p = scenario.robots.initial[id as usize];
        out.push((
            keys.pose(id),
            encode(&Message::Pose(PoseMsg::new(u64::MAX, 1e9, p, 0))),
        ));
        let command = CommandMsg::velocity(id, u64::MAX, [0.2, 0.0]);
        out.push((keys.command(id), encode(&Message::Command(command))));
        // The robot's key in every cell: wherever it stands now, its
        // watchers hear these.
        for cell in grid.cells_within([p[0], p[1]], EVERYWHERE) {
            for tick in [u64::MAX, u64::MAX - 3, 0] {
                let m = Message::Position(PositionMsg::new(id, tick, [p[0], p[1]]));
                out.push((keys.neighbourhood(cell, id), encode(&m)));
            }
        }
    }
    let lockstep = true;
    out.push((
        keys.clock(),
        encode(&Message::Clock(
            ClockMsg::new(u64::MAX, 1e9, 0, Phase::Poses, lockstep)
                .with_occupancy(vec![0; grid.len()]),
        )),
    ));
    out.push((
        keys.clock(),
        encode(&Message::Clock(ClockMsg::new(
            steps,
            steps as f64 * scenario.time.dt,
            0,
            Phase::Finished,
            lockstep,
        ))),
    ));
    out
}

fn forge(world: &World, scenario: &Scenario, rounds: usize) {
    with_session(world, async |s, keys| {
        for _ in 0..rounds {
            for (key, bytes) in forgeries(scenario, &keys) {
                s.put(key, bytes).await.unwrap();
            }
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    });
}

#[test]
fn forged_ticks_and_an_early_finish_leave_a_lockstep_run_equal_to_compare() {
    let dir = tmp("forged-lockstep");
    let path = paper(&dir, 3.0, "min_energy");
    let scenario = load(&path);
    let mut procs = Procs::default();
    let world = start_swarm(&mut procs, &dir, &path, &["--pace", "1"], 6);
    world.wait_for_tick(10);
    forge(&world, &scenario, 5);
    wait_world(&mut procs, Duration::from_secs(120));
    let metrics = json(&world.out.join("metrics.json"));
    assert_eq!(
        robots_final(&metrics, "min_energy"),
        6,
        "a robot stopped: {metrics}"
    );
    let network = json(&world.out.join("network.json"));
    let rejected = &network["world_rejections"];
    assert!(
        rejected["future_tick"].as_u64().unwrap_or(0) >= 6,
        "the world refused no forged command: {network}"
    );
    // Each robot says what it refused, by reason: the forged positions
    // and poses of far-future ticks reached every one of them.
    for r in network["robots"].as_array().unwrap() {
        let why = &r["rejections"];
        assert!(
            why["future_tick"].as_u64().unwrap_or(0) > 0,
            "a robot refused no future tick: {r}"
        );
        let by_reason: u64 = why
            .as_object()
            .unwrap()
            .values()
            .filter_map(|v| v.as_u64())
            .sum();
        assert!(by_reason <= r["rejected_payloads"].as_u64().unwrap(), "{r}");
    }
    let ours = std::fs::read_to_string(world.out.join("poses.csv")).unwrap();
    let theirs = std::fs::read_to_string(compare_poses(&dir, &path, "min_energy")).unwrap();
    assert!(ours == theirs, "poses.csv differs from swarm compare's");
    // Every robot refused the forgeries addressed to it and went on.
    for id in 0..6 {
        let log = std::fs::read_to_string(dir.join(format!("robot-{id}.log"))).unwrap();
        assert!(!log.contains("panicked"), "robot {id}: {log}");
    }
}

#[test]
fn forged_ticks_leave_a_real_time_run_on_time() {
    let dir = tmp("forged-realtime");
    let path = paper(&dir, 4.0, "min_energy");
    let scenario = load(&path);
    let mut procs = Procs::default();
    let world = start_swarm(&mut procs, &dir, &path, &["--clock", "realtime"], 6);
    world.wait_for_tick(15);
    forge(&world, &scenario, 5);
    wait_world(&mut procs, Duration::from_secs(120));
    let metrics = json(&world.out.join("metrics.json"));
    assert_eq!(robots_final(&metrics, "min_energy"), 6, "{metrics}");
    let law = &metrics["laws"]["min_energy"];
    // The machine is shared, and this file's other test runs beside this
    // one: some ticks may be late for reasons of their own (9 of 121 in a
    // CI run of 2026-12-20, ticks 19-33 and 92); the forgeries once cost
    // every tick after them, which is most of the run.
    let late = law["late_ticks"].as_u64().unwrap_or(u64::MAX);
    let steps = scenario.steps() as u64;
    assert!(late * 4 <= steps, "{late} of {steps} ticks late: {law}");
    // The late ticks are named, ascending, as many as were late (up to 32).
    let named: Vec<u64> = law["late_ticks_first"]
        .as_array()
        .expect("a real-time run lists its late ticks")
        .iter()
        .map(|k| k.as_u64().unwrap())
        .collect();
    assert_eq!(named.len() as u64, late.min(32), "{law}");
    assert!(named.windows(2).all(|w| w[0] < w[1]), "{law}");
}
