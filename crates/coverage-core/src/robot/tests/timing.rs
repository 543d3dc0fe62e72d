//! Each tick, in lockstep and in real time: completion, fetching, the
//! real-time deadline, the watch radius.

use super::*;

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
    let mut r = lockstep_robot();
    let mut out = msg(&mut r, 0, Topic::Pose(1), &pose(0, 1, 0));
    hear(&mut r, 0, 0, 0);
    assert_eq!(wake(&out), Some(Time::ZERO + tuning().recheck));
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
    assert!(t.since(Time::ZERO) >= tuning().complete_timeout);
    assert!(queried.iter().all(|q| *q == cell_of(2)), "{queried:?}");
    assert!(!queried.is_empty());
}

#[test]
fn a_fetched_position_completes_the_tick() {
    let mut r = lockstep_robot();
    msg(&mut r, 0, Topic::Pose(1), &pose(0, 1, 0));
    hear(&mut r, 0, 0, 0);
    let out = r.handle_vec(Time::ZERO + tuning().recheck, Input::Wake);
    let query = nets(&out)
        .into_iter()
        .find_map(|n| match n {
            Net::Query { query, .. } => Some(*query),
            _ => None,
        })
        .unwrap();
    let (_, m) = position(2, 0);
    let out = r.handle_vec(Time::ZERO + tuning().recheck, Input::reply(query, &m));
    let c = command(&out).expect("the reply completed the tick");
    assert!(c.certified);
}

#[test]
fn real_time_computes_at_the_deadline_and_then_as_soon_as_last_ticks_neighbours_have_sent() {
    // Every robot publishes every tick.
    let mut r = robot_every(1);
    msg(&mut r, 0, Topic::Clock, &clock(0, false, Vec::new()));
    assert_eq!(r.pacing(), "realtime");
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

/// The positions robot 1 put at tick `k`'s pose.
fn own_positions(out: &[RobotOutput]) -> usize {
    puts(&nets(out))
        .iter()
        .filter(|(t, m)| {
            matches!(t, Topic::Neighbourhood(_, 1)) && matches!(m, Message::Position(_))
        })
        .count()
}

#[test]
fn real_time_publishes_every_other_tick_and_waits_only_for_the_robots_due() {
    // Every other tick: robot 1 publishes on its first tick, then on the
    // odd ones; robots 0 and 2 on the even ones.
    let mut r = robot_every(2);
    msg(&mut r, 0, Topic::Clock, &clock(0, false, Vec::new()));
    assert_eq!(
        own_positions(&msg(&mut r, 0, Topic::Pose(1), &pose(0, 1, 0))),
        1
    );
    hear(&mut r, 5, 0, 0);
    assert!(
        command(&hear(&mut r, 6, 2, 0)).is_none(),
        "tick 0: the deadline"
    );
    assert!(
        command(&r.handle_vec(at(35), Input::Wake))
            .unwrap()
            .certified
    );
    // Tick 1: neither neighbour is due (their tick-0 positions count), so
    // the pose brings the command at once, certified.
    msg(&mut r, 100, Topic::Clock, &clock(1, false, Vec::new()));
    let out = msg(&mut r, 100, Topic::Pose(1), &pose(1, 1, 0));
    assert_eq!(own_positions(&out), 1, "tick 1 is robot 1's");
    let c = command(&out).expect("nobody due at tick 1");
    assert!(c.certified && c.tick == 1);
    // Tick 2: both are due, and it waits for both; it does not publish.
    msg(&mut r, 200, Topic::Clock, &clock(2, false, Vec::new()));
    let out = msg(&mut r, 200, Topic::Pose(1), &pose(2, 1, 0));
    assert_eq!(own_positions(&out), 0, "tick 2 is not robot 1's");
    assert!(command(&out).is_none());
    assert!(
        command(&hear(&mut r, 201, 0, 2)).is_none(),
        "robot 2 is due"
    );
    assert!(command(&hear(&mut r, 202, 2, 2)).unwrap().certified);
    // Tick 3 is robot 1's again.
    msg(&mut r, 300, Topic::Clock, &clock(3, false, Vec::new()));
    assert_eq!(
        own_positions(&msg(&mut r, 300, Topic::Pose(1), &pose(3, 1, 0))),
        1
    );
}

/// Robot 1's pose of tick `k`, `dx` to the right of where it starts.
fn moved(k: u64, dx: f64) -> Message {
    Message::Pose(PoseMsg::new(k, k as f64 * 0.1, [X[1] + dx, 0.5, 0.0], 0))
}

/// The point of the position robot 1 put in `out`, if it put one.
fn own_point(out: &[RobotOutput]) -> Option<[f64; 2]> {
    puts(&nets(out)).iter().find_map(|(t, m)| match (t, m) {
        (Topic::Neighbourhood(_, 1), Message::Position(p)) => Some(p.point),
        _ => None,
    })
}

#[test]
fn every_other_tick_the_own_cell_is_built_around_the_position_neighbours_hold() {
    // Robot 1 moves 1 cm a tick. Its neighbours hold its position of the
    // last tick it published; its own cell is built around that one too,
    // so that their cells and its own still share their edges.
    let mut r = robot_every(2);
    let mut published = None;
    for k in 0..6u64 {
        let t = 100 * k;
        msg(&mut r, t, Topic::Clock, &clock(k, false, Vec::new()));
        let out = msg(&mut r, t, Topic::Pose(1), &moved(k, 0.01 * k as f64));
        if let Some(p) = own_point(&out) {
            published = Some(p);
        }
        // Their positions of the last tick each was due.
        hear(&mut r, t + 1, 0, last_due(0, k, 2));
        hear(&mut r, t + 2, 2, last_due(2, k, 2));
        r.handle_vec(at(t + 35), Input::Wake);
        let site = r.cell().expect("a cell").site;
        let p = published.expect("it published on its first tick");
        assert_eq!([site.x, site.y], p, "tick {k}");
        // On the ticks it is due (and its first) it publishes where it
        // stands now; on the others its site is a tick behind.
        let due = k == 0 || last_due(1, k, 2) == k;
        assert_eq!(own_point(&out).is_some(), due, "tick {k}");
    }
    // With a position every tick the cell is always where it stands.
    let mut r = robot_every(1);
    for k in 0..3u64 {
        let t = 100 * k;
        msg(&mut r, t, Topic::Clock, &clock(k, false, Vec::new()));
        let out = msg(&mut r, t, Topic::Pose(1), &moved(k, 0.01 * k as f64));
        let p = own_point(&out).expect("every tick");
        hear(&mut r, t + 1, 0, k);
        hear(&mut r, t + 2, 2, k);
        let site = r.cell().expect("a cell").site;
        assert_eq!([site.x, site.y], p, "tick {k}");
    }
}

#[test]
fn after_its_first_tick_a_robot_publishes_on_its_due_ticks_only() {
    // Robot 1 joins at tick 1, which is its due tick, then ticks 2 and 3:
    // tick 2 is not its own, and nobody waits for a position of it there,
    // so it sends none (an extra one would reach some neighbours in time
    // and not others).
    let mut r = robot_every(2);
    let mut sent = Vec::new();
    for k in 1..4u64 {
        let t = 100 * k;
        msg(&mut r, t, Topic::Clock, &clock(k, false, Vec::new()));
        let out = msg(&mut r, t, Topic::Pose(1), &pose(k, 1, 0));
        sent.push(own_positions(&out));
        hear(&mut r, t + 1, 0, last_due(0, k, 2));
        hear(&mut r, t + 2, 2, last_due(2, k, 2));
        r.handle_vec(at(t + 35), Input::Wake);
    }
    assert_eq!(sent, vec![1, 0, 1]);
}

#[test]
fn lockstep_publishes_every_tick_whatever_position_every_says() {
    let mut r = robot_every(3);
    for k in 0..4 {
        let t = 100 * k;
        msg(&mut r, t, Topic::Clock, &clock(k, true, vec![1, 1, 1]));
        let out = msg(&mut r, t, Topic::Pose(1), &pose(k, 1, 0));
        assert_eq!(own_positions(&out), 1, "tick {k}");
        hear(&mut r, t + 1, 0, k);
        assert!(command(&hear(&mut r, t + 2, 2, k)).is_some(), "tick {k}");
    }
}

#[test]
fn the_schedule_puts_each_robot_on_one_tick_in_every() {
    for every in 1..=MAX_POSITION_EVERY {
        for id in 0..7u32 {
            // From tick `every` on (before, the first due tick may not have
            // come, and tick 0 stands in for it).
            let due: Vec<u64> = (every..12)
                .filter(|&k| last_due(id, k, every) == k)
                .collect();
            assert!(
                due.windows(2).all(|w| w[1] - w[0] == every),
                "{id} {every}: {due:?}"
            );
            for k in 0..12 {
                let d = last_due(id, k, every);
                assert!(d <= k && k - d < every, "{id} {every} {k}: {d}");
            }
        }
    }
}

#[test]
fn a_pose_before_the_first_real_time_clock_is_computed_at_its_deadline() {
    let s = scenario(1.0, "lloyd");
    let mut r = running(&s, 1);
    // The pose overtakes the clock: the robot waits as lockstep does ...
    msg(&mut r, 0, Topic::Pose(1), &pose(0, 1, 0));
    assert_eq!(r.pacing(), "lockstep");
    hear(&mut r, 5, 0, 0);
    hear(&mut r, 6, 2, 0);
    // ... until the clock says real time: then for its deadline, counted
    // from the pose.
    let out = msg(&mut r, 10, Topic::Clock, &clock(0, false, Vec::new()));
    assert_eq!(wake(&out), Some(at(35)));
    let c = command(&r.handle_vec(at(35), Input::Wake)).expect("at the deadline");
    assert_eq!(c.tick, 0);
}

#[test]
fn real_time_positions_up_to_three_ticks_old_count() {
    let config = super::pace::PaceConfig {
        tuning: tuning(),
        wait: std::time::Duration::from_millis(10),
        every: 1,
        never_forget: false,
    };
    let rt = ClockMsg::new(0, 0.0, 0, Phase::Poses, false);
    let t = super::pace::pace_for(Some(&rt), config);
    assert_eq!(t.name(), "realtime");
    assert!(t.fresh(7, 10));
    assert!(!t.fresh(6, 10));
    assert!(t.fresh(u64::MAX, 0) || !t.fresh(u64::MAX, 0)); // no overflow
    let l = super::pace::pace_for(None, config);
    assert_eq!(l.name(), "lockstep");
    assert!(l.fresh(10, 10));
    assert!(!l.fresh(9, 10));
}

#[test]
fn real_time_first_tick_waits_on_for_a_certified_cell() {
    let (mut r, _) = realtime_robot(0);
    hear(&mut r, 5, 0, 0);
    // Robot 2 unheard: the cell [1, 3] × [0, 1] is not certified by the
    // start watch, so the deadline brings no command ...
    let out = r.handle_vec(at(35), Input::Wake);
    assert!(command(&out).is_none());
    assert_eq!(wake(&out), Some(at(0) + tuning().first_cell_patience));
    // ... and robot 2's position, when it comes, does.
    let c = command(&hear(&mut r, 50, 2, 0)).expect("certified now");
    assert!(c.certified);
    assert_eq!(c.neighbors, vec![0, 2]);
}

#[test]
fn real_time_first_tick_waits_no_longer_than_its_patience_then_widens() {
    let (mut r, _) = realtime_robot(0);
    assert!(command(&r.handle_vec(at(35), Input::Wake)).is_none());
    let out = r.handle_vec(at(0) + tuning().first_cell_patience, Input::Wake);
    let c = command(&out).expect("the patience is over");
    assert!(!c.certified, "alone, it cannot certify its cell");
    // Widened at once, not tuning().grow_after ticks later: to the whole arena
    // from (1.5, 0.5), 2 · √(1.5² + 0.5²).
    let required = 2.0 * (1.5f64.hypot(0.5));
    let radius = r.watch_radius().unwrap();
    assert!(
        (radius - tuning().grow * required).abs() < 1e-12,
        "{radius}"
    );
}

#[test]
fn real_time_widens_the_watch_only_after_three_short_cells_in_a_row() {
    // Tick 0 certified (both neighbours heard), which narrows the watch.
    // Every robot publishes every tick, so each tick waits for both.
    let mut r = robot_every(1);
    msg(&mut r, 0, Topic::Clock, &clock(0, false, Vec::new()));
    msg(&mut r, 0, Topic::Pose(1), &pose(0, 1, 0));
    hear(&mut r, 1, 0, 0);
    hear(&mut r, 2, 2, 0);
    assert!(
        command(&r.handle_vec(at(35), Input::Wake))
            .unwrap()
            .certified
    );
    let narrowed = r.watch_radius().unwrap();
    // Then the neighbours fall silent: their positions count for three
    // ticks, and from tick 4 on the cell is short. The deadline is never
    // waited past, and the watch grows at the third short tick.
    let mut radius = Vec::new();
    for k in 1..=3 + tuning().grow_after as u64 {
        let t = 100 * k;
        msg(&mut r, t, Topic::Clock, &clock(k, false, Vec::new()));
        let out = msg(&mut r, t, Topic::Pose(1), &pose(k, 1, 0));
        let deadline = wake(&out).unwrap();
        assert_eq!(deadline, at(t + 35));
        let c = command(&r.handle_vec(deadline, Input::Wake)).unwrap();
        assert_eq!(c.certified, k <= 3, "tick {k}");
        radius.push(r.watch_radius().unwrap());
    }
    let required = 2.0 * (1.5f64.hypot(0.5));
    assert!(radius[..5].iter().all(|r| *r == narrowed), "{radius:?}");
    assert!(
        (radius[5] - tuning().grow * required).abs() < 1e-12,
        "{radius:?}"
    );
}

/// The lockstep robot with its cell of tick 0 certified (it heard both
/// neighbours).
fn certified_at_tick_0() -> RobotNode {
    let mut r = lockstep_robot();
    msg(&mut r, 0, Topic::Pose(1), &pose(0, 1, 0));
    hear(&mut r, 0, 0, 0);
    assert!(command(&hear(&mut r, 0, 2, 0)).unwrap().certified);
    r
}

#[test]
fn the_first_certified_cell_narrows_the_watch_at_once() {
    let r = certified_at_tick_0();
    // Its cell [1, 2] × [0, 1] asks for 2 · √(0.5² + 0.5²).
    let required = 2.0 * 0.5f64.hypot(0.5);
    let now = r.watch_radius().unwrap();
    assert!((now - tuning().shrink_to * required).abs() < 1e-12, "{now}");
}

#[test]
fn a_robot_moving_away_keeps_its_last_cells_neighbours_in_its_watch() {
    // Certified at 1.5 m with neighbours at 0.5 m and 2.5 m, the watch
    // narrows to 1.15 · √2 ≈ 1.63 m. A pose at 0.8 m puts neighbour 2 at
    // 1.7 m: the watch keeps it, at 1.1 times that, rather than letting go
    // of its cell before the next cell is computed.
    let mut r = certified_at_tick_0();
    let narrowed = r.watch_radius().unwrap();
    let moved = Message::Pose(PoseMsg::new(1, 0.1, [0.8, 0.5, 0.0], 0));
    msg(&mut r, 100, Topic::Pose(1), &moved);
    let point = r.robot().and_then(|r| r.point()).unwrap();
    let reach = tuning().keep_neighbours * (coverage_geometry::Vec2::new(X[2], 0.5) - point).norm();
    let radius = r.watch_radius().unwrap();
    assert!(reach > narrowed, "the test must move it beyond its watch");
    assert!(
        (radius - reach).abs() < 1e-12,
        "{radius} for a reach of {reach}"
    );
    assert!(r.robot().unwrap().hood.watch.block().contains(&cell_of(2)));
}

#[test]
fn real_time_takes_every_message_of_a_tick_twice_as_once() {
    // `--transport udp` puts two copies of each clock, pose and command.
    let mut once = robot_every(1);
    let mut twice = robot_every(1);
    for k in 0..4u64 {
        let ms = 100 * k;
        let mut commands = Vec::new();
        for (r, copies) in [(&mut once, 1), (&mut twice, 2)] {
            for _ in 0..copies {
                msg(r, ms, Topic::Clock, &clock(k, false, Vec::new()));
            }
            let mut out = Vec::new();
            for _ in 0..copies {
                out.extend(msg(r, ms, Topic::Pose(1), &pose(k, 1, 0)));
            }
            hear(r, ms + 1, 0, k);
            out.extend(hear(r, ms + 2, 2, k));
            if command(&out).is_none() {
                let deadline = wake(&out).expect("a deadline");
                out.extend(r.handle_vec(deadline, Input::Wake));
            }
            commands.push(command(&out).map(|c| (c.tick, c.u)));
        }
        assert!(commands[0].is_some(), "tick {k}: no command");
        assert_eq!(commands[0], commands[1], "tick {k}");
    }
}
