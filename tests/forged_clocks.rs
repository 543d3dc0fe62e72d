//! Forged clocks, and forged poses ahead, each keep lockstep at its pace:
//! right after each of the world's clocks, an independent Zenoh client
//! puts clocks of that tick and the next announcing 200 robots in each
//! cell (and recounts raising the counts); in another run, once a second,
//! robot 3's poses of every tick from two to 60 ticks ahead. The same run
//! without them, first, is the measure: the attacked rate stays at least
//! 2/3 of it (before the robots kept the counts of their own tick, such
//! clocks took lockstep from 30 to 3.6 ticks/s); a real-time swarm under
//! the same forgeries keeps 2/3 of its share of ticks on time. Its own test
//! binary: the rates are measured with no other test beside it.

mod common;

use std::time::{Duration, Instant};

use common::*;
use coverage_scenario::Scenario;
use coverage_wire::{decode, encode, ClockMsg, Message, NeighbourGrid, Phase, PoseMsg};

/// The robot whose poses are forged.
const VICTIM: u32 = 3;
/// Robots a forged clock announces in every cell.
const FLOOD: u16 = 200;

fn load(path: &std::path::Path) -> Scenario {
    let text = std::fs::read_to_string(path).unwrap();
    Scenario::from_toml(&text, "scenario.toml").unwrap()
}

fn rate_of(world: &World) -> f64 {
    let metrics = json(&world.out.join("metrics.json"));
    assert_eq!(robots_final(&metrics, "min_energy"), 6, "{metrics}");
    metrics["laws"]["min_energy"]["ticks_per_second"]
        .as_f64()
        .unwrap()
}

/// Forged clocks of `tick` and the next, with real members and 200 robots
/// in every cell, as a clock and as a recount.
fn clocks(scenario: &Scenario, keys: &coverage_wire::Keys, tick: u64) -> Vec<(String, Vec<u8>)> {
    let grid = NeighbourGrid::for_arena(scenario.arena.x, scenario.arena.y, scenario.robot_count());
    let members = 0..scenario.robot_count() as u32;
    let mut out = Vec::new();
    for k in [tick, tick + 1] {
        for phase in [Phase::Poses, Phase::Recount] {
            let c = ClockMsg::new(k, k as f64 * scenario.time.dt, 0, phase, true)
                .with_members(members.clone())
                .with_occupancy(vec![FLOOD; grid.len()]);
            out.push((keys.clock(), encode(&Message::Clock(c))));
        }
    }
    out
}

/// Robot 3's poses where it started, of every tick from two past `tick`
/// to a pose jump (2 s) past it: inside the window a pose is judged by,
/// and beyond the next tick (whose forged pose still costs a robot that
/// tick: PROTOCOL.md's threat model).
fn poses(scenario: &Scenario, keys: &coverage_wire::Keys, tick: u64) -> Vec<(String, Vec<u8>)> {
    let p = scenario.robots.initial[VICTIM as usize];
    let jump = (2.0 / scenario.time.dt).ceil() as u64;
    (tick + 2..=(tick + jump).min(scenario.steps() as u64))
        .map(|k| {
            let m = PoseMsg::new(k, k as f64 * scenario.time.dt, p, 0);
            (keys.pose(VICTIM), encode(&Message::Pose(m)))
        })
        .collect()
}

/// What the attacker forges.
#[derive(Clone, Copy, PartialEq)]
enum Lie {
    /// Nothing: the measure.
    None,
    /// Clocks of the tick under way and the next.
    Clocks,
    /// Robot 3's poses ahead, once a second.
    Poses,
}

/// For 3 s, right after each of the world's clocks: forged clocks of its
/// tick and the next, or (once a second) robot 3's poses ahead of it. Both
/// at once are the whole world's stream forged, which only authentication
/// stops (PROTOCOL.md's threat model).
async fn attack(
    s: coverage_zenoh::zenoh::Session,
    keys: coverage_wire::Keys,
    scenario: &Scenario,
    lie: Lie,
) {
    let sub = s.declare_subscriber(keys.clock()).await.unwrap();
    let end = Instant::now() + Duration::from_secs(3);
    let mut last_poses = Instant::now() - Duration::from_secs(1);
    while Instant::now() < end {
        let Ok(Ok(sample)) =
            tokio::time::timeout(Duration::from_millis(200), sub.recv_async()).await
        else {
            continue;
        };
        let Ok(Message::Clock(c)) = decode(&sample.payload().to_bytes()) else {
            continue;
        };
        if c.phase != Phase::Poses || c.occupancy.contains(&FLOOD) {
            continue; // not the world's, or not a tick's first clock
        }
        if lie == Lie::Clocks {
            for (key, bytes) in clocks(scenario, &keys, c.tick) {
                s.put(key, bytes).await.unwrap();
            }
        }
        if lie == Lie::Poses && last_poses.elapsed() >= Duration::from_secs(1) {
            last_poses = Instant::now();
            for (key, bytes) in poses(scenario, &keys, c.tick) {
                s.put(key, bytes).await.unwrap();
            }
        }
    }
}

/// A lockstep run's rate (ticks/s), or with `realtime` a real-time run's
/// on-time share, under `lie`.
fn run(lie: Lie, realtime: bool) -> f64 {
    let name = match lie {
        Lie::None => "clocks-clean",
        Lie::Clocks => "clocks-forged",
        Lie::Poses => "poses-forged",
    };
    let dir = tmp(&format!(
        "{name}{}",
        if realtime { "-realtime" } else { "" }
    ));
    let path = paper(&dir, 4.0, "min_energy");
    let scenario = load(&path);
    let mut procs = Procs::default();
    let flags: &[&str] = if realtime {
        &["--clock", "realtime"]
    } else {
        &["--pace", "1"]
    };
    let world = start_swarm(&mut procs, &dir, &path, flags, 6);
    world.wait_for_tick(3);
    if lie != Lie::None {
        with_session(&world, async |s, keys| {
            attack(s, keys, &scenario, lie).await
        });
    }
    wait_world(&mut procs, Duration::from_secs(120));
    if realtime {
        let metrics = json(&world.out.join("metrics.json"));
        assert_eq!(robots_final(&metrics, "min_energy"), 6, "{metrics}");
        return metrics["laws"]["min_energy"]["on_time_share"]
            .as_f64()
            .unwrap();
    }
    if lie == Lie::Clocks {
        let network = json(&world.out.join("network.json"));
        let conflicts: u64 = network["robots"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r["rejections"]["conflicting_clock"].as_u64().unwrap_or(0))
            .sum();
        assert!(conflicts > 0, "no forged clock was refused: {network}");
    }
    rate_of(&world)
}

/// Lockstep keeps 2/3 of its rate; then a real-time swarm under the same
/// forgeries (the attacker's clocks are lockstep's, counts and all) keeps
/// 2/3 of its share of ticks on time. One after the other, so that nothing
/// runs beside a measure.
#[test]
fn forged_clocks_and_poses_ahead_cost_neither_clock_a_third_of_its_pace() {
    let clean = run(Lie::None, false);
    for lie in [Lie::Clocks, Lie::Poses] {
        let forged = run(lie, false);
        let name = if lie == Lie::Clocks {
            "clocks"
        } else {
            "poses"
        };
        eprintln!("rates: clean {clean:.2}, forged {name} {forged:.2} ticks/s");
        assert!(
            forged >= clean * 2.0 / 3.0,
            "{forged:.1} ticks/s under forged {name} against {clean:.1} clean"
        );
    }
    let clean = run(Lie::None, true);
    for lie in [Lie::Clocks, Lie::Poses] {
        let forged = run(lie, true);
        eprintln!("real time: on time {clean:.3} clean, {forged:.3} forged");
        assert!(
            forged >= clean * 2.0 / 3.0,
            "on-time share {forged:.3} under forgeries against {clean:.3} clean"
        );
    }
}
