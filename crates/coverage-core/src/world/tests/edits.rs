//! Operator edits: versions, replacement, bounded history.

use super::*;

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

#[test]
fn an_edit_from_the_network_needs_the_worlds_leave_and_its_own_view_does_not() {
    let mut w = WorldCore::new(WorldConfig {
        scenario: scenario(1.0, "lloyd"),
        expect: None,
        start_timeout: Duration::from_secs(10),
        clocking: Clocking::Lockstep(LockstepClock {
            tick_timeout: Duration::from_secs(2),
            pace: None,
        }),
        edits_from_network: false,
    });
    w.handle_vec(at(0), Input::Start);
    for id in 0..3 {
        arrive(&mut w, 1, id, None);
    }
    msg(&mut w, 2, Topic::Edit, &edit());
    assert_eq!(
        w.rejected().get(&crate::Rejection::EditWithoutAuthority),
        Some(&1)
    );
    let Message::Edit(e) = edit() else {
        unreachable!()
    };
    w.handle_vec(at(2), Input::OperatorEdit(e));
    for id in 0..3 {
        answer(&mut w, 3, id, 0, [0.0, 0.0]);
    }
    let out = w.handle_vec(at(3), Input::Wake);
    assert!(
        out.iter()
            .any(|o| matches!(o, WorldOutput::Notice(WorldNotice::Scheduled { .. }))),
        "the view's edit is scheduled"
    );
}
