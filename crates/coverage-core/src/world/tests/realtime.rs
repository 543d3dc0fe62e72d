//! The real-time clock: the start ticks' wait for every command, the fixed
//! rate after them, and late commands held.

use std::time::Duration;

use super::*;

fn realtime(s: coverage_scenario::Scenario, clock: RealtimeClock) -> WorldCore {
    WorldCore::new(WorldConfig {
        scenario: s,
        expect: None,
        start_timeout: Duration::from_secs(10),
        clocking: Clocking::Realtime(clock),
        edits_from_network: true,
    })
}

/// A real-time world with the scenario's three robots in since `ms`, at
/// tick 0 (its poses out, its wait for the first commands begun); tick 0
/// is its only start tick.
fn realtime_started(hold: u64, ms: u64) -> WorldCore {
    realtime_with(RealtimeClock::new(hold).with_start_ticks(1), ms)
}

/// The same with `clock`.
fn realtime_with(clock: RealtimeClock, ms: u64) -> WorldCore {
    let mut w = realtime(scenario(2.0, "lloyd"), clock);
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
    assert!(FIRST_TICK_WAIT < crate::robot::Tuning::default().world_timeout);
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
fn real_time_start_ticks_each_wait_for_every_member_then_the_rate_is_fixed() {
    assert_eq!(RealtimeClock::new(3).start_ticks, START_TICKS);
    let mut w = realtime_with(RealtimeClock::new(3).with_start_ticks(3), 7);
    // Tick 0: every answer within dt, so tick 1 comes dt after it.
    for (id, ms) in [(0, 20), (1, 30), (2, 45)] {
        answer(&mut w, ms, id, 0, [0.0, 0.0]);
    }
    let out = w.handle_vec(at(107), Input::Wake);
    assert_eq!((stepped(&out)[0].k, stepped(&out)[0].late), (0, 0));
    // Tick 1 waits for its slowest member, long past dt.
    answer(&mut w, 120, 0, 1, [0.0, 0.0]);
    answer(&mut w, 130, 1, 1, [0.0, 0.0]);
    assert!(stepped(&w.handle_vec(at(250), Input::Wake)).is_empty());
    let out = answer(&mut w, 260, 2, 1, [0.0, 0.0]);
    assert_eq!(last_wake(&out), Some(at(260)));
    let out = w.handle_vec(at(260), Input::Wake);
    assert_eq!((stepped(&out)[0].k, stepped(&out)[0].late), (1, 0));
    // Tick 2, the last start tick, still lasts dt at least ...
    for (id, ms) in [(0, 270), (1, 280), (2, 290)] {
        answer(&mut w, ms, id, 2, [0.0, 0.0]);
    }
    let out = w.handle_vec(at(360), Input::Wake);
    assert_eq!((stepped(&out)[0].k, stepped(&out)[0].late), (2, 0));
    // ... and the fixed rate counts from it: tick 3 does not wait.
    assert_eq!(last_wake(&out), Some(at(460)));
    answer(&mut w, 380, 0, 3, [0.0, 0.0]);
    answer(&mut w, 390, 1, 3, [0.0, 0.0]);
    let out = w.handle_vec(at(460), Input::Wake);
    assert_eq!((stepped(&out)[0].k, stepped(&out)[0].late), (3, 1));
    assert_eq!(last_wake(&out), Some(at(560)));
}

#[test]
fn a_start_tick_waits_no_longer_than_first_tick_wait() {
    let mut w = realtime_with(RealtimeClock::new(3).with_start_ticks(2), 7);
    for id in 0..3 {
        answer(&mut w, 20, id, 0, [0.0, 0.0]);
    }
    w.handle_vec(at(107), Input::Wake);
    // Robot 2 never answers tick 1: it ends at its own deadline.
    answer(&mut w, 120, 0, 1, [0.0, 0.0]);
    answer(&mut w, 130, 1, 1, [0.0, 0.0]);
    let deadline = at(107) + FIRST_TICK_WAIT;
    let out = w.handle_vec(deadline, Input::Wake);
    assert_eq!(last_wake(&out), Some(deadline));
    let out = w.handle_vec(deadline, Input::Wake);
    assert_eq!((stepped(&out)[0].k, stepped(&out)[0].late), (1, 1));
    // Tick 2 is past the start: the fixed rate counts from the deadline.
    assert_eq!(last_wake(&out), Some(deadline + Duration::from_millis(100)));
}

#[test]
fn no_start_ticks_start_the_clock_with_the_poses() {
    let mut w = realtime_with(RealtimeClock::new(3).with_start_ticks(0), 7);
    assert_eq!(w.published(), Some(0));
    let out = w.handle_vec(at(107), Input::Wake);
    assert_eq!((stepped(&out)[0].k, stepped(&out)[0].late), (0, 3));
    assert_eq!(last_wake(&out), Some(at(207)));
}

#[test]
fn real_time_without_a_first_tick_wait_starts_its_clock_with_the_poses() {
    let mut w = realtime(
        scenario(1.0, "lloyd"),
        RealtimeClock::new(3).with_first_tick_wait(Duration::ZERO),
    );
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
