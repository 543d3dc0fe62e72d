//! The robot's rules, one test each, without processes or sockets.

use std::time::Duration;

use coverage_density::{Bump, DensityUpdate, Weight};
use coverage_wire::{
    CellKey, ClaimMsg, ClockMsg, DensityMsg, Message, Pattern, Phase, PoseMsg, PositionMsg, Topic,
};

use super::tuning::{
    COMPLETE_TIMEOUT, GROW, GROW_AFTER, HELLO_PERIOD, RECHECK, SHRINK_TO, START_RADIUS,
    WORLD_TIMEOUT,
};
use super::*;
use crate::testing::*;
use crate::{Input, Net, Rejection, Time};

const X: [f64; 3] = [0.5, 1.5, 2.5];

fn cell_of(id: u32) -> CellKey {
    grid(&scenario(1.0, "lloyd")).cell_of([X[id as usize], 0.5])
}

/// Robot `id`, started and announced (nobody held its id).
fn running(s: &coverage_scenario::Scenario, id: u32) -> RobotNode {
    let mut r = RobotNode::new(robot_config(s, id));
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

fn msg(r: &mut RobotNode, ms: u64, topic: Topic, m: &Message) -> Vec<RobotOutput> {
    r.handle_vec(at(ms), Input::Message { topic, message: m })
}

fn clock(tick: u64, lockstep: bool, counts: Vec<u16>) -> Message {
    let c = ClockMsg::new(tick, tick as f64 * 0.1, 0, Phase::Poses, lockstep);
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

#[test]
fn a_starting_robot_listens_watches_around_its_pose_and_checks_its_id_before_saying_hello() {
    let s = scenario(1.0, "lloyd");
    let mut r = RobotNode::new(robot_config(&s, 1));
    let out = r.handle_vec(at(0), Input::Start);
    let n = nets(&out);
    for p in [
        Pattern::Exact(Topic::Clock),
        Pattern::Exact(Topic::Density),
        Pattern::Exact(Topic::Pose(1)),
    ] {
        assert!(n.contains(&&Net::Subscribe(p)), "{p:?} missing: {n:?}");
    }
    assert!(n.contains(&&Net::Serve(Topic::Neighbourhood(cell_of(1), 1))));
    // Two mean spacings (1 m here) reach every cell of this 3 × 1 grid.
    assert_eq!(subscribed_cells(&n).len(), 3);
    assert_eq!(r.watch_radius(), Some(START_RADIUS));
    // Nothing is announced before the check.
    assert!(puts(&n).is_empty());
    assert!(!n.iter().any(|n| matches!(n, Net::DeclareToken(_))));
}

#[test]
fn a_robot_whose_id_is_held_by_another_refuses_to_start() {
    let s = scenario(1.0, "lloyd");
    let mut r = RobotNode::new(robot_config(&s, 2));
    let out = r.handle_vec(at(0), Input::Start);
    let query = nets(&out)
        .into_iter()
        .find_map(|n| match n {
            Net::QueryToken { query, topic, .. } if *topic == Topic::Alive(2) => Some(*query),
            _ => None,
        })
        .unwrap();
    let out = r.handle_vec(at(3), Input::TokenFound { query });
    assert!(out.contains(&RobotOutput::Finished(Err(RobotError::DuplicateId(2)))));
    assert!(r.is_finished());
    assert!(RobotError::DuplicateId(2).is_bad_input());
}

#[test]
fn hello_repeats_until_the_first_pose() {
    let s = scenario(1.0, "lloyd");
    let mut r = running(&s, 0);
    let mut t = 0;
    for _ in 0..3 {
        t += HELLO_PERIOD.as_millis() as u64;
        let out = r.handle_vec(at(t), Input::Wake);
        assert!(puts(&nets(&out))
            .iter()
            .any(|(topic, _)| *topic == Topic::Hello(0)));
    }
    msg(&mut r, t + 1, Topic::Pose(0), &pose(0, 0, 0));
    let out = r.handle_vec(at(t + 1 + HELLO_PERIOD.as_millis() as u64), Input::Wake);
    assert!(!puts(&nets(&out))
        .iter()
        .any(|(topic, _)| *topic == Topic::Hello(0)));
}

#[test]
fn a_robot_started_with_id_auto_claims_one_and_retries_until_a_world_answers() {
    let s = scenario(1.0, "lloyd");
    let mut r = RobotNode::new(RobotConfig {
        id: None,
        ..robot_config(&s, 0)
    });
    let claim = |out: &[RobotOutput]| {
        nets(out).into_iter().find_map(|n| match n {
            Net::Query {
                query,
                target: Pattern::Exact(Topic::Claim),
                ..
            } => Some(*query),
            _ => None,
        })
    };
    let q = claim(&r.handle_vec(at(0), Input::Start)).expect("it claims");
    // Nobody answered: it asks again after a pause.
    let out = r.handle_vec(at(1000), Input::QueryDone { query: q });
    assert!(claim(&out).is_none());
    let retry = wake(&out).unwrap();
    let q = claim(&r.handle_vec(retry, Input::Wake)).expect("it claims again");
    let granted = Message::Claim(ClaimMsg::new(4));
    let out = r.handle_vec(
        retry,
        Input::Reply {
            query: q,
            message: &granted,
        },
    );
    assert!(out.contains(&RobotOutput::Notice(RobotNotice::Granted(4))));
    assert!(nets(&out).contains(&&Net::Subscribe(Pattern::Exact(Topic::Pose(4)))));
    assert_eq!(r.id(), Some(4));
}

#[test]
fn a_claim_nobody_answers_gives_up_after_the_claim_timeout() {
    let s = scenario(1.0, "lloyd");
    let mut r = RobotNode::new(RobotConfig {
        id: None,
        ..robot_config(&s, 0)
    });
    let mut out = r.handle_vec(at(0), Input::Start);
    let mut t = at(0);
    let mut next = None;
    for _ in 0..1000 {
        if r.is_finished() {
            break;
        }
        // A wake-up is said once, and stands until replaced.
        next = wake(&out).or(next);
        let q = nets(&out).into_iter().find_map(|n| match n {
            Net::Query { query, .. } => Some(*query),
            _ => None,
        });
        out = match q {
            Some(query) => {
                t = t + Duration::from_secs(1);
                r.handle_vec(t, Input::QueryDone { query })
            }
            None => {
                t = next.take().expect("a wake-up");
                r.handle_vec(t, Input::Wake)
            }
        };
    }
    assert!(out
        .iter()
        .any(|o| matches!(o, RobotOutput::Finished(Err(RobotError::NoWorld { .. })))));
    assert!(t.since(at(0)) >= tuning::CLAIM_TIMEOUT);
}

#[test]
fn lockstep_waits_for_every_robot_the_counts_announce_then_commands() {
    let s = scenario(1.0, "lloyd");
    let mut r = running(&s, 1);
    msg(&mut r, 1, Topic::Clock, &clock(0, true, vec![1, 1, 1]));
    let out = msg(&mut r, 2, Topic::Pose(1), &pose(0, 1, 0));
    let p = puts(&nets(&out));
    assert!(p
        .iter()
        .any(|(t, m)| *t == Topic::Neighbourhood(cell_of(1), 1)
            && matches!(m, Message::Position(m) if m.tick == 0)));
    assert!(command(&out).is_none(), "it must wait for robots 0 and 2");
    assert!(
        command(&hear(&mut r, 3, 0, 0)).is_none(),
        "robot 2 is missing"
    );
    let c = command(&hear(&mut r, 4, 2, 0)).expect("everyone heard: the command");
    assert_eq!((c.id, c.tick, c.status), (1, 0, 0));
    assert!(c.certified);
    assert_eq!(c.neighbors, vec![0, 2]);
    assert!((c.cell_area - 1.0).abs() < 1e-12);
    assert_eq!(c.stats.positions_this_tick, 2);
    assert_eq!(c.stats.from_delaunay_this_tick, 2);
}

#[test]
fn lockstep_counts_may_come_after_the_pose_and_the_positions() {
    let s = scenario(1.0, "lloyd");
    let mut r = running(&s, 1);
    msg(&mut r, 1, Topic::Pose(1), &pose(0, 1, 0));
    hear(&mut r, 2, 0, 0);
    assert!(command(&hear(&mut r, 3, 2, 0)).is_none(), "no counts yet");
    let out = msg(&mut r, 4, Topic::Clock, &clock(0, true, vec![1, 1, 1]));
    assert!(command(&out).is_some());
}

#[test]
fn lockstep_queries_cells_still_short_and_goes_on_uncertified_after_the_timeout() {
    let s = scenario(1.0, "lloyd");
    let mut r = running(&s, 1);
    msg(&mut r, 0, Topic::Clock, &clock(0, true, vec![1, 1, 1]));
    let mut out = msg(&mut r, 0, Topic::Pose(1), &pose(0, 1, 0));
    hear(&mut r, 0, 0, 0);
    assert_eq!(wake(&out), Some(Time::ZERO + RECHECK));
    let mut queried = Vec::new();
    let mut t = Time::ZERO;
    let mut c = None;
    let mut next = None;
    for _ in 0..1000 {
        next = wake(&out).or(next);
        let q: Vec<_> = nets(&out)
            .into_iter()
            .filter_map(|n| match n {
                Net::Query {
                    query,
                    target: Pattern::Cell(cell),
                    ..
                } => Some((*query, *cell)),
                _ => None,
            })
            .collect();
        out = if let Some((query, cell)) = q.first() {
            queried.push(*cell);
            r.handle_vec(t, Input::QueryDone { query: *query })
        } else {
            t = match next.take() {
                Some(w) => w,
                None => break,
            };
            r.handle_vec(t, Input::Wake)
        };
        if let Some(cmd) = command(&out) {
            c = Some(cmd);
            assert!(out.iter().any(|o| matches!(
                o,
                RobotOutput::Notice(RobotNotice::StillMissing {
                    tick: 0,
                    cells: 1,
                    ..
                })
            )));
            break;
        }
    }
    let c = c.expect("it went on");
    assert!(!c.certified, "robot 2 was never heard");
    assert!(t.since(Time::ZERO) >= COMPLETE_TIMEOUT);
    assert!(queried.iter().all(|q| *q == cell_of(2)), "{queried:?}");
    assert!(!queried.is_empty());
}

#[test]
fn a_fetched_position_completes_the_tick() {
    let s = scenario(1.0, "lloyd");
    let mut r = running(&s, 1);
    msg(&mut r, 0, Topic::Clock, &clock(0, true, vec![1, 1, 1]));
    msg(&mut r, 0, Topic::Pose(1), &pose(0, 1, 0));
    hear(&mut r, 0, 0, 0);
    let out = r.handle_vec(Time::ZERO + RECHECK, Input::Wake);
    let query = nets(&out)
        .into_iter()
        .find_map(|n| match n {
            Net::Query { query, .. } => Some(*query),
            _ => None,
        })
        .unwrap();
    let (_, m) = position(2, 0);
    let out = r.handle_vec(Time::ZERO + RECHECK, Input::Reply { query, message: &m });
    let c = command(&out).expect("the reply completed the tick");
    assert!(c.certified);
}

#[test]
fn a_robot_that_hears_nothing_from_the_world_for_a_second_commands_no_motion_and_says_hello_again()
{
    let s = scenario(1.0, "lloyd");
    let mut r = running(&s, 1);
    msg(&mut r, 0, Topic::Clock, &clock(0, true, vec![1, 1, 1]));
    msg(&mut r, 0, Topic::Pose(1), &pose(0, 1, 0));
    hear(&mut r, 0, 0, 0);
    assert!(command(&hear(&mut r, 0, 2, 0)).is_some());
    assert_eq!(r.tick(), Some(0));
    let lost = Time::ZERO + WORLD_TIMEOUT;
    let out = r.handle_vec(lost, Input::Wake);
    assert!(out.iter().any(|o| matches!(
        o,
        RobotOutput::Notice(RobotNotice::WorldLost { tick: 0, .. })
    )));
    assert!(command(&out).is_none());
    assert_eq!(r.tick(), None);
    // Late neighbours no longer make it compute.
    assert!(command(&hear(&mut r, 1100, 0, 1)).is_none());
    assert!(command(&hear(&mut r, 1100, 2, 1)).is_none());
    let out = r.handle_vec(lost + HELLO_PERIOD, Input::Wake);
    let hello = puts(&nets(&out)).into_iter().find_map(|(t, m)| match m {
        Message::Hello(h) if t == Topic::Hello(1) => Some(*h),
        _ => None,
    });
    assert_eq!(hello.and_then(|h| h.pose), Some([1.5, 0.5, 0.0]));
    // A world that comes back starts its own clock at tick 0.
    msg(&mut r, 1300, Topic::Pose(1), &pose(0, 1, 0));
    assert_eq!(r.tick(), Some(0));
}

#[test]
fn a_lockstep_robot_waiting_for_its_neighbours_does_not_give_the_world_up() {
    // The world waits for it, and nothing moves meanwhile.
    let s = scenario(1.0, "lloyd");
    let mut r = running(&s, 1);
    msg(&mut r, 0, Topic::Clock, &clock(0, true, vec![1, 1, 1]));
    msg(&mut r, 0, Topic::Pose(1), &pose(0, 1, 0));
    hear(&mut r, 0, 0, 0);
    let out = r.handle_vec(Time::ZERO + WORLD_TIMEOUT, Input::Wake);
    assert!(!out
        .iter()
        .any(|o| matches!(o, RobotOutput::Notice(RobotNotice::WorldLost { .. }))));
    assert_eq!(r.tick(), Some(0));
}

#[test]
fn a_real_time_robot_gives_the_world_up_a_second_after_its_pose() {
    let s = scenario(1.0, "lloyd");
    let mut r = running(&s, 1);
    msg(&mut r, 0, Topic::Clock, &clock(0, false, Vec::new()));
    let out = msg(&mut r, 0, Topic::Pose(1), &pose(0, 1, 0));
    let deadline = wake(&out).unwrap();
    assert!(command(&r.handle_vec(deadline, Input::Wake)).is_some());
    let out = r.handle_vec(Time::ZERO + WORLD_TIMEOUT, Input::Wake);
    assert!(out
        .iter()
        .any(|o| matches!(o, RobotOutput::Notice(RobotNotice::WorldLost { .. }))));
}

fn update(version: u32) -> Message {
    Message::Density(DensityMsg::from(&DensityUpdate {
        version,
        start: 0.05,
        duration: 0.1,
        bumps: vec![Bump {
            center: [1.0, 0.5],
            width: 0.2,
            weight: Weight::constant(5.0),
            orbit: None,
        }],
    }))
}

#[test]
fn a_pose_naming_a_density_version_the_robot_lacks_is_taken_once_the_world_gave_it() {
    let s = scenario(1.0, "lloyd");
    let mut r = running(&s, 1);
    msg(&mut r, 0, Topic::Clock, &clock(0, true, vec![1, 1, 1]));
    let out = msg(&mut r, 0, Topic::Pose(1), &pose(0, 1, 1));
    let query = nets(&out)
        .into_iter()
        .find_map(|n| match n {
            Net::Query {
                query,
                target: Pattern::Exact(Topic::Density),
                ..
            } => Some(*query),
            _ => None,
        })
        .expect("it asks the world");
    assert!(
        puts(&nets(&out)).is_empty(),
        "no position before the density"
    );
    let u = update(1);
    r.handle_vec(at(1), Input::Reply { query, message: &u });
    let out = r.handle_vec(at(1), Input::QueryDone { query });
    assert_eq!(r.density_version(), 1);
    assert!(puts(&nets(&out))
        .iter()
        .any(|(_, m)| matches!(m, Message::Position(_))));
    hear(&mut r, 2, 0, 0);
    let c = command(&hear(&mut r, 2, 2, 0)).unwrap();
    assert_eq!(c.status, 0);
}

#[test]
fn a_robot_that_cannot_get_the_density_version_commands_no_motion() {
    let s = scenario(1.0, "lloyd");
    let mut r = running(&s, 1);
    msg(&mut r, 0, Topic::Clock, &clock(0, true, vec![1, 1, 1]));
    let out = msg(&mut r, 0, Topic::Pose(1), &pose(0, 1, 1));
    let query = nets(&out)
        .into_iter()
        .find_map(|n| match n {
            Net::Query { query, .. } => Some(*query),
            _ => None,
        })
        .unwrap();
    let out = r.handle_vec(at(500), Input::QueryDone { query });
    assert!(out.iter().any(|o| matches!(
        o,
        RobotOutput::Notice(RobotNotice::DensityBehind { want: 1, have: 0 })
    )));
    hear(&mut r, 501, 0, 0);
    let c = command(&hear(&mut r, 501, 2, 0)).unwrap();
    assert_eq!(c.status, STATUS_MISSING_DENSITY);
    assert_eq!(c.u, [0.0, 0.0]);
}

#[test]
fn density_updates_are_taken_only_in_version_order() {
    let s = scenario(1.0, "lloyd");
    let mut r = running(&s, 1);
    msg(&mut r, 0, Topic::Density, &update(2));
    assert_eq!(r.density_version(), 0, "a gap is not taken");
    msg(&mut r, 0, Topic::Density, &update(1));
    assert_eq!(r.density_version(), 1);
    msg(&mut r, 0, Topic::Density, &update(1));
    assert_eq!(r.density_version(), 1, "a repeat changes nothing");
}

#[test]
fn real_time_computes_at_the_deadline_and_then_as_soon_as_last_ticks_neighbours_have_sent() {
    let s = scenario(1.0, "lloyd");
    let mut r = running(&s, 1);
    msg(&mut r, 0, Topic::Clock, &clock(0, false, Vec::new()));
    assert!(!r.is_lockstep());
    let out = msg(&mut r, 0, Topic::Pose(1), &pose(0, 1, 0));
    let deadline = wake(&out).expect("a deadline");
    assert_eq!(deadline, at(35), "0.35 of dt = 0.1 s");
    hear(&mut r, 5, 0, 0);
    assert!(
        command(&hear(&mut r, 6, 2, 0)).is_none(),
        "it waits for the deadline"
    );
    let c = command(&r.handle_vec(deadline, Input::Wake)).expect("at the deadline");
    assert_eq!(c.neighbors, vec![0, 2]);
    // Tick 1: once 0 and 2 have sent tick 1, no need to wait.
    msg(&mut r, 100, Topic::Clock, &clock(1, false, Vec::new()));
    msg(&mut r, 100, Topic::Pose(1), &pose(1, 1, 0));
    assert!(command(&hear(&mut r, 101, 0, 1)).is_none());
    assert!(command(&hear(&mut r, 102, 2, 1)).is_some());
}

#[test]
fn real_time_positions_up_to_three_ticks_old_count() {
    let t = Timing::Realtime(Realtime::default());
    assert!(t.fresh(7, 10));
    assert!(!t.fresh(6, 10));
    assert!(t.fresh(u64::MAX, 0) || !t.fresh(u64::MAX, 0)); // no overflow
    let l = Timing::default();
    assert!(l.fresh(10, 10));
    assert!(!l.fresh(9, 10));
}

#[test]
fn real_time_widens_the_watch_only_after_three_short_cells_in_a_row() {
    let s = scenario(1.0, "lloyd");
    let mut r = running(&s, 1);
    let mut radius = Vec::new();
    for k in 0..GROW_AFTER as u64 {
        let t = 100 * k;
        msg(&mut r, t, Topic::Clock, &clock(k, false, Vec::new()));
        let out = msg(&mut r, t, Topic::Pose(1), &pose(k, 1, 0));
        let c = command(&r.handle_vec(wake(&out).unwrap(), Input::Wake)).unwrap();
        assert!(!c.certified, "alone, it cannot certify its cell");
        radius.push(r.watch_radius().unwrap());
    }
    // The whole arena from (1.5, 0.5): 2 · √(1.5² + 0.5²).
    let required = 2.0 * (1.5f64.hypot(0.5));
    assert_eq!(radius[0], START_RADIUS);
    assert_eq!(radius[1], START_RADIUS);
    assert!((radius[2] - GROW * required).abs() < 1e-12, "{radius:?}");
}

#[test]
fn the_first_certified_cell_narrows_the_watch_at_once() {
    let s = scenario(1.0, "lloyd");
    let mut r = running(&s, 1);
    msg(&mut r, 0, Topic::Clock, &clock(0, true, vec![1, 1, 1]));
    msg(&mut r, 0, Topic::Pose(1), &pose(0, 1, 0));
    hear(&mut r, 0, 0, 0);
    assert!(command(&hear(&mut r, 0, 2, 0)).unwrap().certified);
    // Its cell [1, 2] × [0, 1] asks for 2 · √(0.5² + 0.5²).
    let required = 2.0 * 0.5f64.hypot(0.5);
    let now = r.watch_radius().unwrap();
    assert!((now - SHRINK_TO * required).abs() < 1e-12, "{now}");
}

fn finished(tick: u64) -> Message {
    Message::Clock(ClockMsg::new(tick, 1.0, 0, Phase::Finished, true))
}

fn world_token(r: &mut RobotNode, ms: u64, alive: bool) -> Vec<RobotOutput> {
    r.handle_vec(
        at(ms),
        Input::Token {
            topic: Topic::WorldAlive,
            alive,
        },
    )
}

#[test]
fn the_finished_clock_of_the_runs_last_tick_ends_the_robot() {
    let s = scenario(1.0, "lloyd"); // 10 ticks
    let mut r = running(&s, 0);
    msg(&mut r, 1, Topic::Pose(0), &pose(9, 0, 0));
    let out = msg(&mut r, 5, Topic::Clock, &finished(10));
    assert!(out.contains(&RobotOutput::Finished(Ok(()))));
    assert!(r.is_finished());
}

#[test]
fn a_forged_early_finished_clock_waits_for_the_worlds_token_to_go() {
    let s = scenario(10.0, "lloyd"); // 100 ticks: tick 2 is far from the end
    let mut r = running(&s, 0);
    msg(&mut r, 1, Topic::Pose(0), &pose(2, 0, 0));
    for forged in [finished(100), finished(3), finished(u64::MAX)] {
        let out = msg(&mut r, 2, Topic::Clock, &forged);
        assert!(!out.iter().any(|o| matches!(o, RobotOutput::Finished(_))));
    }
    assert!(!r.is_finished());
    assert_eq!(r.rejected().get(&Rejection::EarlyFinish), Some(&3));
    // The robot goes on with its run ...
    msg(&mut r, 3, Topic::Pose(0), &pose(3, 0, 0));
    assert_eq!(r.tick(), Some(3));
    // ... and a world that really ended early (its `Finished`, then its
    // token gone) ends it.
    world_token(&mut r, 4, true);
    msg(&mut r, 4, Topic::Clock, &finished(100));
    assert!(!r.is_finished());
    let out = world_token(&mut r, 5, false);
    assert!(out.contains(&RobotOutput::Finished(Ok(()))));
}

#[test]
fn a_restarted_worlds_token_seen_before_the_old_one_goes_keeps_the_world_alive() {
    let s = scenario(10.0, "lloyd");
    let mut r = running(&s, 0);
    msg(&mut r, 1, Topic::Pose(0), &pose(2, 0, 0));
    world_token(&mut r, 1, true); // the first world
    world_token(&mut r, 2, true); // the new one, seen first
    world_token(&mut r, 3, false); // the old one's, seen last
    msg(&mut r, 4, Topic::Clock, &finished(100));
    assert!(
        !r.is_finished(),
        "a world is still there: the early finish is forged"
    );
    assert!(world_token(&mut r, 5, false).contains(&RobotOutput::Finished(Ok(()))));
}

#[test]
fn a_robot_without_a_pose_honours_finished_once_the_world_is_gone_whatever_the_order() {
    let s = scenario(1.0, "lloyd");
    let mut r = running(&s, 0);
    msg(&mut r, 1, Topic::Clock, &finished(10));
    assert!(!r.is_finished(), "no tick to judge by: held");
    assert!(world_token(&mut r, 2, false).contains(&RobotOutput::Finished(Ok(()))));
    let mut r = running(&s, 1);
    world_token(&mut r, 1, false);
    assert!(msg(&mut r, 2, Topic::Clock, &finished(10)).contains(&RobotOutput::Finished(Ok(()))));
}

#[test]
fn a_forged_future_pose_is_dropped_and_keeps_no_dead_world_alive() {
    let s = scenario(1.0, "lloyd");
    let mut r = running(&s, 0);
    msg(&mut r, 0, Topic::Clock, &clock(0, false, Vec::new()));
    msg(&mut r, 1, Topic::Pose(0), &pose(0, 0, 0));
    let jump = plausible::pose_jump_ticks(0.1);
    for forged in [u64::MAX, u64::MAX - 3, jump + 1] {
        msg(&mut r, 2, Topic::Pose(0), &pose(forged, 0, 0));
        assert_eq!(r.tick(), Some(0), "tick {forged} taken");
    }
    assert_eq!(r.rejected().get(&Rejection::FutureTick), Some(&3));
    // The genuine next pose is still the next one.
    msg(&mut r, 100, Topic::Pose(0), &pose(1, 0, 0));
    assert_eq!(r.tick(), Some(1));
    // Only what was taken feeds the watchdog: forged poses after the world
    // fell silent do not keep the robot acting on its last pose.
    let silent = 100 + WORLD_TIMEOUT.as_millis() as u64;
    msg(&mut r, silent - 10, Topic::Pose(0), &pose(u64::MAX, 0, 0));
    msg(
        &mut r,
        silent - 5,
        Topic::Clock,
        &clock(u64::MAX, false, vec![]),
    );
    let out = r.handle_vec(at(silent), Input::Wake);
    assert!(out
        .iter()
        .any(|o| matches!(o, RobotOutput::Notice(RobotNotice::WorldLost { .. }))));
}

#[test]
fn a_robot_that_lost_the_world_takes_a_far_pose_only_once_the_next_confirms_it() {
    let s = scenario(10.0, "lloyd");
    let mut r = running(&s, 0);
    msg(&mut r, 0, Topic::Clock, &clock(0, false, Vec::new()));
    msg(&mut r, 1, Topic::Pose(0), &pose(40, 0, 0));
    r.handle_vec(
        Time::ZERO + WORLD_TIMEOUT + Duration::from_millis(2),
        Input::Wake,
    );
    assert_eq!(r.tick(), None, "the world is lost");
    let later = 2000;
    // A forged far pose alone is not taken; the world's own next one is.
    msg(&mut r, later, Topic::Pose(0), &pose(u64::MAX, 0, 0));
    assert_eq!(r.tick(), None);
    msg(&mut r, later + 1, Topic::Pose(0), &pose(41, 0, 0));
    assert_eq!(r.tick(), Some(41));
    // A world that ran far on while the robot was away is taken on its
    // second pose.
    r.handle_vec(
        at(later + 1) + WORLD_TIMEOUT + Duration::from_millis(2),
        Input::Wake,
    );
    assert_eq!(r.tick(), None);
    msg(&mut r, later + 3000, Topic::Pose(0), &pose(5000, 0, 0));
    assert_eq!(r.tick(), None);
    msg(&mut r, later + 3033, Topic::Pose(0), &pose(5001, 0, 0));
    assert_eq!(r.tick(), Some(5001));
}

#[test]
fn a_forged_future_position_neither_shadows_the_genuine_one_nor_counts() {
    let s = scenario(1.0, "lloyd");
    let mut r = running(&s, 1);
    msg(&mut r, 1, Topic::Clock, &clock(0, true, vec![1, 1, 1]));
    msg(&mut r, 2, Topic::Pose(1), &pose(0, 1, 0));
    for forged in [u64::MAX, u64::MAX - 3, 3] {
        assert!(command(&hear(&mut r, 3, 0, forged)).is_none());
    }
    assert_eq!(r.rejected().get(&Rejection::FutureTick), Some(&3));
    hear(&mut r, 4, 0, 0);
    let c = command(&hear(&mut r, 5, 2, 0)).expect("the genuine positions complete tick 0");
    assert!(c.certified);
}

#[test]
fn positions_taken_before_the_first_pose_that_lie_beyond_it_are_pruned() {
    let s = scenario(1.0, "lloyd");
    let mut r = running(&s, 1);
    hear(&mut r, 1, 0, u64::MAX - 3); // no tick to judge it by yet
    hear(&mut r, 1, 2, 0);
    msg(&mut r, 2, Topic::Pose(1), &pose(0, 1, 0));
    assert_eq!(r.heard(), vec![2], "robot 0's far-future position is gone");
    hear(&mut r, 3, 0, 0);
    assert_eq!(r.heard(), vec![0, 2]);
}

#[test]
fn counts_of_a_far_future_tick_are_ignored() {
    let s = scenario(1.0, "lloyd");
    let mut r = running(&s, 1);
    msg(&mut r, 1, Topic::Clock, &clock(0, true, vec![1, 1, 1]));
    msg(&mut r, 2, Topic::Pose(1), &pose(0, 1, 0));
    // Forged counts announcing nobody would end the wait at once.
    msg(
        &mut r,
        3,
        Topic::Clock,
        &clock(u64::MAX, true, vec![0, 1, 0]),
    );
    assert!(
        command(&hear(&mut r, 4, 0, 0)).is_none(),
        "still waits for 2"
    );
    assert!(command(&hear(&mut r, 5, 2, 0)).is_some());
}

#[test]
fn a_message_on_a_key_that_is_not_its_senders_is_rejected_and_changes_nothing() {
    let s = scenario(1.0, "lloyd");
    let mut r = running(&s, 1);
    let forged = Message::Position(PositionMsg::new(0, 0, [0.1, 0.1]));
    let out = msg(&mut r, 0, Topic::Neighbourhood(cell_of(2), 2), &forged);
    assert!(out.iter().all(|o| matches!(o, RobotOutput::WakeAt(_))));
    assert!(r.heard().is_empty());
    assert_eq!(r.rejected().values().sum::<u64>(), 1);
    // A pose on another robot's key is not this robot's.
    msg(&mut r, 0, Topic::Pose(2), &pose(0, 2, 0));
    assert_eq!(r.tick(), None);
}

#[test]
fn a_query_of_the_robots_key_gets_its_latest_position() {
    let s = scenario(1.0, "lloyd");
    let mut r = running(&s, 1);
    let own = Topic::Neighbourhood(cell_of(1), 1);
    let q = crate::QueryId(77);
    let out = r.handle_vec(
        at(0),
        Input::Query {
            query: q,
            topic: own,
        },
    );
    assert_eq!(nets(&out), vec![&Net::ReplyEnd(q)], "nothing published yet");
    msg(&mut r, 0, Topic::Pose(1), &pose(0, 1, 0));
    let out = r.handle_vec(
        at(1),
        Input::Query {
            query: q,
            topic: own,
        },
    );
    let n = nets(&out);
    assert!(matches!(
        n[0],
        Net::Reply { message: Message::Position(m), .. } if m.id == 1 && m.tick == 0
    ));
    assert_eq!(n[1], &Net::ReplyEnd(q));
}
