//! Helpers for the cores' unit tests: small scenarios and ways to look at
//! outputs.

use std::time::Duration;

use coverage_scenario::Scenario;
use coverage_wire::{CellKey, Message, NeighbourGrid, Pattern, Topic};

use crate::{Net, RobotConfig, RobotOutput, Time, WorldOutput};

/// Three robots in a row on a 3 m × 1 m arena, uniform density, Lloyd's
/// law, single integrator, `duration` seconds at dt = 0.1.
pub fn scenario(duration: f64, law: &str) -> Scenario {
    let text = format!(
        r#"
name = "unit"
[arena]
x = [0.0, 3.0]
y = [0.0, 1.0]
[time]
dt = 0.1
duration = {duration}
[robots]
initial = [[0.5, 0.5, 0.0], [1.5, 0.5, 0.0], [2.5, 0.5, 0.0]]
[dynamics]
model = "single_integrator"
[density]
base = 1.0
[law]
kind = "{law}"
"#
    );
    match Scenario::from_toml(&text, "unit.toml") {
        Ok(s) => s,
        Err(e) => panic!("the unit scenario does not load: {e}"),
    }
}

/// The grid every process derives from [`scenario`].
pub fn grid(s: &Scenario) -> NeighbourGrid {
    NeighbourGrid::for_arena(s.arena.x, s.arena.y, s.robot_count())
}

/// Robot `id` of [`scenario`] with a fixed id, publishing its position
/// every tick in real time (the rules of a position every K ticks have
/// tests of their own).
pub fn robot_config(s: &Scenario, id: u32) -> RobotConfig {
    RobotConfig {
        position_every: 1,
        ..RobotConfig::new(Some(id), s.clone())
    }
}

/// `ms` milliseconds after the origin.
pub fn at(ms: u64) -> Time {
    Time::ZERO + Duration::from_millis(ms)
}

/// The network actions among robot outputs.
pub fn nets(out: &[RobotOutput]) -> Vec<&Net> {
    out.iter()
        .filter_map(|o| match o {
            RobotOutput::Net(n) => Some(n),
            _ => None,
        })
        .collect()
}

/// The network actions among world outputs.
pub fn world_nets(out: &[WorldOutput]) -> Vec<&Net> {
    out.iter()
        .filter_map(|o| match o {
            WorldOutput::Net(n) => Some(n),
            _ => None,
        })
        .collect()
}

/// The messages put, with their topics.
pub fn puts<'a>(nets: &[&'a Net]) -> Vec<(Topic, &'a Message)> {
    nets.iter()
        .filter_map(|n| match n {
            Net::Put(t, m) => Some((*t, m)),
            _ => None,
        })
        .collect()
}

/// The cells subscribed to.
pub fn subscribed_cells(nets: &[&Net]) -> Vec<CellKey> {
    nets.iter()
        .filter_map(|n| match n {
            Net::Subscribe(Pattern::Cell(c)) => Some(*c),
            _ => None,
        })
        .collect()
}

/// The last wake-up asked for.
pub fn wake(out: &[RobotOutput]) -> Option<Time> {
    out.iter().rev().find_map(|o| match o {
        RobotOutput::WakeAt(t) => Some(*t),
        _ => None,
    })
}
