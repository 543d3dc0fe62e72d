//! Random and degenerate configurations through the whole per-robot step
//! (cell, integrals, every law, with and without safety): no panic, every
//! output finite. Coincident and collinear robots, N = 1 and 2, robots on
//! and outside the walls (projected), huge and tiny coordinates.

use coverage_dynamics::Pose;
use coverage_geometry::Vec2;
use coverage_laws::{Heard, LawKind, LawParams, SafetyParams};
use coverage_robot::RobotBrain;
use coverage_scenario::Scenario;
use proptest::prelude::*;

fn scenario(safety: bool) -> Scenario {
    let mut s =
        Scenario::from_toml(include_str!("../../../configs/moving.toml"), "moving").unwrap();
    if safety {
        s.safety = Some(SafetyParams {
            safety_distance: 0.15,
            gamma: 5.0,
            wall_margin: 0.06,
            wall_gamma: 2.0,
            max_speed: Some(0.2),
            range: 3.0,
        });
    }
    s
}

fn point() -> impl Strategy<Value = Vec2> {
    prop_oneof![
        6 => (-1.6f64..1.6, -1.0f64..1.0).prop_map(|(x, y)| Vec2::new(x, y)),
        1 => (-5.0f64..5.0, -5.0f64..5.0).prop_map(|(x, y)| Vec2::new(x, y)),
        1 => (-1.6f64..1.6).prop_map(|x| Vec2::new(x, 0.3)),
        1 => Just(Vec2::new(1.6, 1.0)),
        1 => Just(Vec2::new(0.0, 0.0)),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn every_output_is_finite(pts in prop::collection::vec(point(), 1..9), law in 0usize..LawKind::ALL.len(), safety in any::<bool>(), t in 0.0f64..100.0, dup in any::<bool>()) {
        let mut pts = pts;
        if dup && pts.len() > 1 {
            pts[1] = pts[0];
        }
        let s = scenario(safety);
        let kind = LawKind::ALL[law];
        let mut brain = RobotBrain::new(0, &s, LawParams { kind, ..s.law });
        let known: Vec<(u32, Vec2)> = pts[1..].iter().enumerate().map(|(i, p)| (i as u32 + 1, *p)).collect();
        let obs = brain.observe(pts[0], &known, f64::INFINITY, &s.density, t);
        prop_assert!(obs.is_ok(), "{obs:?}");
        let g = brain.integrals();
        for v in [g.mass, g.centroid.x, g.centroid.y, g.mass_rate, g.dg_dt.x, g.dg_dt.y, g.j, g.h] {
            prop_assert!(v.is_finite());
        }
        prop_assert!(g.dg_dx_self.iter().all(|v| v.is_finite()));
        prop_assert!(g.dg_dx_neighbors.iter().all(|(_, m)| m.iter().all(|v| v.is_finite())));
        let ws: Vec<Heard> = known.iter().map(|(j, _)| Heard::new(*j, Vec2::new(0.01, -0.02)).with_rate(Vec2::new(-0.03, 0.04))).collect();
        let d = brain.decide(Pose { x: pts[0].x, y: pts[0].y, theta: 0.3 }, &ws);
        prop_assert!(d.u.x.is_finite() && d.u.y.is_finite() && d.delta.is_finite() && d.nominal.x.is_finite());
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, failure_persistence: None, ..ProptestConfig::default() })]

    /// Lloyd's law integrates only what it reads (mass, centroid, `J_i`,
    /// `H_i`): the same bits as the full integration another law's robot
    /// makes of the same cell, with the rates and derivatives left zero.
    #[test]
    fn lloyd_integrates_its_centroid_as_the_full_integration_does(pts in prop::collection::vec(point(), 1..9), t in 0.0f64..100.0) {
        let s = scenario(false);
        let known: Vec<(u32, Vec2)> = pts[1..].iter().enumerate().map(|(i, p)| (i as u32 + 1, *p)).collect();
        let mut lloyd = RobotBrain::new(0, &s, LawParams { kind: LawKind::Lloyd, ..s.law });
        let mut full = RobotBrain::new(0, &s, LawParams { kind: LawKind::MinEnergy, ..s.law });
        lloyd.observe(pts[0], &known, f64::INFINITY, &s.density, t).unwrap();
        full.observe(pts[0], &known, f64::INFINITY, &s.density, t).unwrap();
        let (a, b) = (lloyd.integrals(), full.integrals());
        let bits = |g: &coverage_integrals::CellIntegrals| {
            [g.mass, g.centroid.x, g.centroid.y, g.j, g.h].map(f64::to_bits)
        };
        prop_assert_eq!(bits(a), bits(b));
        prop_assert_eq!((a.empty, a.has_tie), (b.empty, b.has_tie));
        prop_assert_eq!(a.mass_rate, 0.0);
        prop_assert_eq!(a.dg_dt, Vec2::zeros());
        prop_assert!(a.dg_dx_neighbors.is_empty());
    }
}
