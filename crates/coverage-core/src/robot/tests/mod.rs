//! The robot's rules, one test each, without processes or sockets.

mod start;
mod timing;
mod untrusted;
mod world;

use std::time::Duration;

use coverage_density::{Bump, DensityUpdate, Weight};
use coverage_wire::{
    CellKey, ClaimMsg, ClockMsg, DensityMsg, Message, Pattern, Phase, PoseMsg, PositionMsg, Topic,
};

use super::*;
use crate::testing::*;
use crate::{Input, Net, Rejection, Time};

const X: [f64; 3] = [0.5, 1.5, 2.5];

/// The tuning every test robot runs with: the defaults.
fn tuning() -> Tuning {
    Tuning::default()
}

fn cell_of(id: u32) -> CellKey {
    grid(&scenario(1.0, "lloyd")).cell_of([X[id as usize], 0.5])
}

/// Robot `id`, started and announced (nobody held its id).
fn running(s: &coverage_scenario::Scenario, id: u32) -> RobotNode {
    running_with(robot_config(s, id))
}

/// The robot of `config` (with an id), started and announced.
fn running_with(config: RobotConfig) -> RobotNode {
    let id = config.id.expect("an id");
    let mut r = RobotNode::new(config);
    let out = r.handle_vec(at(0), Input::Start);
    let query = nets(&out)
        .into_iter()
        .find_map(|n| match n {
            Net::QueryToken { query, .. } => Some(*query),
            _ => None,
        })
        .expect("the robot checks its id");
    let out = r.handle_vec(at(0), Input::QueryDone { query });
    let n = nets(&out);
    assert!(puts(&n)
        .iter()
        .any(|(t, m)| *t == Topic::Hello(id) && matches!(m, Message::Hello(_))));
    assert!(n.contains(&&Net::DeclareToken(Topic::Alive(id))));
    r
}

/// Robot 1 of the three-robot Lloyd scenario, running, publishing its
/// position every `every` ticks in real time.
fn robot_every(every: u64) -> RobotNode {
    running_with(RobotConfig {
        position_every: every,
        ..robot_config(&scenario(1.0, "lloyd"), 1)
    })
}

/// Robot 1 of the three-robot Lloyd scenario, running, with the lockstep
/// counts of tick 0 (one robot in each cell).
fn lockstep_robot() -> RobotNode {
    let mut r = running(&scenario(1.0, "lloyd"), 1);
    msg(&mut r, 0, Topic::Clock, &clock(0, true, vec![1, 1, 1]));
    r
}

/// Robot 1 of the three-robot Lloyd scenario in real time, with the clock
/// and its pose of tick `k` taken at 0 ms; and the pose's outputs.
fn realtime_robot(k: u64) -> (RobotNode, Vec<RobotOutput>) {
    let mut r = running(&scenario(1.0, "lloyd"), 1);
    msg(&mut r, 0, Topic::Clock, &clock(k, false, Vec::new()));
    let out = msg(&mut r, 0, Topic::Pose(1), &pose(k, 1, 0));
    (r, out)
}

fn msg(r: &mut RobotNode, ms: u64, topic: Topic, m: &Message) -> Vec<RobotOutput> {
    r.handle_vec(at(ms), Input::message(topic, m))
}

/// The clock of tick `tick`, naming the three robots of the scenario.
fn clock(tick: u64, lockstep: bool, counts: Vec<u16>) -> Message {
    let c = ClockMsg::new(tick, tick as f64 * 0.1, 0, Phase::Poses, lockstep).with_members(0..3);
    Message::Clock(if lockstep {
        c.with_occupancy(counts)
    } else {
        c
    })
}

fn pose(tick: u64, id: u32, version: u32) -> Message {
    Message::Pose(PoseMsg::new(
        tick,
        tick as f64 * 0.1,
        [X[id as usize], 0.5, 0.0],
        version,
    ))
}

fn position(id: u32, tick: u64) -> (Topic, Message) {
    (
        Topic::Neighbourhood(cell_of(id), id),
        Message::Position(PositionMsg::new(id, tick, [X[id as usize], 0.5])),
    )
}

fn hear(r: &mut RobotNode, ms: u64, id: u32, tick: u64) -> Vec<RobotOutput> {
    let (t, m) = position(id, tick);
    msg(r, ms, t, &m)
}

fn command(out: &[RobotOutput]) -> Option<coverage_wire::CommandMsg> {
    puts(&nets(out)).into_iter().find_map(|(t, m)| match m {
        Message::Command(c) if matches!(t, Topic::Command(_)) => Some(c.clone()),
        _ => None,
    })
}
