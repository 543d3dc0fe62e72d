//! clarabel's solution of eq. (18) and (19) against the closed forms.

use coverage_laws::{min_energy_closed_form, CoverageQp, QpLayout, QpStatus, Vec2};
use proptest::prelude::*;

/// Required agreement with the closed form, relative to the size of `u`
/// and of the scaled slack `√w δ` (the variables the QP weighs alike). The
/// solve is scaled to the distance of the constraint from the origin, so
/// the bound is relative at every size, `b ≈ 0` included.
const AGREEMENT: f64 = 1e-7;
/// An absolute floor under [`AGREEMENT`] (m/s), for solutions that are
/// exactly 0: where the constraint is inactive or passes through the origin
/// the interior-point method stops a little off 0, in proportion to its
/// tolerance. 10 nm/s is far below any speed a robot can act on.
const FLOOR: f64 = 1e-8;

/// How far inside the speed cone the unconstrained optimum must lie for the
/// cone to leave it alone within [`AGREEMENT`].
const CONE_MARGIN: f64 = 0.01;

fn tolerance(size: f64) -> f64 {
    AGREEMENT * size + FLOOR
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn eq18_matches_its_closed_form(ax in -3.0f64..3.0, ay in -3.0f64..3.0, b in -2.0f64..2.0, logw in -2.0f64..3.0) {
        let w = 10f64.powf(logw);
        let mut qp = CoverageQp::new(QpLayout { slack_weight: Some(w), speed_bound: None }).unwrap();
        let a = Vec2::new(ax, ay);
        let s = qp.solve(a, b);
        let c = min_energy_closed_form(a, b, Some(w));
        prop_assert!(matches!(s.status, QpStatus::Solved | QpStatus::AlmostSolved), "{:?}", s.status);
        prop_assert!((s.u - c.u).norm() <= tolerance(c.u.norm()), "u {:?} vs {:?}", s.u, c.u);
        // The slack is compared as the solver weighs it: σ = √w δ.
        let tol = tolerance(w.sqrt() * c.delta.abs()) / w.sqrt();
        prop_assert!((s.delta - c.delta).abs() <= tol, "δ {} vs {}", s.delta, c.delta);
    }

    #[test]
    fn eq18_is_accurate_at_every_scale(ax in -3.0f64..3.0, ay in -3.0f64..3.0, b in -2.0f64..2.0,
                                       loga in -5.0f64..5.0, logb in -5.0f64..5.0, logw in -2.0f64..3.0) {
        // Units change the sizes of a and b by orders of magnitude (a robot
        // far from its centroid, a density that barely moves): the error
        // must stay relative to the command.
        let w = 10f64.powf(logw);
        let mut qp = CoverageQp::new(QpLayout { slack_weight: Some(w), speed_bound: None }).unwrap();
        let a = Vec2::new(ax, ay) * 10f64.powf(loga);
        let b = b * 10f64.powf(logb);
        let s = qp.solve(a, b);
        let c = min_energy_closed_form(a, b, Some(w));
        prop_assert!(matches!(s.status, QpStatus::Solved | QpStatus::AlmostSolved), "{:?}", s.status);
        prop_assert!((s.u - c.u).norm() <= tolerance(c.u.norm()), "u {:?} vs {:?}", s.u, c.u);
        let tol = tolerance(w.sqrt() * c.delta.abs()) / w.sqrt();
        prop_assert!((s.delta - c.delta).abs() <= tol, "δ {} vs {}", s.delta, c.delta);
    }

    #[test]
    fn eq19_matches_its_closed_form(ax in -3.0f64..3.0, ay in -3.0f64..3.0, b in -2.0f64..2.0) {
        prop_assume!(ax.hypot(ay) > 1e-3);
        let mut qp = CoverageQp::new(QpLayout { slack_weight: None, speed_bound: None }).unwrap();
        let a = Vec2::new(ax, ay);
        let s = qp.solve(a, b);
        let c = min_energy_closed_form(a, b, None);
        prop_assert!(matches!(s.status, QpStatus::Solved | QpStatus::AlmostSolved));
        prop_assert!((s.u - c.u).norm() <= tolerance(c.u.norm()), "u {:?} vs {:?}", s.u, c.u);
    }

    #[test]
    fn the_speed_cone_bounds_the_command(ax in -3.0f64..3.0, ay in -3.0f64..3.0, b in 0.0f64..2.0, v in 0.01f64..1.0) {
        let mut qp = CoverageQp::new(QpLayout { slack_weight: Some(1.0), speed_bound: Some(v) }).unwrap();
        let s = qp.solve(Vec2::new(ax, ay), b);
        prop_assert!(matches!(s.status, QpStatus::Solved | QpStatus::AlmostSolved));
        prop_assert!(s.u.norm() <= v * (1.0 + 1e-7));
        // Where the unconstrained optimum is slow enough, the cone is
        // inactive. Its barrier still pulls the interior-point iterate by
        // about tolerance / margin, so the margin must be clear.
        let c = min_energy_closed_form(Vec2::new(ax, ay), b, Some(1.0));
        if c.u.norm() < (1.0 - CONE_MARGIN) * v {
            prop_assert!((s.u - c.u).norm() <= tolerance(c.u.norm()), "{:?} vs {:?}", s.u, c.u);
        }
    }
}

#[test]
fn one_solver_resolves_many_ticks_like_fresh_ones() {
    let layout = QpLayout {
        slack_weight: Some(2.0),
        speed_bound: None,
    };
    let mut reused = CoverageQp::new(layout).unwrap();
    for k in 0..50 {
        let a = Vec2::new((k as f64 * 0.37).sin(), (k as f64 * 0.11).cos() * 2.0);
        let b = (k as f64 * 0.23).sin();
        let r = reused.solve(a, b);
        let f = CoverageQp::new(layout).unwrap().solve(a, b);
        assert_eq!(r.u, f.u, "tick {k}: a re-solve must not depend on history");
    }
}

#[test]
fn degenerate_and_infeasible_states_give_defined_commands() {
    // The robot at its centroid: e = 0, so a = 0 and b = 0: nothing to do.
    let mut with = CoverageQp::new(QpLayout {
        slack_weight: Some(1.0),
        speed_bound: None,
    })
    .unwrap();
    let s = with.solve(Vec2::zeros(), 0.0);
    assert!(s.u.norm() < FLOOR && s.delta.abs() < FLOOR, "{s:?}");
    // a = 0 but b > 0 (the density moves under a robot at its centroid):
    // eq. (18) pays with slack, eq. (19) is infeasible and stops.
    let s = with.solve(Vec2::zeros(), 0.5);
    assert!(s.u.norm() < 1e-9);
    assert!((s.delta - 0.5).abs() < 1e-7);
    let mut without = CoverageQp::new(QpLayout {
        slack_weight: None,
        speed_bound: None,
    })
    .unwrap();
    let s = without.solve(Vec2::zeros(), 0.5);
    assert_eq!(s.status, QpStatus::Infeasible);
    assert_eq!(s.u, Vec2::zeros());
    // Non-finite data never reaches the solver.
    let s = without.solve(Vec2::new(f64::NAN, 1.0), 0.5);
    assert_eq!(s.status, QpStatus::Failed);
    assert_eq!(s.u, Vec2::zeros());
    // And the solver is still usable afterwards.
    let s = without.solve(Vec2::new(1.0, 0.0), 0.5);
    assert!((s.u - Vec2::new(-0.5, 0.0)).norm() < 1e-7);
}

#[test]
fn invalid_layouts_are_refused() {
    assert!(CoverageQp::new(QpLayout {
        slack_weight: Some(0.0),
        speed_bound: None
    })
    .is_none());
    assert!(CoverageQp::new(QpLayout {
        slack_weight: Some(1.0),
        speed_bound: Some(f64::NAN)
    })
    .is_none());
}
