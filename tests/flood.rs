//! A flood of forged ids in one cell, put without credentials into a
//! running lockstep swarm. Its own test binary: it loads the machine, and
//! the tests of other binaries do not run beside it.

mod common;

use std::time::Duration;

use common::*;
use coverage_scenario::Scenario;
use coverage_wire::{encode, Message, NeighbourGrid, PositionMsg};

fn load(path: &std::path::Path) -> Scenario {
    let text = std::fs::read_to_string(path).unwrap();
    Scenario::from_toml(&text, "scenario.toml").unwrap()
}

/// Forged ids put in the cell of robot 0's start, each on its own key, at
/// the tick the world last reported: new senders to every robot that
/// watches the cell.
const FLOOD_IDS: u32 = 50_000;
/// The flood goes out in batches of this many ...
const FLOOD_BATCH: u32 = 1000;
/// ... one every this long (50 batches in 4 s).
const FLOOD_PERIOD: Duration = Duration::from_millis(80);

/// The run's lockstep rate in ticks per second of wall time, from
/// `metrics.json`, after checking that all six robots finished it.
fn rate_of(dir: &std::path::Path, world: &World) -> f64 {
    let metrics = json(&world.out.join("metrics.json"));
    assert_eq!(
        robots_final(&metrics, "min_energy"),
        6,
        "{metrics}\n{}",
        log_tails(dir)
    );
    metrics["laws"]["min_energy"]["ticks_per_second"]
        .as_f64()
        .unwrap()
}

/// The last lines of the world's and the robots' logs in `dir`, for a
/// failure's message: what a stall looked like from inside.
fn log_tails(dir: &std::path::Path) -> String {
    let mut out = String::new();
    let mut logs: Vec<_> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "log"))
        .collect();
    logs.sort();
    for log in logs {
        let text = std::fs::read_to_string(&log).unwrap_or_default();
        let lines: Vec<&str> = text.lines().collect();
        let tail = &lines[lines.len().saturating_sub(8)..];
        out.push_str(&format!("--- {}\n{}\n", log.display(), tail.join("\n")));
    }
    out
}

/// A flood of 50 000 distinct ids in one cell, at the tick under way, does
/// not stall a lockstep run paced at real time, nor change it: a robot
/// takes neighbours' messages only from the ids the world's clock names;
/// watchers declare only a few new senders' keys per tick, from their
/// loop, never from Zenoh's callbacks;
/// the swarm's own traffic travels at a priority above the flood's, and its
/// queries never wait on a full queue (a router that waited stalled the
/// run for 25 s and closed every robot's session). The same run without
/// the flood, first, is the measure: the bound is half its rate, which a
/// stall of seconds breaks. BENCHMARKS.md, "A flood of forged ids", has
/// the ratio in release builds.
#[test]
fn a_flood_of_ids_in_one_cell_leaves_lockstep_at_its_pace() {
    let calm = {
        let dir = tmp("flood-reference");
        let path = paper(&dir, 8.0, "min_energy");
        let mut procs = Procs::default();
        let world = start_swarm(&mut procs, &dir, &path, &["--pace", "1"], 6);
        wait_world(&mut procs, Duration::from_secs(180));
        rate_of(&dir, &world)
    };
    let dir = tmp("flood-lockstep");
    let path = paper(&dir, 8.0, "min_energy");
    let scenario = load(&path);
    let mut procs = Procs::default();
    let world = start_swarm(&mut procs, &dir, &path, &["--pace", "1"], 6);
    world.wait_for_tick(10);
    let grid = NeighbourGrid::for_arena(scenario.arena.x, scenario.arena.y, scenario.robot_count());
    let p = scenario.robots.initial[0];
    let cell = grid.cell_of([p[0], p[1]]);
    let mut tick = 10;
    with_session(&world, async |s, keys| {
        for k in 0..FLOOD_IDS {
            if k % FLOOD_BATCH == 0 {
                // 12 500 a second: the swarm's two cores are shared with
                // the flood's own cost in the router and the robots (every
                // sample is delivered, decoded and refused).
                tokio::time::sleep(FLOOD_PERIOD).await;
                while let Ok(t) = world.progress.try_recv() {
                    tick = t;
                }
            }
            let id = 1000 + k;
            // Spread over the cell, inside the arena.
            let f = f64::from(k % 97) / 97.0 - 0.5;
            let m = Message::Position(PositionMsg::new(id, tick, [p[0] + 0.05 * f, p[1]]));
            s.put(keys.neighbourhood(cell, id), encode(&m))
                .await
                .unwrap();
        }
    });
    wait_world(&mut procs, Duration::from_secs(180));
    let rate = rate_of(&dir, &world);
    let pace = 1.0 / scenario.time.dt;
    eprintln!(
        "flood of {FLOOD_IDS} ids: {rate:.1} ticks/s, {:.2} of the same run without it \
         ({calm:.1} ticks/s; pace {pace:.1})",
        rate / calm
    );
    let metrics = json(&world.out.join("metrics.json"));
    assert!(
        rate >= 0.5 * calm,
        "{rate:.1} ticks/s under the flood, {calm:.1} without: {}\n{}",
        metrics["laws"]["min_energy"],
        log_tails(&dir)
    );
    // No forged id was ever taken: the lockstep run is the in-process one,
    // byte for byte.
    let expected = compare_poses(&dir, &path, "min_energy");
    assert!(
        std::fs::read(world.out.join("poses.csv")).unwrap() == std::fs::read(expected).unwrap(),
        "the flooded run's poses differ from swarm compare's"
    );
    // The watchers refused the flood: how much of it reaches them while
    // the run lasts varies with the build and the load (from about 24 000
    // in a debug build to 30 000 in a release one), so the bound is a
    // quarter of it, which a robot that took the flood breaks.
    let network = json(&world.out.join("network.json"));
    let refused = network["robots"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|r| r["rejected_payloads"].as_u64())
        .max()
        .unwrap_or(0);
    assert!(
        refused >= u64::from(FLOOD_IDS) / 4,
        "the most any robot refused was {refused} of {FLOOD_IDS}: {network}"
    );
}
