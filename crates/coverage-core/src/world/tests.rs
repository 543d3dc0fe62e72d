//! The world's rules, one test each, without processes or sockets.

use std::time::Duration;

use coverage_density::{Bump, Weight};
use coverage_wire::{CommandMsg, EditMsg, HelloMsg, Message, Pattern, Phase as ClockPhase, Topic};

use coverage_geometry::Vec2;

use super::*;
use crate::testing::*;
use crate::{Input, Net, QueryId, Time};

fn lockstep(s: coverage_scenario::Scenario) -> WorldCore {
    WorldCore::new(WorldConfig {
        scenario: s,
        expect: None,
        start_timeout: Duration::from_secs(10),
        clocking: Clocking::Lockstep(LockstepClock {
            tick_timeout: Duration::from_secs(2),
            pace: None,
        }),
        memo: None,
    })
}

fn realtime(s: coverage_scenario::Scenario, hold: u64) -> WorldCore {
    WorldCore::new(WorldConfig {
        scenario: s,
        expect: None,
        start_timeout: Duration::from_secs(10),
        clocking: Clocking::Realtime(RealtimeClock::new(hold)),
        memo: None,
    })
}

fn msg(w: &mut WorldCore, ms: u64, topic: Topic, m: &Message) -> Vec<WorldOutput> {
    w.handle_vec(at(ms), Input::Message { topic, message: m })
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
            WorldOutput::Observed(s) => Some((**s).clone()),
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

/// A real-time world with the scenario's three robots in since `ms`, at
/// tick 0 (its poses out, its wait for the first commands begun).
fn realtime_started(hold: u64, ms: u64) -> WorldCore {
    let mut w = realtime(scenario(2.0, "lloyd"), hold);
    w.handle_vec(at(0), Input::Start);
    for id in 0..3 {
        arrive(&mut w, ms, id, None);
    }
    w
}

#[test]
fn real_time_tick_0_waits_for_every_members_first_command() {
    let mut w = realtime_started(3, 7);
    assert_eq!(w.published(), Some(0));
    let out = answer(&mut w, 20, 0, 0, [0.0, 0.0]);
    assert_eq!(last_wake(&out), None, "still the wait's deadline");
    answer(&mut w, 30, 1, 0, [0.0, 0.0]);
    // Long past dt: nothing steps while a member has not answered.
    let out = w.handle_vec(at(300), Input::Wake);
    assert!(stepped(&out).is_empty());
    // The last answer starts the clock at once, every robot on time ...
    let out = answer(&mut w, 345, 2, 0, [0.0, 0.0]);
    assert_eq!(last_wake(&out), Some(at(345)));
    let out = w.handle_vec(at(345), Input::Wake);
    let s = &stepped(&out)[0];
    assert_eq!((s.k, s.late), (0, 0));
    assert!(s.applied.iter().all(|a| a.on_time));
    // ... and the fixed rate counts from it.
    assert_eq!(last_wake(&out), Some(at(445)));
    let out = w.handle_vec(at(470), Input::Wake);
    assert_eq!(stepped(&out)[0].k, 1);
    assert_eq!(last_wake(&out), Some(at(545)));
}

#[test]
fn real_time_tick_0_waits_no_longer_than_first_tick_wait() {
    let mut w = realtime_started(3, 7);
    answer(&mut w, 20, 0, 0, [0.0, 0.0]);
    let deadline = at(7) + FIRST_TICK_WAIT;
    assert!(FIRST_TICK_WAIT < crate::robot::tuning::WORLD_TIMEOUT);
    // The deadline starts the clock with the robots that answered.
    let out = w.handle_vec(deadline, Input::Wake);
    assert_eq!(last_wake(&out), Some(deadline));
    let out = w.handle_vec(deadline, Input::Wake);
    let s = &stepped(&out)[0];
    assert_eq!((s.k, s.late), (0, 2));
}

#[test]
fn real_time_tick_0_does_not_wait_for_a_lost_member() {
    let mut w = realtime_started(3, 7);
    answer(&mut w, 20, 0, 0, [0.0, 0.0]);
    answer(&mut w, 25, 1, 0, [0.0, 0.0]);
    // Everyone left answered within dt: tick 1 comes dt after tick 0.
    let out = lose(&mut w, 40, 2);
    assert_eq!(last_wake(&out), Some(at(107)));
    // No lockstep recount in real time.
    assert!(!out.iter().any(|o| matches!(
        o,
        WorldOutput::Net(Net::Put(Topic::Clock, Message::Clock(c))) if c.phase == ClockPhase::Recount
    )));
    let out = w.handle_vec(at(107), Input::Wake);
    assert_eq!(stepped(&out)[0].late, 0);
}

#[test]
fn real_time_tick_0_lasts_dt_when_every_member_answers_within_it() {
    let mut w = realtime_started(3, 7);
    for id in 0..3 {
        answer(&mut w, 20 + u64::from(id), id, 0, [0.0, 0.0]);
    }
    assert!(stepped(&w.handle_vec(at(22), Input::Wake)).is_empty());
    let out = w.handle_vec(at(107), Input::Wake);
    assert_eq!(stepped(&out)[0].late, 0);
    assert_eq!(last_wake(&out), Some(at(207)));
}

#[test]
fn real_time_without_a_first_tick_wait_starts_its_clock_with_the_poses() {
    let mut w = WorldCore::new(WorldConfig {
        scenario: scenario(1.0, "lloyd"),
        expect: None,
        start_timeout: Duration::from_secs(10),
        clocking: Clocking::Realtime(RealtimeClock::new(3).with_first_tick_wait(Duration::ZERO)),
        memo: None,
    });
    w.handle_vec(at(0), Input::Start);
    arrive(&mut w, 0, 0, None);
    arrive(&mut w, 0, 1, None);
    let out = arrive(&mut w, 7, 2, None);
    assert_eq!(last_wake(&out), Some(at(107)));
    // Woken late, the next tick keeps to the grid of the first.
    let out = w.handle_vec(at(150), Input::Wake);
    assert_eq!(last_wake(&out), Some(at(207)));
}

#[test]
fn real_time_reuses_a_late_robots_last_command_for_hold_ticks_then_stops_it() {
    let mut w = realtime_started(2, 0);
    // Only robot 0 ever answers, and only tick 0; the others never do, so
    // the clock starts when tick 0's wait runs out.
    answer(&mut w, 10, 0, 0, [1.0, 0.0]);
    let start = at(0) + FIRST_TICK_WAIT;
    w.handle_vec(start, Input::Wake);
    let mut moves = Vec::new();
    for k in 1..=4u64 {
        let out = w.handle_vec(start + Duration::from_millis(100 * (k - 1)), Input::Wake);
        let s = &stepped(&out)[0];
        assert_eq!(s.k, k - 1);
        let a = &s.applied[0];
        moves.push(a.command.is_some());
        assert_eq!(a.on_time, k == 1);
        assert!(s.applied[1].command.is_none());
    }
    // Tick 0: on time; ticks 1 and 2: held; tick 3: no motion.
    assert_eq!(moves, vec![true, true, true, false]);
}

#[test]
fn a_robot_that_says_hello_later_joins_at_the_next_tick_where_it_stands() {
    let (mut w, _) = started();
    arrive(&mut w, 2, 7, Some([2.0, 0.2, 1.0]));
    for id in 0..3 {
        answer(&mut w, 2, id, 0, [0.0, 0.0]);
    }
    let out = w.handle_vec(at(3), Input::Wake);
    assert!(out.iter().any(|o| matches!(
        o,
        WorldOutput::Notice(WorldNotice::Joined { id: 7, tick: 1 })
    )));
    let s = &observed(&out)[0];
    assert_eq!(s.ids, vec![0, 1, 2, 7]);
    assert_eq!(s.poses[3].x, 2.0);
    assert!(puts(&world_nets(&out))
        .iter()
        .any(|(t, _)| *t == Topic::Pose(7)));
}

#[test]
fn claims_grant_the_lowest_free_id_once_each() {
    let mut w = lockstep(scenario(1.0, "lloyd"));
    w.handle_vec(at(0), Input::Start);
    arrive(&mut w, 0, 0, None);
    assert_eq!(grant(&mut w, 1, 1), Some(1));
    assert_eq!(grant(&mut w, 2, 1), Some(2));
    assert_eq!(grant(&mut w, 3, 1), Some(3));
}

/// Asks the world for an id at `ms`; the id granted, if any.
fn grant(w: &mut WorldCore, q: u64, ms: u64) -> Option<u32> {
    let out = w.handle_vec(
        at(ms),
        Input::Query {
            query: QueryId(q),
            topic: Topic::Claim,
        },
    );
    let n = world_nets(&out);
    assert_eq!(n.last(), Some(&&Net::ReplyEnd(QueryId(q))));
    n.iter().find_map(|n| match n {
        Net::Reply {
            message: Message::Claim(c),
            ..
        } => Some(c.id),
        _ => None,
    })
}

#[test]
fn a_claimed_id_is_given_back_when_its_robot_goes_or_never_comes() {
    let mut w = lockstep(scenario(1.0, "lloyd"));
    w.handle_vec(at(0), Input::Start);
    assert_eq!(grant(&mut w, 1, 1), Some(0));
    arrive(&mut w, 2, 0, None);
    assert_eq!(
        grant(&mut w, 2, 3),
        Some(1),
        "1 is claimed and never shows up"
    );
    lose(&mut w, 4, 0);
    assert_eq!(
        grant(&mut w, 3, 5),
        Some(0),
        "0's robot is gone: 0 is free again"
    );
    // Neither 0's second claim nor 1's was taken up by a robot's token.
    let later = 5 + members::CLAIM_TTL.as_millis() as u64;
    assert_eq!(grant(&mut w, 4, later), Some(0), "both claims expired");
    assert_eq!(grant(&mut w, 5, later), Some(1));
}

#[test]
fn a_flood_of_claims_is_capped() {
    let mut w = lockstep(scenario(1.0, "lloyd"));
    w.handle_vec(at(0), Input::Start);
    let granted = (0..members::MAX_PENDING_CLAIMS as u64 + 10)
        .filter(|q| grant(&mut w, *q, 1).is_some())
        .count();
    assert_eq!(granted, members::MAX_PENDING_CLAIMS);
}

#[test]
fn robots_the_world_places_get_distinct_free_spots() {
    let mut s = scenario(1.0, "lloyd");
    s.robots.initial.truncate(1); // robots 1.. have no scenario pose
    let mut w = lockstep(s);
    w.handle_vec(at(0), Input::Start);
    arrive(&mut w, 1, 0, None);
    answer(&mut w, 2, 0, 0, [0.0, 0.0]);
    for id in 1..6 {
        arrive(&mut w, 2, id, None);
    }
    let out = w.handle_vec(at(3), Input::Wake);
    let poses = &observed(&out)[0].poses;
    assert_eq!(poses.len(), 6);
    for (a, p) in poses.iter().enumerate() {
        assert!(w.scenario().rect().contains(Vec2::new(p.x, p.y), 0.0));
        for q in &poses[a + 1..] {
            let d = ((p.x - q.x).powi(2) + (p.y - q.y).powi(2)).sqrt();
            assert!(d > 0.2, "two robots placed {d} m apart");
        }
    }
}

fn edit() -> Message {
    let b = Bump {
        center: [2.0, 0.5],
        width: 0.3,
        weight: Weight::constant(4.0),
        orbit: None,
    };
    Message::Edit(EditMsg::new(0, 0.5, &[b]))
}

#[test]
fn an_edit_becomes_the_next_version_announced_before_the_poses_that_name_it() {
    let (mut w, _) = started();
    msg(&mut w, 2, Topic::Edit, &edit());
    for id in 0..3 {
        answer(&mut w, 2, id, 0, [0.0, 0.0]);
    }
    let out = w.handle_vec(at(3), Input::Wake);
    let p = puts(&world_nets(&out));
    let density = p
        .iter()
        .position(|(t, m)| {
            *t == Topic::Density && matches!(m, Message::Density(d) if d.version == 1)
        })
        .expect("the update goes out");
    let first_pose = p
        .iter()
        .position(|(t, _)| matches!(t, Topic::Pose(_)))
        .unwrap();
    assert!(density < first_pose);
    assert!(p.iter().all(|(_, m)| match m {
        Message::Pose(q) => q.density_version == 1,
        _ => true,
    }));
    let u = &w.density().updates[0];
    assert_eq!(u.version, 1);
    assert!(
        (u.start - (0.1 + EDIT_LEAD_TICKS * 0.1)).abs() < 1e-12,
        "{}",
        u.start
    );
    assert!(out
        .iter()
        .any(|o| matches!(o, WorldOutput::Scheduled { t, .. } if (*t - 0.1).abs() < 1e-12)));
    // Anyone who missed it gets every update by query.
    let out = w.handle_vec(
        at(4),
        Input::Query {
            query: QueryId(9),
            topic: Topic::Density,
        },
    );
    let n = world_nets(&out);
    assert!(matches!(n[0], Net::Reply { message: Message::Density(d), .. } if d.version == 1));
    assert_eq!(n[1], &Net::ReplyEnd(QueryId(9)));
}

#[test]
fn an_edit_arriving_while_one_waits_replaces_it() {
    let (mut w, _) = started();
    msg(&mut w, 2, Topic::Edit, &edit());
    let out = msg(&mut w, 2, Topic::Edit, &edit());
    assert!(out
        .iter()
        .any(|o| matches!(o, WorldOutput::Notice(WorldNotice::EditReplaced))));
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
    let end = end.expect("finished").unwrap();
    assert_eq!(end.members.len(), 3);
    assert!(w.is_finished());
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

#[test]
fn a_hello_pose_outside_the_arena_is_no_place_to_start_and_hellos_are_capped() {
    let mut s = scenario(1.0, "lloyd");
    s.robots.initial.truncate(1);
    let mut w = lockstep(s);
    w.handle_vec(at(0), Input::Start);
    arrive(&mut w, 1, 0, Some([1e300, -1e300, 0.0]));
    let o = observed(&w.handle_vec(at(2), Input::Wake));
    let p = o
        .first()
        .map(|s| s.poses[0])
        .or_else(|| w.members().next().map(|m| m.1));
    let p = p.expect("robot 0 is a member");
    assert!(
        w.scenario().rect().contains(Vec2::new(p.x, p.y), 0.0),
        "{p:?}"
    );
    let before = w
        .rejected()
        .get(&crate::Rejection::TooMany)
        .copied()
        .unwrap_or(0);
    for id in 1..=(2 * coverage_scenario::MAX_ROBOTS as u32 + 5) {
        msg(
            &mut w,
            3,
            Topic::Hello(id),
            &Message::Hello(HelloMsg::new(id, None)),
        );
    }
    let after = w
        .rejected()
        .get(&crate::Rejection::TooMany)
        .copied()
        .unwrap_or(0);
    assert!(after >= before + 5, "the flood of hellos was kept");
}

#[test]
fn an_edit_flood_keeps_the_history_and_the_scenario_bounded() {
    use coverage_density::{MAX_UPDATES, MAX_UPDATE_BUMPS};
    use coverage_wire::MAX_BUMPS;
    // The largest edit there is, sent before every tick of 240 s: far more
    // than the history takes.
    let mut w = lockstep(scenario(240.0, "lloyd"));
    w.handle_vec(at(0), Input::Start);
    for id in 0..3 {
        arrive(&mut w, 1, id, None);
    }
    let big: Vec<Bump> = (0..MAX_BUMPS)
        .map(|i| Bump {
            center: [0.04 * i as f64, 0.5],
            width: 0.3,
            weight: Weight::constant(4.0),
            orbit: None,
        })
        .collect();
    let edit = Message::Edit(EditMsg::new(0, 0.1, &big));
    let (mut refused, mut ms) = (0, 2);
    for tick in 0..2400 {
        msg(&mut w, ms, Topic::Edit, &edit);
        for id in 0..3 {
            answer(&mut w, ms, id, tick, [0.0, 0.0]);
        }
        let out = w.handle_vec(at(ms + 1), Input::Wake);
        refused += out
            .iter()
            .filter(|o| matches!(o, WorldOutput::Notice(WorldNotice::EditRefused(_))))
            .count();
        ms += 2;
    }
    let kept = w.density().updates.len();
    assert_eq!(kept, (MAX_UPDATE_BUMPS / MAX_BUMPS).min(MAX_UPDATES));
    assert!(refused > 1000, "{refused} edits refused");
    // What reproduces the run stays bounded too.
    let toml = w.scenario().to_toml();
    assert!(
        toml.len() < 2 << 20,
        "scenario.toml of {} bytes",
        toml.len()
    );
    // A robot that asks now gets the state, not the history.
    let out = w.handle_vec(
        at(ms),
        Input::Query {
            query: QueryId(9),
            topic: Topic::Density,
        },
    );
    let replies = world_nets(&out)
        .into_iter()
        .filter(|n| matches!(n, Net::Reply { .. }))
        .count();
    assert_eq!(replies, 1);
}
