use coverage_wire::*;
use proptest::prelude::*;

fn samples() -> Vec<Message> {
    vec![
        Message::Clock(
            ClockMsg::new(7, 0.231, 2, Phase::Recount, true)
                .with_occupancy(vec![1, 0, 2])
                .with_members([4, 0, 9, 4]),
        ),
        Message::Pose(PoseMsg::new(7, 0.231, [0.1, -0.2, 1.5], 0)),
        Message::Position(PositionMsg::new(3, 7, [0.4, 0.5])),
        Message::W(WMsg::new(3, 7, [1e-3, -2e-3])),
        Message::Terms(TermsMsg::new(
            3,
            7,
            [2e-3, -4e-3],
            vec![
                NeighbourTerm::new(1, [0.01, -0.02]),
                NeighbourTerm::new(5, [0.0, 3e-4]),
            ],
        )),
        Message::Command(CommandMsg::new(
            3,
            7,
            WireCommand::Unicycle {
                v: 0.1,
                omega: -0.3,
            },
            [0.2, 0.1],
            [0.25, 0.1],
            0.01,
            0.5,
            0,
            true,
            0.42,
            120,
            vec![1, 2, 5],
            NetStats::new(6, 5, 1000, 800, 0),
            2,
        )),
        Message::Hello(HelloMsg::new(9, Some([0.0, 0.0, 0.0]))),
        Message::Claim(ClaimMsg::new(4)),
        Message::Density(DensityMsg::from(&update())),
        Message::Edit(EditMsg::new(1, 0.5, &update().bumps)),
        Message::View(ViewMsg::new(
            7,
            0.231,
            120,
            1,
            0.8,
            0.05,
            vec![ViewRobot::new(
                3,
                [0.1, 0.2, 0.3],
                [0.15, 0.2],
                [0.0, 0.1],
                1,
                0,
            )],
            vec![vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]],
        )),
    ]
}

fn update() -> coverage_density::DensityUpdate {
    let mut bumps = coverage_density::Density::paper().bumps;
    bumps[0].orbit = Some(coverage_density::Orbit {
        radius: 0.1,
        period: 3.0,
        phase: 0.2,
    });
    coverage_density::DensityUpdate {
        version: 3,
        start: 1.5,
        duration: 0.5,
        bumps,
    }
}

#[test]
fn density_updates_cross_the_wire_unchanged() {
    let u = update();
    let Message::Density(d) = decode(&encode(&Message::Density(DensityMsg::from(&u)))).unwrap()
    else {
        panic!("not a density message");
    };
    assert_eq!(d.to_update(), u);
    let many = EditMsg::new(0, 0.5, &vec![u.bumps[0]; MAX_BUMPS + 1]);
    assert_eq!(
        decode(&encode(&Message::Edit(many))),
        Err(WireError::TooManyBumps(MAX_BUMPS + 1))
    );
}

#[test]
fn a_clock_names_its_members_in_order_or_is_refused() {
    let c = ClockMsg::new(7, 0.231, 2, Phase::Poses, true).with_members([9, 2, 5, 2]);
    assert_eq!(c.members, vec![2, 5, 9]);
    assert!(c.is_member(5) && !c.is_member(3) && !c.is_member(1000));
    assert_eq!(
        decode(&encode(&Message::Clock(c.clone()))),
        Ok(Message::Clock(c.clone()))
    );
    // Built by hand out of order, or with a repeat: refused by position.
    for (members, at) in [(vec![2, 9, 5], 2), (vec![2, 2], 1), (vec![3, 1], 1)] {
        let mut bad = c.clone();
        bad.members = members;
        assert_eq!(
            decode(&encode(&Message::Clock(bad))),
            Err(WireError::MembersOutOfOrder(at))
        );
    }
}

#[test]
fn a_clock_gives_one_cell_per_member_or_none() {
    let c = ClockMsg::new(7, 0.231, 2, Phase::Poses, false).with_members_in([
        (9, 40),
        (2, 3),
        (5, 17),
        (2, 99),
    ]);
    assert_eq!(c.members, vec![2, 5, 9]);
    assert_eq!(c.member_cells, vec![3, 17, 40]);
    assert_eq!((c.member_cell(9), c.member_cell(4)), (Some(40), None));
    assert_eq!(
        decode(&encode(&Message::Clock(c.clone()))),
        Ok(Message::Clock(c.clone()))
    );
    let mut bad = c.clone();
    bad.member_cells.pop();
    assert_eq!(
        decode(&encode(&Message::Clock(bad))),
        Err(WireError::MemberCells {
            cells: 2,
            members: 3
        })
    );
    let none = ClockMsg::new(7, 0.231, 2, Phase::Poses, false).with_members([1, 2]);
    assert_eq!(none.member_cell(1), None, "a clock without cells");
}

#[test]
fn neighbour_terms_are_bounded_and_addressed() {
    let many = TermsMsg::new(
        3,
        7,
        [0.0, 0.0],
        vec![NeighbourTerm::new(1, [0.0, 0.0]); MAX_TERMS + 1],
    );
    assert_eq!(
        decode(&encode(&Message::Terms(many))),
        Err(WireError::TooManyTerms(MAX_TERMS + 1))
    );
    let nan = TermsMsg::new(
        3,
        7,
        [0.0, 0.0],
        vec![NeighbourTerm::new(1, [f64::NAN, 0.0])],
    );
    assert_eq!(
        decode(&encode(&Message::Terms(nan))),
        Err(WireError::NonFinite)
    );
    let nan_rate = TermsMsg::new(3, 7, [0.0, f64::INFINITY], vec![]);
    assert_eq!(
        decode(&encode(&Message::Terms(nan_rate))),
        Err(WireError::NonFinite)
    );
    let m = TermsMsg::new(3, 7, [0.0, 0.0], vec![NeighbourTerm::new(1, [0.5, -0.5])]);
    assert_eq!(m.term_for(1), [0.5, -0.5]);
    // Not a neighbour of the sender: its cell does not depend on robot 2.
    assert_eq!(m.term_for(2), [0.0, 0.0]);
    // Only on the sender's own neighbourhood key.
    let own = Topic::Neighbourhood(CellKey { x: 0, y: 0 }, 3);
    let other = Topic::Neighbourhood(CellKey { x: 0, y: 0 }, 4);
    assert!(Message::Terms(m.clone()).fits(&own));
    assert!(!Message::Terms(m.clone()).fits(&other));
    assert!(!Message::Terms(m).fits(&Topic::Command(3)));
}

#[test]
fn every_message_round_trips_exactly() {
    for m in samples() {
        assert_eq!(decode(&encode(&m)).unwrap(), m);
    }
}

#[test]
fn truncated_trailing_and_foreign_payloads_are_rejected() {
    for m in samples() {
        let bytes = encode(&m);
        for cut in 0..bytes.len() {
            assert!(
                decode(&bytes[..cut]).is_err(),
                "{m:?} cut at {cut} was accepted"
            );
        }
        let mut longer = bytes.clone();
        longer.push(0);
        assert_eq!(decode(&longer), Err(WireError::Trailing(1)));
    }
    let old = postcard::to_allocvec(&Envelope {
        version: 0,
        message: samples()[0].clone(),
    })
    .unwrap();
    assert_eq!(decode(&old), Err(WireError::Version(0)));
    assert!(matches!(
        decode(&vec![0u8; MAX]),
        Err(WireError::TooLarge(_))
    ));
    let nan = encode(&Message::Position(PositionMsg::new(1, 1, [f64::NAN, 0.0])));
    assert_eq!(decode(&nan), Err(WireError::NonFinite));
}

const MAX: usize = 64 * 1024 + 1;

proptest! {
    #![proptest_config(ProptestConfig { cases: 20000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..200)) {
        let _ = decode(&bytes);
    }

    #[test]
    fn mutated_messages_never_panic(k in any::<prop::sample::Index>(), flips in prop::collection::vec((any::<usize>(), any::<u8>()), 1..6)) {
        let all = samples();
        let mut bytes = encode(k.get(&all));
        for (at, v) in flips {
            let n = bytes.len();
            bytes[at % n] ^= v;
        }
        if let Ok(m) = decode(&bytes) {
            // Whatever decodes is a well-formed message of ours.
            prop_assert_eq!(decode(&encode(&m)).unwrap(), m);
        }
    }
}

#[test]
fn keys_are_built_in_one_place() {
    let k = Keys::new("coverage/run1/");
    assert_eq!(k.pose(3), "coverage/run1/robot/3/pose");
    assert_eq!(k.robot_id(&k.command(12)), Some(12));
    assert_eq!(k.robot_id(&k.alive(5)), Some(5));
    assert_eq!(k.robot_id("coverage/other/robot/1/cmd"), None);
    let g = NeighbourGrid::for_arena([-1.6, 1.6], [-1.0, 1.0], 100);
    let c = g.cell_of([0.0, 0.0]);
    assert_eq!(
        k.neighbourhood(c, 4),
        format!("coverage/run1/nb/{}/{}/4", c.x, c.y)
    );
}

#[test]
fn the_cells_within_a_radius_hold_every_robot_within_it() {
    let g = NeighbourGrid::for_arena([-1.6, 1.6], [-1.0, 1.0], 50);
    for k in 0..500 {
        let f = |a: u32| ((k * 7919 + a * 104729) % 1000) as f64 / 1000.0;
        let p = [-1.6 + 3.2 * f(1), -1.0 + 2.0 * f(2)];
        let r = 0.05 + 1.5 * f(3);
        let cells = g.cells_within(p, r);
        for j in 0..200 {
            let h = |a: u32| ((j * 6271 + a * 3571 + k) % 1000) as f64 / 1000.0;
            let q = [-1.6 + 3.2 * h(1), -1.0 + 2.0 * h(2)];
            if (q[0] - p[0]).hypot(q[1] - p[1]) <= r {
                assert!(
                    cells.contains(&g.cell_of(q)),
                    "{q:?} within {r} of {p:?} but its cell is not watched"
                );
            }
        }
        assert!(cells.len() <= g.len());
    }
}

#[test]
fn the_grid_is_made_for_the_mean_robot_spacing() {
    // 3.2 m × 2 m for 100 robots: one robot per 0.064 m², 0.253 m apart.
    let g = NeighbourGrid::for_arena([-1.6, 1.6], [-1.0, 1.0], 100);
    let spacing = (6.4f64 / 100.0).sqrt();
    assert!((g.spacing() - spacing).abs() < 1e-12, "{}", g.spacing());
    assert!((g.size - spacing).abs() < 1e-12);
    assert_eq!((g.nx, g.ny), (13, 8));
}
