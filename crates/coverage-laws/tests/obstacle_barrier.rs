//! The obstacles' barrier: in force without a `[safety]` table, for every
//! law, holding the robot at the margin while its goal lies beyond.

use coverage_integrals::CellIntegrals;
use coverage_laws::{
    Clearance, Controller, LawKind, LawParams, LawStatus, ObstacleParams, SafetyInput, Vec2,
};

/// A robot at `x` whose centroid is `goal`, with made-up but consistent
/// integrals (what Lloyd, quasi-static and the minimum-energy laws read).
fn integrals(x: Vec2, goal: Vec2) -> CellIntegrals {
    let e = x - goal;
    CellIntegrals {
        id: 0,
        position: x,
        mass: 1.0,
        centroid: goal,
        mass_rate: 0.0,
        dg_dt: Vec2::zeros(),
        dg_dx_self: coverage_laws::Mat2::zeros(),
        dg_dx_neighbors: Vec::new(),
        j: 0.5 * e.norm_squared(),
        h: 1.0,
        empty: false,
        has_tie: false,
    }
}

/// A wall-like obstacle: the half-plane `x ≥ 0.5` as seen from `p`.
fn clearance(p: Vec2) -> Clearance {
    Clearance {
        distance: 0.5 - p.x,
        normal: Vec2::new(-1.0, 0.0),
    }
}

/// What the barrier sees at `x`: no other robot, a wide arena, `seen`.
fn input<'a>(x: Vec2, seen: &'a [Clearance]) -> SafetyInput<'a> {
    SafetyInput {
        position: x,
        others: &[],
        arena: [Vec2::new(-2.0, -2.0), Vec2::new(2.0, 2.0)],
        obstacles: seen,
    }
}

const BARRIER: ObstacleParams = ObstacleParams {
    margin: 0.06,
    gamma: 2.0,
    max_speed: None,
};

#[test]
fn every_law_stops_at_the_margin_without_a_safety_table() {
    let dt = 0.033;
    for kind in [
        LawKind::Lloyd,
        LawKind::QuasiStatic,
        LawKind::MinEnergy,
        LawKind::MinEnergyNoSlack,
        LawKind::LeeNeumann,
    ] {
        let params = LawParams::paper(kind);
        let mut c = Controller::guarded(params, None, Some((BARRIER, 1)));
        assert!(c.has_safety());
        let goal = Vec2::new(1.2, 0.0);
        let mut x = Vec2::new(0.0, 0.0);
        let mut moved = 0.0;
        for _ in 0..600 {
            let seen = [clearance(x)];
            let input = input(x, &seen);
            let out = c.step_safe(&integrals(x, goal), &[], &input);
            assert!(out.u.x.is_finite() && out.u.y.is_finite());
            x += out.u * dt;
            moved += out.u.norm() * dt;
            let d = 0.5 - x.x;
            assert!(d >= BARRIER.margin - 1e-6, "{kind:?}: distance {d}");
        }
        assert!(
            moved > 0.3,
            "{kind:?}: the robot should have approached ({moved} m)"
        );
        assert!(
            0.5 - x.x < BARRIER.margin + 0.01,
            "{kind:?}: it ends at the margin ({})",
            0.5 - x.x
        );
    }
}

#[test]
fn a_command_computed_elsewhere_is_filtered_too() {
    let params = LawParams::paper(LawKind::LeeCentralized);
    let mut c = Controller::guarded(params, None, Some((BARRIER, 1)));
    let x = Vec2::new(0.4, 0.0);
    let seen = [clearance(x)];
    let input = input(x, &seen);
    let nominal = coverage_laws::LawOutput::new(Vec2::new(3.0, 1.0), 0.0, LawStatus::Ok);
    let out = c.filter(nominal, &input);
    // u_x ≤ γ (d - m) = 2 · 0.04.
    assert!(out.u.x <= 0.08 + 1e-6, "{:?}", out.u);
    assert!(
        (out.u.y - 1.0).abs() < 1e-4,
        "the free direction is kept: {:?}",
        out.u
    );
    assert_eq!(out.nominal, Vec2::new(3.0, 1.0));
}

#[test]
fn a_speed_bound_softens_eq_19_instead_of_stopping_the_robot() {
    let params = LawParams::paper(LawKind::MinEnergyNoSlack);
    let slow = ObstacleParams {
        max_speed: Some(0.1),
        ..BARRIER
    };
    let mut c = Controller::guarded(params, None, Some((slow, 1)));
    // Far from the obstacle, a goal whose decay rate asks more than 0.1 m/s.
    let x = Vec2::new(-1.0, 0.0);
    let seen = [clearance(x)];
    let input = input(x, &seen);
    let out = c.step_safe(&integrals(x, Vec2::new(0.3, 0.0)), &[], &input);
    assert!(out.u.norm() <= 0.1 + 1e-6, "{:?}", out.u);
    assert!(
        out.u.x > 0.05,
        "it still heads for the centroid: {:?}",
        out.u
    );
}

#[test]
fn without_obstacles_or_safety_the_controller_is_the_law_alone() {
    let c = Controller::guarded(LawParams::paper(LawKind::Lloyd), None, Some((BARRIER, 0)));
    assert!(!c.has_safety());
    let c = Controller::guarded(LawParams::paper(LawKind::Lloyd), None, None);
    assert!(!c.has_safety());
}
