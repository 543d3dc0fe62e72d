//! The world's rules, one test each, without processes or sockets.

use std::time::Duration;

use coverage_density::{Bump, Weight};
use coverage_wire::{CommandMsg, EditMsg, HelloMsg, Message, Pattern, Phase as ClockPhase, Topic};

use coverage_geometry::Vec2;

use super::*;
use crate::testing::*;
use crate::{Input, Net, QueryId, Time};

mod edits;
mod members;
mod realtime;

fn lockstep(s: coverage_scenario::Scenario) -> WorldCore {
    WorldCore::new(WorldConfig {
        scenario: s,
        expect: None,
        start_timeout: Duration::from_secs(10),
        clocking: Clocking::Lockstep(LockstepClock {
            tick_timeout: Duration::from_secs(2),
            pace: None,
        }),
        edits_from_network: true,
    })
}

fn msg(w: &mut WorldCore, ms: u64, topic: Topic, m: &Message) -> Vec<WorldOutput> {
    w.handle_vec(at(ms), Input::message(topic, m))
}

fn arrive(w: &mut WorldCore, ms: u64, id: u32, pose: Option<[f64; 3]>) -> Vec<WorldOutput> {
    let mut out = w.handle_vec(
        at(ms),
        Input::Token {
            topic: Topic::Alive(id),
            alive: true,
        },
    );
    out.extend(msg(
        w,
        ms,
        Topic::Hello(id),
        &Message::Hello(HelloMsg::new(id, pose)),
    ));
    out
}

fn lose(w: &mut WorldCore, ms: u64, id: u32) -> Vec<WorldOutput> {
    w.handle_vec(
        at(ms),
        Input::Token {
            topic: Topic::Alive(id),
            alive: false,
        },
    )
}

fn cmd(id: u32, tick: u64, u: [f64; 2], neighbors: Vec<u32>) -> Message {
    let mut c = CommandMsg::velocity(id, tick, u);
    c.cell_area = 1.0;
    c.neighbors = neighbors;
    Message::Command(c)
}

fn answer(w: &mut WorldCore, ms: u64, id: u32, tick: u64, u: [f64; 2]) -> Vec<WorldOutput> {
    let nb = [0, 1, 2].into_iter().filter(|j| *j != id).collect();
    msg(w, ms, Topic::Command(id), &cmd(id, tick, u, nb))
}

fn observed(out: &[WorldOutput]) -> Vec<TickState> {
    out.iter()
        .filter_map(|o| match o {
            WorldOutput::Began(s) => Some((**s).clone()),
            _ => None,
        })
        .collect()
}

fn stepped(out: &[WorldOutput]) -> Vec<TickStep> {
    out.iter()
        .filter_map(|o| match o {
            WorldOutput::Stepped(s) => Some((**s).clone()),
            _ => None,
        })
        .collect()
}

fn last_wake(out: &[WorldOutput]) -> Option<Time> {
    out.iter().rev().find_map(|o| match o {
        WorldOutput::WakeAt(t) => Some(*t),
        _ => None,
    })
}

/// A lockstep world with its three robots in, at tick 0.
fn started() -> (WorldCore, Vec<WorldOutput>) {
    let mut w = lockstep(scenario(1.0, "lloyd"));
    let mut out = w.handle_vec(at(0), Input::Start);
    for id in 0..3 {
        out.extend(arrive(&mut w, 1, id, None));
    }
    (w, out)
}

#[test]
fn the_world_declares_what_it_serves_and_waits_for_the_expected_robots() {
    let mut w = lockstep(scenario(1.0, "lloyd"));
    let out = w.handle_vec(at(0), Input::Start);
    let n = world_nets(&out);
    for x in [
        Net::Subscribe(Pattern::AllCommands),
        Net::Subscribe(Pattern::AllHellos),
        Net::WatchTokens(Pattern::AllAlive),
        Net::Serve(Topic::Claim),
        Net::Serve(Topic::Density),
        Net::DeclareToken(Topic::WorldAlive),
    ] {
        assert!(n.contains(&&x), "{x:?}");
    }
    assert_eq!(last_wake(&out), Some(at(10_000)), "the start timeout");
    // Alive without a hello, or a hello without a token, is not enough.
    assert!(observed(&w.handle_vec(
        at(1),
        Input::Token {
            topic: Topic::Alive(0),
            alive: true
        }
    ))
    .is_empty());
    assert!(observed(&msg(
        &mut w,
        1,
        Topic::Hello(1),
        &Message::Hello(HelloMsg::new(1, None))
    ))
    .is_empty());
    arrive(&mut w, 2, 1, None);
    assert!(
        observed(&arrive(&mut w, 3, 2, None)).is_empty(),
        "0 said no hello"
    );
    let out = msg(
        &mut w,
        4,
        Topic::Hello(0),
        &Message::Hello(HelloMsg::new(0, None)),
    );
    let s = observed(&out);
    assert_eq!(s.len(), 1, "tick 0 begins with the last robot");
    assert_eq!(s[0].ids, vec![0, 1, 2]);
}

#[test]
fn each_tick_the_clock_carries_the_counts_before_each_robot_gets_its_own_pose() {
    let (_, out) = started();
    let p = puts(&world_nets(&out));
    let clock = p.iter().position(|(t, _)| *t == Topic::Clock).unwrap();
    let Message::Clock(c) = p[clock].1 else {
        panic!()
    };
    assert_eq!((c.tick, c.phase, c.lockstep), (0, ClockPhase::Poses, true));
    assert_eq!(c.occupancy, vec![1, 1, 1]);
    assert_eq!(c.members, vec![0, 1, 2]);
    let poses: Vec<(usize, Topic)> = p
        .iter()
        .enumerate()
        .filter(|(_, (t, _))| matches!(t, Topic::Pose(_)))
        .map(|(i, (t, _))| (i, *t))
        .collect();
    assert_eq!(poses.len(), 3);
    assert!(poses.iter().all(|(i, _)| *i > clock));
}

#[test]
fn lockstep_applies_the_commands_once_every_member_answered() {
    let (mut w, _) = started();
    assert!(stepped(&answer(&mut w, 2, 0, 0, [1.0, 0.0])).is_empty());
    assert!(stepped(&answer(&mut w, 2, 1, 0, [0.0, 0.0])).is_empty());
    // A stale or repeated command changes nothing.
    assert!(stepped(&answer(&mut w, 2, 1, 0, [5.0, 0.0])).is_empty());
    let out = answer(&mut w, 3, 2, 0, [0.0, 1.0]);
    let s = stepped(&out);
    assert_eq!(s.len(), 1);
    assert_eq!(s[0].late, 0);
    assert!((s[0].effort - 2.0).abs() < 1e-15);
    // Tick 1 begins at once (no pace): a wake-up now.
    assert_eq!(last_wake(&out), Some(at(3)));
    let out = w.handle_vec(at(3), Input::Wake);
    let s = observed(&out);
    assert_eq!(s[0].k, 1);
    assert!((s[0].poses[0].x - (0.5 + 0.1)).abs() < 1e-12, "dt · u");
    assert!((s[0].poses[2].y - (0.5 + 0.1)).abs() < 1e-12);
}

#[test]
fn lockstep_treats_a_robot_that_does_not_answer_in_time_as_stopped() {
    let (mut w, _) = started();
    answer(&mut w, 2, 0, 0, [1.0, 0.0]);
    answer(&mut w, 2, 1, 0, [1.0, 0.0]);
    let out = w.handle_vec(at(1 + 2000), Input::Wake);
    assert!(out.iter().any(|o| matches!(
        o,
        WorldOutput::Notice(WorldNotice::NoAnswer { id: 2, tick: 0 })
    )));
    let s = &stepped(&out)[0];
    assert_eq!(s.late, 1);
    assert!(s.applied[2].command.is_none());
}

#[test]
fn a_robot_lost_during_a_lockstep_tick_is_recounted_and_not_waited_for() {
    let (mut w, _) = started();
    answer(&mut w, 2, 0, 0, [0.0, 0.0]);
    answer(&mut w, 2, 2, 0, [0.0, 0.0]);
    let out = lose(&mut w, 3, 1);
    assert!(out
        .iter()
        .any(|o| matches!(o, WorldOutput::Notice(WorldNotice::Gone(1)))));
    // Everyone left answered: the tick ends without a recount.
    assert_eq!(stepped(&out).len(), 1);
    let f = w.failures();
    assert_eq!(f.len(), 1);
    assert_eq!((f[0].id, f[0].detected_at), (1, None));
}

#[test]
fn a_robot_lost_while_others_still_wait_for_its_position_brings_a_recount() {
    let (mut w, _) = started();
    answer(&mut w, 2, 0, 0, [0.0, 0.0]);
    let out = lose(&mut w, 3, 1);
    let p = puts(&world_nets(&out));
    let recount = p.iter().find_map(|(t, m)| match m {
        Message::Clock(c) if *t == Topic::Clock => Some(c.clone()),
        _ => None,
    });
    let c = recount.expect("a recount");
    assert_eq!((c.tick, c.phase), (0, ClockPhase::Recount));
    assert_eq!(c.occupancy, vec![1, 0, 1]);
    assert_eq!(c.members, vec![0, 2], "the lost robot is no member");
    assert!(stepped(&out).is_empty(), "robot 2 has not answered");
    assert_eq!(stepped(&answer(&mut w, 4, 2, 0, [0.0, 0.0])).len(), 1);
}

#[test]
fn a_failure_is_detected_once_no_survivor_lists_the_lost_robot() {
    let (mut w, _) = started();
    for id in 0..3 {
        answer(&mut w, 2, id, 0, [0.0, 0.0]);
    }
    lose(&mut w, 3, 1);
    w.handle_vec(at(3), Input::Wake); // tick 1
    assert_eq!(w.failures()[0].detected_at, None, "both still list it");
    // Tick 1's commands: 0 still lists 1, 2 does not.
    msg(
        &mut w,
        4,
        Topic::Command(0),
        &cmd(0, 1, [0.0, 0.0], vec![1, 2]),
    );
    msg(
        &mut w,
        4,
        Topic::Command(2),
        &cmd(2, 1, [0.0, 0.0], vec![0]),
    );
    w.handle_vec(at(4), Input::Wake);
    assert_eq!(w.failures()[0].detected_at, None);
    msg(
        &mut w,
        5,
        Topic::Command(0),
        &cmd(0, 2, [0.0, 0.0], vec![2]),
    );
    let out = msg(
        &mut w,
        5,
        Topic::Command(2),
        &cmd(2, 2, [0.0, 0.0], vec![0]),
    );
    assert_eq!(stepped(&out).len(), 1);
    w.handle_vec(at(5), Input::Wake);
    assert_eq!(w.failures()[0].detected_at, Some(0.30000000000000004));
}

#[test]
fn the_run_ends_after_its_last_tick_with_the_finished_clock() {
    let mut w = lockstep(scenario(0.2, "lloyd"));
    w.handle_vec(at(0), Input::Start);
    for id in 0..3 {
        arrive(&mut w, 0, id, None);
    }
    let mut end = None;
    for k in 0..2 {
        for id in 0..3 {
            answer(&mut w, 1, id, k, [0.0, 0.0]);
        }
        let out = w.handle_vec(at(1), Input::Wake);
        if let Some(o) = out.iter().find_map(|o| match o {
            WorldOutput::Finished(r) => Some(r.clone()),
            _ => None,
        }) {
            assert!(puts(&world_nets(&out))
                .iter()
                .any(|(_, m)| matches!(m, Message::Clock(c) if c.phase == ClockPhase::Finished)));
            end = Some(o);
        }
    }
    let end = end.expect("finished");
    assert_eq!(end.members.len(), 3);
    assert!(w.is_finished());
    // The last clock goes out twice more, 20 ms apart, then nothing.
    assert!(!w.is_done());
    let finished = |out: &[WorldOutput]| {
        puts(&world_nets(out))
            .iter()
            .filter(|(_, m)| matches!(m, Message::Clock(c) if c.phase == ClockPhase::Finished))
            .count()
    };
    assert_eq!(finished(&w.handle_vec(at(10), Input::Wake)), 0, "too early");
    // Robots that stop now are no failures: the run is over.
    assert!(lose(&mut w, 12, 0).is_empty());
    assert!(w.failures().is_empty());
    assert_eq!(finished(&w.handle_vec(at(21), Input::Wake)), 1);
    let out = w.handle_vec(at(41), Input::Wake);
    assert_eq!(finished(&out), 1);
    assert_eq!(last_wake(&out), None, "the spent timer is not set again");
    assert!(w.is_done());
    assert_eq!(finished(&w.handle_vec(at(100), Input::Wake)), 0);
}

#[test]
fn a_command_from_a_robot_that_is_not_a_member_or_on_another_key_is_ignored() {
    let (mut w, _) = started();
    msg(&mut w, 2, Topic::Command(9), &cmd(9, 0, [1.0, 0.0], vec![]));
    assert!(w.commands().is_empty());
    msg(&mut w, 2, Topic::Command(1), &cmd(0, 0, [1.0, 0.0], vec![]));
    assert!(w.commands().is_empty());
    assert_eq!(w.rejected().values().sum::<u64>(), 1);
}

#[test]
fn a_command_for_a_tick_not_yet_published_is_refused_and_shadows_nothing() {
    let (mut w, _) = started();
    // A forged command of tick u64::MAX would look newer than every
    // genuine one after it.
    for tick in [u64::MAX, 1, 2] {
        assert!(stepped(&answer(&mut w, 2, 0, tick, [9.0, 0.0])).is_empty());
    }
    assert_eq!(w.rejected().get(&crate::Rejection::FutureTick), Some(&3));
    assert!(w.commands().get(&0).is_none());
    answer(&mut w, 2, 0, 0, [1.0, 0.0]);
    answer(&mut w, 2, 1, 0, [0.0, 0.0]);
    let s = stepped(&answer(&mut w, 2, 2, 0, [0.0, 0.0]));
    assert_eq!(s.len(), 1, "tick 0 ends on the genuine commands");
    assert!((s[0].effort - 1.0).abs() < 1e-15);
    assert_eq!(w.published(), Some(0));
}
