//! Who is in: hellos, joins, claimed ids, places.

use super::*;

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
    let later = 5 + crate::world::membership::CLAIM_TTL.as_millis() as u64;
    assert_eq!(grant(&mut w, 4, later), Some(0), "both claims expired");
    assert_eq!(grant(&mut w, 5, later), Some(1));
}

#[test]
fn a_flood_of_claims_is_capped() {
    let mut w = lockstep(scenario(1.0, "lloyd"));
    w.handle_vec(at(0), Input::Start);
    let granted = (0..crate::world::membership::MAX_PENDING_CLAIMS as u64 + 10)
        .filter(|q| grant(&mut w, *q, 1).is_some())
        .count();
    // Claims are granted from the ids the swarm admits, and no more.
    let limit = crate::world::id_limit(w.scenario().robot_count()) as usize;
    assert_eq!(
        granted,
        limit.min(crate::world::membership::MAX_PENDING_CLAIMS)
    );
}

#[test]
fn ids_the_swarm_does_not_admit_are_refused_and_counted() {
    let mut w = lockstep(scenario(1.0, "lloyd"));
    w.handle_vec(at(0), Input::Start);
    let limit = crate::world::id_limit(w.scenario().robot_count());
    arrive(&mut w, 1, limit - 1, None);
    arrive(&mut w, 1, limit, None);
    let refused = w.rejected().get(&crate::Rejection::UnknownId).copied();
    assert_eq!(refused, Some(2), "its token and its hello");
    w.handle_vec(at(10_001), Input::Wake); // starts with those present
    let ids: Vec<u32> = w.members().map(|m| m.0).collect();
    assert!(
        ids.contains(&(limit - 1)) && !ids.contains(&limit),
        "{ids:?}"
    );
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
    let count = |w: &WorldCore| {
        let r = w.rejected();
        r.get(&crate::Rejection::TooMany).copied().unwrap_or(0)
            + r.get(&crate::Rejection::UnknownId).copied().unwrap_or(0)
    };
    let before = count(&w);
    for id in 1..=(2 * coverage_scenario::MAX_ROBOTS as u32 + 5) {
        msg(
            &mut w,
            3,
            Topic::Hello(id),
            &Message::Hello(HelloMsg::new(id, None)),
        );
    }
    let after = count(&w);
    assert!(after >= before + 5, "the flood of hellos was kept");
}

/// The clock put in `out`, if any.
fn clock_of(out: &[WorldOutput]) -> Option<coverage_wire::ClockMsg> {
    puts(&world_nets(out))
        .into_iter()
        .find_map(|(t, m)| match (t, m) {
            (Topic::Clock, Message::Clock(c)) => Some(c.clone()),
            _ => None,
        })
}

#[test]
fn a_member_that_never_answers_costs_one_tick_timeout_then_is_dropped() {
    let mut w = lockstep(scenario(10.0, "lloyd"));
    w.handle_vec(at(0), Input::Start);
    for id in 0..3 {
        arrive(&mut w, 1, id, None);
    }
    answer(&mut w, 2, 0, 0, [0.0, 0.0]);
    answer(&mut w, 2, 1, 0, [0.0, 0.0]);
    // Robot 2 holds its token and never answers: tick 0 waits its timeout.
    let out = w.handle_vec(at(1 + 2000), Input::Wake);
    assert_eq!(stepped(&out)[0].late, 1);
    let mut ms = 1 + 2000;
    let mut dropped_at = None;
    for k in 1..40u64 {
        let out = w.handle_vec(at(ms), Input::Wake);
        if out
            .iter()
            .any(|o| matches!(o, WorldOutput::Notice(WorldNotice::Dropped { id: 2, .. })))
        {
            dropped_at = Some(k);
        }
        let c = clock_of(&out).expect("tick k begins");
        assert_eq!(c.tick, k);
        let counted: u16 = c.occupancy.iter().sum();
        assert_eq!(counted, 2, "tick {k}: nobody waits for robot 2's position");
        assert_eq!(c.is_member(2), dropped_at.is_none());
        answer(&mut w, ms, 0, k, [0.0, 0.0]);
        let out = answer(&mut w, ms, 1, k, [0.0, 0.0]);
        let s = stepped(&out);
        assert_eq!(s.len(), 1, "tick {k} steps without waiting for robot 2");
        assert!(
            !out.iter()
                .any(|o| matches!(o, WorldOutput::Notice(WorldNotice::NoAnswer { id: 2, .. }))),
            "its silence is said once"
        );
        ms += 100;
    }
    // Dropped once both MEMBER_TIMEOUT and MEMBER_TIMEOUT_TICKS passed.
    assert_eq!(dropped_at, Some(MEMBER_TIMEOUT_TICKS));
    assert!(w.failures().iter().any(|f| f.id == 2));
    // Its hello (the robot asks again when a clock no longer names it)
    // brings it back at the next tick.
    arrive(&mut w, ms, 2, None);
    let out = w.handle_vec(at(ms), Input::Wake);
    assert!(out
        .iter()
        .any(|o| matches!(o, WorldOutput::Notice(WorldNotice::Joined { id: 2, .. }))));
}

#[test]
fn a_robot_that_joins_a_run_under_way_is_waited_for_once_it_answers() {
    let (mut w, _) = started();
    for id in 0..3 {
        answer(&mut w, 2, id, 0, [0.0, 0.0]);
    }
    // Robot 7 holds its token and says hello, and never answers.
    arrive(&mut w, 2, 7, None);
    let out = w.handle_vec(at(3), Input::Wake);
    let c = clock_of(&out).unwrap();
    assert!(c.is_member(7));
    assert_eq!(c.occupancy.iter().sum::<u16>(), 3, "nobody waits for it");
    for id in 0..2 {
        answer(&mut w, 3, id, 1, [0.0, 0.0]);
    }
    let out = answer(&mut w, 3, 2, 1, [0.0, 0.0]);
    assert_eq!(stepped(&out).len(), 1, "tick 1 steps without robot 7");
    // Its first command, even one of a tick already stepped, earns its
    // place: it is waited for from then on.
    let out = w.handle_vec(at(4), Input::Wake);
    assert_eq!(clock_of(&out).map(|c| c.tick), Some(2));
    answer(&mut w, 4, 7, 1, [0.0, 0.0]);
    for id in 0..3 {
        answer(&mut w, 4, id, 2, [0.0, 0.0]);
    }
    assert!(stepped(&answer(&mut w, 4, 7, 2, [0.0, 0.0])).len() == 1);
    let out = w.handle_vec(at(5), Input::Wake);
    let c = clock_of(&out).unwrap();
    assert_eq!(c.occupancy.iter().sum::<u16>(), 4);
    for id in 0..3 {
        assert!(stepped(&answer(&mut w, 5, id, 3, [0.0, 0.0])).is_empty());
    }
    assert_eq!(stepped(&answer(&mut w, 5, 7, 3, [0.0, 0.0])).len(), 1);
}

#[test]
fn a_silent_member_that_answers_the_tick_awaited_is_waited_for_again() {
    let (mut w, _) = started();
    answer(&mut w, 2, 0, 0, [0.0, 0.0]);
    answer(&mut w, 2, 1, 0, [0.0, 0.0]);
    w.handle_vec(at(2001), Input::Wake); // tick 0 times out
    let out = w.handle_vec(at(2001), Input::Wake);
    assert_eq!(clock_of(&out).map(|c| c.tick), Some(1));
    // Robot 2 is back and answers tick 1 first: now it is waited for.
    answer(&mut w, 2002, 2, 1, [0.0, 0.0]);
    answer(&mut w, 2002, 0, 1, [0.0, 0.0]);
    assert!(stepped(&answer(&mut w, 2002, 1, 1, [0.0, 0.0])).len() == 1);
    let out = w.handle_vec(at(2002), Input::Wake);
    let c = clock_of(&out).unwrap();
    assert_eq!(c.occupancy.iter().sum::<u16>(), 3);
    answer(&mut w, 2003, 0, 2, [0.0, 0.0]);
    let out = answer(&mut w, 2003, 1, 2, [0.0, 0.0]);
    assert!(stepped(&out).is_empty(), "tick 2 waits for robot 2 again");
}

/// The clock names every member and its grid cell: at the most robots a
/// scenario accepts, on the paper's arena, with a robot or so per cell, it
/// still fits one payload (about 50 KB of the 64 KB a decoder takes); with
/// every id a world admits it fits only without the cells.
#[test]
fn a_clock_of_the_most_robots_a_scenario_accepts_fits_one_payload() {
    use coverage_wire::{encode, ClockMsg, NeighbourGrid, Phase, MAX_PAYLOAD};
    let n = coverage_scenario::MAX_ROBOTS;
    let grid = NeighbourGrid::for_arena([-1.6, 1.6], [-1.0, 1.0], n);
    let cells = grid.len() as u32;
    let c = ClockMsg::new(1 << 40, 1e6, 1000, Phase::Poses, true)
        .with_members_in((0..n as u32).map(|id| (id, cells - 1 - id % cells)))
        .with_occupancy(vec![2; grid.len()]);
    let bytes = encode(&Message::Clock(c)).len();
    assert!(bytes <= MAX_PAYLOAD, "{bytes} bytes for {n} members");
    assert!(
        bytes > MAX_PAYLOAD / 2,
        "{bytes}: the members and cells are in it"
    );
    // With every id a world admits (claims past the scenario's), the cells
    // would not fit: the world's clock goes without them, and fits.
    let most = crate::world::id_limit(n);
    let c = ClockMsg::new(1 << 40, 1e6, 1000, Phase::Poses, true)
        .with_members(0..most)
        .with_occupancy(vec![2; grid.len()]);
    let bytes = encode(&Message::Clock(c.clone())).len();
    assert!(bytes <= MAX_PAYLOAD, "{bytes} bytes for {most} members");
    let with = c.with_members_in((0..most).map(|id| (id, id % cells)));
    assert!(encode(&Message::Clock(with)).len() > MAX_PAYLOAD);
}

#[test]
fn a_robot_gone_before_the_start_is_not_waited_for() {
    let mut w = lockstep(scenario(1.0, "lloyd"));
    w.handle_vec(at(0), Input::Start);
    arrive(&mut w, 1, 0, None);
    arrive(&mut w, 1, 1, None);
    // Robot 2 is alive, says nothing, and dies: the world starts with two.
    w.handle_vec(
        at(2),
        Input::Token {
            topic: Topic::Alive(2),
            alive: true,
        },
    );
    let out = lose(&mut w, 3, 2);
    let began = observed(&out);
    assert_eq!(began.len(), 1, "started at once, not at the timeout");
    assert_eq!(began[0].ids, [0, 1]);
    // One that comes and goes twice is waited for less once, not twice.
    let mut w = lockstep(scenario(1.0, "lloyd"));
    w.handle_vec(at(0), Input::Start);
    arrive(&mut w, 1, 0, None);
    for ms in [2, 4] {
        w.handle_vec(
            at(ms),
            Input::Token {
                topic: Topic::Alive(2),
                alive: true,
            },
        );
        assert!(
            observed(&lose(&mut w, ms + 1, 2)).is_empty(),
            "still waits for robot 1"
        );
    }
    assert_eq!(observed(&arrive(&mut w, 6, 1, None))[0].ids, [0, 1]);
    // A robot never seen alive lowers nothing.
    let mut w = lockstep(scenario(1.0, "lloyd"));
    w.handle_vec(at(0), Input::Start);
    arrive(&mut w, 1, 0, None);
    arrive(&mut w, 1, 1, None);
    assert!(observed(&lose(&mut w, 3, 2)).is_empty());
}
