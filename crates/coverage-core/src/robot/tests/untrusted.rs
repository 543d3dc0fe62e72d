//! What arrives is checked against the robot's own state: the run's end,
//! forged and far ticks.

use super::*;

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
    let jump = plausible::pose_jump_ticks(tuning().pose_jump(), 0.1);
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
    let silent = 100 + tuning().world_timeout.as_millis() as u64;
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
    // The world's clock comes before each of its poses.
    msg(&mut r, 0, Topic::Clock, &clock(40, false, Vec::new()));
    msg(&mut r, 1, Topic::Pose(0), &pose(40, 0, 0));
    r.handle_vec(
        Time::ZERO + tuning().world_timeout + Duration::from_millis(2),
        Input::Wake,
    );
    assert_eq!(r.tick(), None, "the world is lost");
    let later = 2000;
    // A forged far pose alone is not taken; the world's own next one is.
    msg(&mut r, later, Topic::Pose(0), &pose(u64::MAX, 0, 0));
    assert_eq!(r.tick(), None);
    msg(
        &mut r,
        later + 1,
        Topic::Clock,
        &clock(41, false, Vec::new()),
    );
    msg(&mut r, later + 1, Topic::Pose(0), &pose(41, 0, 0));
    assert_eq!(r.tick(), Some(41));
    // A world that ran far on while the robot was away is taken on its
    // second pose.
    r.handle_vec(
        at(later + 1) + tuning().world_timeout + Duration::from_millis(2),
        Input::Wake,
    );
    assert_eq!(r.tick(), None);
    msg(
        &mut r,
        later + 3000,
        Topic::Clock,
        &clock(90, false, Vec::new()),
    );
    msg(&mut r, later + 3000, Topic::Pose(0), &pose(90, 0, 0));
    assert_eq!(r.tick(), None);
    msg(
        &mut r,
        later + 3033,
        Topic::Clock,
        &clock(91, false, Vec::new()),
    );
    msg(&mut r, later + 3033, Topic::Pose(0), &pose(91, 0, 0));
    assert_eq!(r.tick(), Some(91));
}

#[test]
fn a_pose_beyond_the_runs_last_tick_is_refused() {
    let s = scenario(10.0, "lloyd"); // 100 ticks
    let mut r = running(&s, 0);
    for forged in [u64::MAX, u64::MAX - 3, 101] {
        msg(&mut r, 1, Topic::Pose(0), &pose(forged, 0, 0));
        assert_eq!(r.tick(), None, "took a pose of tick {forged}");
    }
    assert_eq!(r.rejected().get(&Rejection::FutureTick), Some(&3));
    msg(&mut r, 2, Topic::Pose(0), &pose(0, 0, 0));
    assert_eq!(r.tick(), Some(0));
}

/// A robot that starts while a forged pose is about takes it (it has no
/// tick of its own to judge it by) and then refuses the world's genuine
/// poses as far behind: once that has lasted a second it starts over from
/// the world's pose instead of staying wedged for the rest of the run.
#[test]
fn a_robot_wedged_on_a_forged_tick_starts_over_from_the_worlds_poses() {
    let s = scenario(10.0, "lloyd"); // 100 ticks
    let mut r = running(&s, 0);
    msg(&mut r, 0, Topic::Pose(0), &pose(95, 0, 0));
    assert_eq!(r.tick(), Some(95), "a fresh robot takes its first pose");
    let mut k = 10;
    let mut ms = 100;
    while ms < 1000 {
        msg(&mut r, ms, Topic::Pose(0), &pose(k, 0, 0));
        assert_eq!(
            r.tick(),
            Some(95),
            "took a genuine pose before a second passed"
        );
        k += 1;
        ms += 100;
    }
    assert!(
        r.rejected()
            .get(&Rejection::StaleTick)
            .copied()
            .unwrap_or(0)
            >= 9
    );
    msg(&mut r, 1000, Topic::Pose(0), &pose(k, 0, 0));
    assert_eq!(
        r.tick(),
        Some(k),
        "still wedged after a second of the world's poses"
    );
}

#[test]
fn a_forged_future_position_neither_shadows_the_genuine_one_nor_counts() {
    let mut r = lockstep_robot();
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
fn a_robots_command_carries_what_it_refused_by_reason() {
    let mut r = lockstep_robot();
    msg(&mut r, 2, Topic::Pose(1), &pose(0, 1, 0));
    // Two forged future ticks and one message on a key that is not its
    // sender's.
    hear(&mut r, 3, 0, u64::MAX);
    hear(&mut r, 3, 2, 1000);
    let (_, wrong) = position(2, 0);
    msg(&mut r, 3, Topic::Neighbourhood(cell_of(0), 0), &wrong);
    hear(&mut r, 4, 0, 0);
    let c = command(&hear(&mut r, 5, 2, 0)).expect("everyone heard: the command");
    let why = c.stats.rejections;
    assert_eq!(why.future_tick, 2, "{why:?}");
    assert_eq!(why.wrong_key, 1, "{why:?}");
    assert_eq!(why.total(), c.stats.rejected, "{why:?}");
    assert_eq!(
        why,
        Rejection::tally(r.rejected()),
        "the command carries the robot's own counts"
    );
}

/// A position on robot 0's key of cell, from an id no clock named.
fn forged_in_cell_of_0(id: u32, tick: u64) -> (Topic, Message) {
    (
        Topic::Neighbourhood(cell_of(0), id),
        Message::Position(PositionMsg::new(id, tick, [X[0] + 0.01, 0.5])),
    )
}

#[test]
fn a_position_from_an_id_the_clock_does_not_name_is_refused_and_never_counts() {
    let mut r = lockstep_robot();
    msg(&mut r, 2, Topic::Pose(1), &pose(0, 1, 0));
    // Counted, robot 0's cell would look heard: the robot would compute
    // with a point that is not there and without robot 0.
    for id in [1000, 1001, 3] {
        let (t, m) = forged_in_cell_of_0(id, 0);
        assert!(command(&msg(&mut r, 3, t, &m)).is_none());
    }
    assert!(
        command(&hear(&mut r, 4, 2, 0)).is_none(),
        "robot 0 is still missing"
    );
    let c = command(&hear(&mut r, 5, 0, 0)).expect("the members complete tick 0");
    assert_eq!(c.neighbors, vec![0, 2]);
    assert_eq!(c.stats.rejections.not_member, 3);
    assert_eq!(r.rejected().get(&Rejection::NotMember), Some(&3));
}

#[test]
fn a_position_ahead_of_the_clock_waits_for_the_clock_that_names_its_sender() {
    let mut r = lockstep_robot();
    msg(&mut r, 1, Topic::Pose(1), &pose(0, 1, 0));
    hear(&mut r, 2, 0, 0);
    assert!(command(&hear(&mut r, 3, 2, 0)).is_some());
    // Tick 1's positions may come before its clock: a robot admitted at
    // tick 1 (id 7) and a forged one (id 8) are both held for now.
    for id in [7, 8] {
        let (t, m) = forged_in_cell_of_0(id, 1);
        msg(&mut r, 4, t, &m);
    }
    assert_eq!(r.heard(), vec![0, 2, 7, 8]);
    assert_eq!(r.rejected().get(&Rejection::NotMember), None);
    // Tick 1's clock names 7, not 8: 8 goes, and is refused from now on.
    let c = ClockMsg::new(1, 0.1, 0, Phase::Poses, true)
        .with_occupancy(vec![2, 1, 1])
        .with_members([0, 1, 2, 7]);
    msg(&mut r, 5, Topic::Clock, &Message::Clock(c));
    assert_eq!(r.heard(), vec![0, 2, 7]);
    let (t, m) = forged_in_cell_of_0(8, 1);
    msg(&mut r, 6, t, &m);
    assert_eq!(r.rejected().get(&Rejection::NotMember), Some(&1));
    assert_eq!(r.heard(), vec![0, 2, 7]);
}

#[test]
fn a_forged_far_clock_taken_without_a_pose_keeps_nobody_out_past_the_next_clock() {
    let s = scenario(1.0, "lloyd");
    let mut r = running(&s, 1);
    // No pose yet: no tick to judge a clock by. A forged one names nobody.
    let forged = ClockMsg::new(u64::MAX, 1e9, 0, Phase::Poses, true);
    msg(&mut r, 1, Topic::Clock, &Message::Clock(forged));
    msg(&mut r, 2, Topic::Clock, &clock(0, true, vec![1, 1, 1]));
    msg(&mut r, 3, Topic::Pose(1), &pose(0, 1, 0));
    hear(&mut r, 4, 0, 0);
    let c = command(&hear(&mut r, 5, 2, 0)).expect("the world's clock let the members in");
    assert_eq!(c.neighbors, vec![0, 2]);
    assert_eq!(r.rejected().get(&Rejection::NotMember), None);
}
