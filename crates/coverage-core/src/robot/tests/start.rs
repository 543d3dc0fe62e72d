//! Starting: subscriptions, the id check, hello, `--id auto` claims; and
//! what the robot answers on its own key.

use super::*;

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
    assert_eq!(r.watch_radius(), Some(tuning().start_radius));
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
        t += tuning().hello_period.as_millis() as u64;
        let out = r.handle_vec(at(t), Input::Wake);
        assert!(puts(&nets(&out))
            .iter()
            .any(|(topic, _)| *topic == Topic::Hello(0)));
    }
    msg(&mut r, t + 1, Topic::Pose(0), &pose(0, 0, 0));
    let out = r.handle_vec(
        at(t + 1 + tuning().hello_period.as_millis() as u64),
        Input::Wake,
    );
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
    let out = r.handle_vec(retry, Input::reply(q, &granted));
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
    assert!(t.since(at(0)) >= tuning().claim_timeout);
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
