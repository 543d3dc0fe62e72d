//! Plausible lies change nothing a lockstep swarm computes: a density
//! update of the next version the world never made, an operator's edit on
//! the network's key without the world's leave, and a robot's position at
//! (1e300, −1e300) on every tick of the run, put from outside by an
//! independent Zenoh client, leave the run's poses equal to `swarm
//! compare`'s byte for byte, and each is refused and counted by kind.

mod common;

use std::time::Duration;

use common::*;
use coverage_density::{Bump, Density, DensityUpdate, Weight};
use coverage_scenario::Scenario;
use coverage_wire::{encode, DensityMsg, EditMsg, Message, NeighbourGrid, PositionMsg};

/// A radius that reaches every cell of the paper's arena.
const EVERYWHERE: f64 = 100.0;
/// The robot whose position is forged.
const VICTIM: u32 = 3;

fn load(path: &std::path::Path) -> Scenario {
    let text = std::fs::read_to_string(path).unwrap();
    Scenario::from_toml(&text, "scenario.toml").unwrap()
}

fn bump() -> Bump {
    Bump {
        center: [1.2, 0.6],
        width: 0.15,
        weight: Weight::constant(40.0),
        orbit: None,
    }
}

fn lies(scenario: &Scenario, keys: &coverage_wire::Keys) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    // The next version of the density, with a bump the world does not have.
    let mut bumps = Density::paper().bumps;
    bumps.push(bump());
    let forged = DensityMsg::from(&DensityUpdate {
        version: 1,
        start: 0.1,
        duration: 0.1,
        bumps,
    });
    out.push((keys.density(), encode(&Message::Density(forged))));
    // An operator's edit, without the world's leave.
    let edit = EditMsg::new(0, 0.2, &[bump()]);
    out.push((keys.edit(), encode(&Message::Edit(edit))));
    // The victim's position far off, on every tick and in every cell.
    let grid = NeighbourGrid::for_arena(scenario.arena.x, scenario.arena.y, scenario.robot_count());
    let p = scenario.robots.initial[VICTIM as usize];
    for cell in grid.cells_within([p[0], p[1]], EVERYWHERE) {
        for tick in 0..=scenario.steps() as u64 {
            let m = Message::Position(PositionMsg::new(VICTIM, tick, [1e300, -1e300]));
            out.push((keys.neighbourhood(cell, VICTIM), encode(&m)));
        }
    }
    out
}

#[test]
fn plausible_lies_leave_a_lockstep_run_equal_to_compare_and_are_counted() {
    let dir = tmp("plausible-lies");
    let path = paper(&dir, 3.0, "min_energy");
    let scenario = load(&path);
    let mut procs = Procs::default();
    let world = start_swarm(&mut procs, &dir, &path, &["--pace", "1"], 6);
    world.wait_for_tick(5);
    with_session(&world, async |s, keys| {
        for _ in 0..10 {
            for (key, bytes) in lies(&scenario, &keys) {
                s.put(key, bytes).await.unwrap();
            }
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    });
    wait_world(&mut procs, Duration::from_secs(120));
    let network = json(&world.out.join("network.json"));
    let refused = |r: &serde_json::Value, why: &str| r[why].as_u64().unwrap_or(0);
    assert!(
        refused(&network["world_rejections"], "edit_without_authority") >= 1,
        "the world took or missed the edit: {network}"
    );
    let robots = network["robots"].as_array().unwrap();
    let density: u64 = robots
        .iter()
        .map(|r| refused(&r["rejections"], "unconfirmed_density"))
        .sum();
    let wild: u64 = robots
        .iter()
        .map(|r| refused(&r["rejections"], "implausible_position"))
        .sum();
    assert!(density >= 6, "{density} forged updates refused: {network}");
    assert!(wild > 0, "no wild position refused: {network}");
    let metrics = json(&world.out.join("metrics.json"));
    assert_eq!(robots_final(&metrics, "min_energy"), 6, "{metrics}");
    let ours = std::fs::read_to_string(world.out.join("poses.csv")).unwrap();
    let theirs = std::fs::read_to_string(compare_poses(&dir, &path, "min_energy")).unwrap();
    assert!(ours == theirs, "poses.csv differs from swarm compare's");
}
