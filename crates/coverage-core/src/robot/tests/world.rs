//! The world: losing it, and the density versions it names.

use super::*;

#[test]
fn a_robot_that_hears_nothing_from_the_world_for_a_second_commands_no_motion_and_says_hello_again()
{
    let mut r = lockstep_robot();
    msg(&mut r, 0, Topic::Pose(1), &pose(0, 1, 0));
    hear(&mut r, 0, 0, 0);
    assert!(command(&hear(&mut r, 0, 2, 0)).is_some());
    assert_eq!(r.tick(), Some(0));
    let lost = Time::ZERO + tuning().world_timeout;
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
    let out = r.handle_vec(lost + tuning().hello_period, Input::Wake);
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
    let mut r = lockstep_robot();
    msg(&mut r, 0, Topic::Pose(1), &pose(0, 1, 0));
    hear(&mut r, 0, 0, 0);
    let out = r.handle_vec(Time::ZERO + tuning().world_timeout, Input::Wake);
    assert!(!out
        .iter()
        .any(|o| matches!(o, RobotOutput::Notice(RobotNotice::WorldLost { .. }))));
    assert_eq!(r.tick(), Some(0));
}

#[test]
fn a_real_time_robot_gives_the_world_up_a_second_after_its_pose() {
    let (mut r, out) = realtime_robot(0);
    hear(&mut r, 1, 0, 0);
    hear(&mut r, 2, 2, 0);
    let deadline = wake(&out).unwrap();
    assert!(command(&r.handle_vec(deadline, Input::Wake)).is_some());
    let out = r.handle_vec(Time::ZERO + tuning().world_timeout, Input::Wake);
    assert!(out
        .iter()
        .any(|o| matches!(o, RobotOutput::Notice(RobotNotice::WorldLost { .. }))));
}

#[test]
fn after_losing_the_world_a_real_time_robot_waits_again_for_a_certified_cell() {
    // Its first tick is tick 3 of a run under way.
    let (mut r, _) = realtime_robot(3);
    hear(&mut r, 1, 0, 3);
    hear(&mut r, 2, 2, 3);
    assert!(command(&r.handle_vec(at(35), Input::Wake)).is_some());
    r.handle_vec(Time::ZERO + tuning().world_timeout, Input::Wake);
    // A restarted world's tick 0, every position forgotten: the deadline
    // alone brings no command, the neighbours' positions do.
    let t = 1500;
    msg(&mut r, t, Topic::Clock, &clock(0, false, Vec::new()));
    let out = msg(&mut r, t, Topic::Pose(1), &pose(0, 1, 0));
    let deadline = wake(&out).unwrap();
    assert!(command(&r.handle_vec(deadline, Input::Wake)).is_none());
    hear(&mut r, t + 40, 0, 0);
    let c = command(&hear(&mut r, t + 41, 2, 0)).expect("certified now");
    assert!(c.certified);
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

/// The pose of `tick` naming update `u` (a `Message::Density`) as the
/// version in force, with its digest, as the world's do.
fn pose_naming(tick: u64, id: u32, u: &Message) -> Message {
    let (Message::Density(d), Message::Pose(p)) = (u, pose(tick, id, 0)) else {
        unreachable!()
    };
    let mut p = p.with_density_digest(d.digest());
    p.density_version = d.version;
    Message::Pose(p)
}

#[test]
fn a_pose_naming_a_density_version_the_robot_lacks_is_taken_once_the_world_gave_it() {
    let mut r = lockstep_robot();
    let out = msg(&mut r, 0, Topic::Pose(1), &pose_naming(0, 1, &update(1)));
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
    // Its position goes out at once: its neighbours' cells need it
    // whatever the density.
    assert!(puts(&nets(&out))
        .iter()
        .any(|(_, m)| matches!(m, Message::Position(_))));
    let u = update(1);
    r.handle_vec(at(1), Input::reply(query, &u));
    let out = r.handle_vec(at(1), Input::QueryDone { query });
    assert_eq!(r.density_version(), 1);
    assert!(
        !puts(&nets(&out))
            .iter()
            .any(|(_, m)| matches!(m, Message::Position(_))),
        "the same position sent twice"
    );
    hear(&mut r, 2, 0, 0);
    let c = command(&hear(&mut r, 2, 2, 0)).unwrap();
    assert_eq!(c.status, 0);
}

#[test]
fn a_robot_that_cannot_get_the_density_version_commands_no_motion() {
    let mut r = lockstep_robot();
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
fn density_updates_are_taken_in_version_order_once_a_pose_confirms_them() {
    let s = scenario(1.0, "lloyd");
    let mut r = running(&s, 1);
    msg(&mut r, 0, Topic::Clock, &clock(0, true, vec![1, 1, 1]));
    msg(&mut r, 0, Topic::Density, &update(1));
    assert_eq!(r.density_version(), 0, "offered: no pose named it yet");
    msg(&mut r, 0, Topic::Pose(1), &pose_naming(0, 1, &update(1)));
    assert_eq!(r.density_version(), 1);
    msg(&mut r, 0, Topic::Density, &update(1));
    assert_eq!(r.density_version(), 1, "a repeat changes nothing");
}

#[test]
fn a_forged_density_update_of_the_next_version_is_refused_and_counted() {
    let s = scenario(1.0, "lloyd");
    let mut r = running(&s, 1);
    msg(&mut r, 0, Topic::Clock, &clock(0, true, vec![1, 1, 1]));
    msg(&mut r, 0, Topic::Pose(1), &pose(0, 1, 0));
    // Someone puts a version 1 the world never made; the world's next pose
    // still names version 0: nothing changes.
    let forged = update_at(1, 0.0, 0.1);
    msg(&mut r, 1, Topic::Density, &forged);
    msg(&mut r, 1, Topic::Clock, &clock(1, true, vec![1, 1, 1]));
    msg(&mut r, 1, Topic::Pose(1), &pose(1, 1, 0));
    assert_eq!(r.density_version(), 0);
    // The world's own version 1 comes; its pose names it: the genuine one
    // is taken, the forged one refused and counted.
    msg(&mut r, 2, Topic::Density, &update(1));
    msg(&mut r, 2, Topic::Clock, &clock(2, true, vec![1, 1, 1]));
    msg(&mut r, 2, Topic::Pose(1), &pose_naming(2, 1, &update(1)));
    assert_eq!(r.density_version(), 1);
    let Message::Density(genuine) = update(1) else {
        unreachable!()
    };
    let held = r
        .robot()
        .and_then(|r| r.density.held().updates.last().cloned());
    assert_eq!(held, Some(genuine.to_update()));
    // Refused twice: by the pose of tick 1 (version 0), which did not
    // confirm it, and again when put once more.
    msg(&mut r, 3, Topic::Density, &forged);
    msg(&mut r, 3, Topic::Clock, &clock(3, true, vec![1, 1, 1]));
    msg(&mut r, 3, Topic::Pose(1), &pose_naming(3, 1, &update(1)));
    assert_eq!(r.rejected().get(&Rejection::UnconfirmedDensity), Some(&2));
}

fn update_at(version: u32, start: f64, duration: f64) -> Message {
    let Message::Density(mut d) = update(version) else {
        unreachable!()
    };
    d.start = start;
    d.duration = duration;
    Message::Density(d)
}

/// A lockstep robot at tick 3 whose pose names version 5, with the world's
/// answer to its density query.
fn synced_at_tick_3(answer: &[Message]) -> (RobotNode, Option<coverage_wire::CommandMsg>) {
    let mut r = running(&scenario(1.0, "lloyd"), 1);
    msg(&mut r, 0, Topic::Clock, &clock(3, true, vec![1, 1, 1]));
    let newest = answer
        .iter()
        .find(|m| matches!(m, Message::Density(d) if d.version == 5))
        .expect("the answer holds version 5");
    let out = msg(&mut r, 0, Topic::Pose(1), &pose_naming(3, 1, newest));
    let query = nets(&out)
        .into_iter()
        .find_map(|n| match n {
            Net::Query { query, .. } => Some(*query),
            _ => None,
        })
        .expect("it asks the world");
    for m in answer {
        r.handle_vec(at(1), Input::reply(query, m));
    }
    r.handle_vec(at(1), Input::QueryDone { query });
    hear(&mut r, 2, 0, 3);
    let c = command(&hear(&mut r, 2, 2, 3));
    (r, c)
}

#[test]
fn a_robot_answered_with_the_state_not_the_history_restarts_its_own_from_it() {
    // The world folded versions 1 to 3 away: it answers with 4, over at the
    // pose's 0.3 s, and 5, under way.
    let (r, c) = synced_at_tick_3(&[update_at(5, 0.1, 0.5), update_at(4, 0.0, 0.1)]);
    assert_eq!(r.density_version(), 5);
    assert_eq!(
        c.unwrap().status,
        0,
        "it computes with the version the pose names"
    );
    // An invalid oldest update is refused.
    let (r, c) = synced_at_tick_3(&[update_at(5, 0.1, 0.5), update_at(4, 0.0, 0.0)]);
    assert_eq!(r.density_version(), 0);
    assert_eq!(c.unwrap().status, STATUS_MISSING_DENSITY);
}

#[test]
fn a_robot_whose_oldest_answer_is_not_over_does_not_restart_from_it() {
    // Version 4 is still under way at the pose: the world would have sent
    // the update before it too, so a reply went missing. Restarting from 4
    // would compute with its bumps where the world blends 3 into 4.
    let (r, c) = synced_at_tick_3(&[update_at(5, 0.6, 0.5), update_at(4, 0.25, 0.3)]);
    assert_eq!(r.density_version(), 0);
    assert_eq!(c.unwrap().status, STATUS_MISSING_DENSITY);
}

#[test]
fn a_robot_keeps_only_the_updates_a_later_tick_needs() {
    let s = scenario(5.0, "lloyd");
    let mut r = running(&s, 1);
    msg(&mut r, 0, Topic::Clock, &clock(0, false, Vec::new()));
    let updates: Vec<Message> = (1..=10u32)
        .map(|v| update_at(v, f64::from(v) * 0.1, 0.05))
        .collect();
    for u in &updates {
        msg(&mut r, 0, Topic::Density, u);
    }
    let newest = &updates[9];
    msg(&mut r, 0, Topic::Clock, &clock(1, false, Vec::new()));
    msg(&mut r, 0, Topic::Pose(1), &pose_naming(1, 1, newest));
    assert_eq!(r.density_version(), 10);
    let kept = |r: &RobotNode| r.robot().map(|r| r.density.held().updates.len());
    assert_eq!(kept(&r), Some(10));
    // At 0.72 s versions 1–6 are over and 7 is under way: 6 is the state.
    msg(&mut r, 720, Topic::Clock, &clock(7, false, Vec::new()));
    msg(&mut r, 720, Topic::Pose(1), &pose_naming(7, 1, newest));
    assert_eq!(kept(&r), Some(5), "6, 7, 8, 9 and 10 are kept");
    msg(&mut r, 2000, Topic::Clock, &clock(20, false, Vec::new()));
    msg(&mut r, 2000, Topic::Pose(1), &pose_naming(20, 1, newest));
    assert_eq!(kept(&r), Some(1));
    assert_eq!(r.density_version(), 10);
}

#[test]
fn a_robot_the_clock_no_longer_names_says_hello_again() {
    let mut r = lockstep_robot();
    msg(&mut r, 0, Topic::Pose(1), &pose(0, 1, 0));
    let hello = |out: &[RobotOutput]| {
        puts(&nets(out))
            .into_iter()
            .any(|(t, m)| t == Topic::Hello(1) && matches!(m, Message::Hello(_)))
    };
    // A clock of the robot's own tick that names it: nothing to say.
    assert!(!hello(&msg(
        &mut r,
        1,
        Topic::Clock,
        &clock(0, true, vec![1, 1, 1])
    )));
    // The world dropped it (it fell silent): the next tick's clock names
    // robots 0 and 2 only, and it asks to take part again, once per hello
    // period.
    let without = |tick| {
        let c = ClockMsg::new(tick, tick as f64 * 0.1, 0, Phase::Poses, true)
            .with_members([0, 2])
            .with_occupancy(vec![1, 0, 1]);
        Message::Clock(c)
    };
    assert!(hello(&msg(&mut r, 2, Topic::Clock, &without(1))));
    assert!(!hello(&msg(&mut r, 3, Topic::Clock, &without(2))));
    let later = 3 + tuning().hello_period.as_millis() as u64;
    assert!(hello(&msg(&mut r, later, Topic::Clock, &without(2))));
}

#[test]
fn a_forged_pose_ahead_of_the_clock_never_shadows_the_genuine_ones() {
    let mut r = lockstep_robot();
    msg(&mut r, 0, Topic::Clock, &clock(0, true, vec![1, 1, 1]));
    msg(&mut r, 0, Topic::Pose(1), &pose(0, 1, 0));
    // 8 ticks ahead, inside the pose jump (2 s of 0.1 s ticks): held, not
    // taken.
    msg(&mut r, 1, Topic::Pose(1), &pose(8, 1, 0));
    assert_eq!(r.tick(), Some(0));
    hear(&mut r, 2, 0, 0);
    assert!(command(&hear(&mut r, 2, 2, 0)).is_some());
    msg(&mut r, 3, Topic::Clock, &clock(1, true, vec![1, 1, 1]));
    msg(&mut r, 3, Topic::Pose(1), &pose(1, 1, 0));
    assert_eq!(r.tick(), Some(1), "the genuine pose of the clock's tick");
}

#[test]
fn a_forged_next_pose_while_lockstep_computes_its_tick_waits_for_the_command() {
    let mut r = lockstep_robot();
    msg(&mut r, 0, Topic::Clock, &clock(0, true, vec![1, 1, 1]));
    msg(&mut r, 0, Topic::Pose(1), &pose(0, 1, 0));
    hear(&mut r, 1, 0, 0);
    // A forged pose of tick 1 while robot 2's position is still awaited:
    // the world waits for the command of tick 0, so it is held.
    let out = msg(&mut r, 1, Topic::Pose(1), &pose(1, 1, 0));
    assert!(command(&out).is_none());
    assert_eq!(r.tick(), Some(0), "still computing tick 0");
    // The tick completes: its command goes out, then the held pose is taken.
    let out = hear(&mut r, 2, 2, 0);
    assert_eq!(command(&out).map(|c| c.tick), Some(0));
    assert_eq!(r.tick(), Some(1));
}

#[test]
fn a_next_pose_after_a_clock_of_the_world_moving_on_is_taken_at_once() {
    let mut r = lockstep_robot();
    msg(&mut r, 0, Topic::Clock, &clock(0, true, vec![1, 1, 1]));
    msg(&mut r, 0, Topic::Pose(1), &pose(0, 1, 0));
    // The world gave up on tick 0 (its clock of tick 1 names the robot):
    // the pose of tick 1 is taken while tick 0 still waits.
    msg(&mut r, 1, Topic::Clock, &clock(1, true, vec![1, 1, 1]));
    msg(&mut r, 1, Topic::Pose(1), &pose(1, 1, 0));
    assert_eq!(r.tick(), Some(1));
}

#[test]
fn a_clock_of_the_other_policy_from_a_world_the_robot_follows_is_refused() {
    let (mut r, _) = realtime_robot(4);
    assert_eq!(r.pacing(), "realtime");
    for tick in [4, 5] {
        msg(
            &mut r,
            1,
            Topic::Clock,
            &clock(tick, true, vec![200, 200, 200]),
        );
        assert_eq!(r.pacing(), "realtime", "a forged lockstep clock of {tick}");
    }
    assert_eq!(r.rejected().get(&Rejection::ConflictingClock), Some(&2));
}

#[test]
fn a_clock_of_the_other_policy_taken_between_two_worlds_does_not_capture_the_robot() {
    let (mut r, _) = realtime_robot(4);
    hear(&mut r, 1, 0, 4);
    hear(&mut r, 2, 2, 4);
    r.handle_vec(Time::ZERO + tuning().world_timeout, Input::Wake);
    // The world lost, a forged lockstep clock comes first; then the
    // stalled world's own pose and real-time clock.
    let t = 1500;
    msg(&mut r, t, Topic::Clock, &clock(5, true, vec![1, 1, 1]));
    assert_eq!(r.pacing(), "lockstep", "nothing tells it forged yet");
    msg(&mut r, t + 10, Topic::Pose(1), &pose(5, 1, 0));
    msg(&mut r, t + 20, Topic::Clock, &clock(6, false, Vec::new()));
    assert_eq!(r.pacing(), "realtime", "the world's clock, with a pose");
    // Settled now: another forged lockstep clock is refused.
    msg(&mut r, t + 30, Topic::Clock, &clock(6, true, vec![1, 1, 1]));
    assert_eq!(r.pacing(), "realtime");
    assert_eq!(r.rejected().get(&Rejection::ConflictingClock), Some(&1));
}

#[test]
fn a_forged_clock_of_the_other_policy_before_the_first_pose_does_not_capture_the_robot() {
    let mut r = running(&scenario(1.0, "lloyd"), 1);
    msg(&mut r, 0, Topic::Clock, &clock(1, false, Vec::new()));
    msg(&mut r, 10, Topic::Clock, &clock(2, true, vec![1, 1, 1]));
    assert_eq!(r.pacing(), "lockstep", "nothing tells it forged yet");
    msg(&mut r, 20, Topic::Pose(1), &pose(2, 1, 0));
    msg(&mut r, 30, Topic::Clock, &clock(2, false, Vec::new()));
    assert_eq!(r.pacing(), "realtime", "the world's clock, with a pose");
    msg(&mut r, 40, Topic::Clock, &clock(3, true, vec![1, 1, 1]));
    assert_eq!(r.pacing(), "realtime");
    assert_eq!(r.rejected().get(&Rejection::ConflictingClock), Some(&1));
}
