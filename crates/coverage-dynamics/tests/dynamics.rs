use coverage_dynamics::{
    apply, limit, step, to_unicycle, Command, DynamicsParams, Pose, Saturation, Vec2,
};
use proptest::prelude::*;

fn unlimited() -> DynamicsParams {
    DynamicsParams {
        max_speed: None,
        max_wheel_speed: 1e12,
        ..DynamicsParams::gritsbot()
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn the_diffeomorphism_moves_the_controlled_point_at_u(th in -3.2f64..3.2, ux in -1.0f64..1.0, uy in -1.0f64..1.0) {
        let p = unlimited();
        let pose = Pose { x: 0.1, y: -0.2, theta: th };
        let (_, applied) = step(&p, pose, Vec2::new(ux, uy), 0.01);
        prop_assert!((applied.point_velocity - Vec2::new(ux, uy)).norm() < 1e-12);
        let (v, w) = to_unicycle(&p, pose, Vec2::new(ux, uy));
        prop_assert!((applied.point_velocity.norm_squared() - (v * v + p.projection_distance.powi(2) * w * w)).abs() < 1e-12);
    }

    #[test]
    fn limits_always_hold(v in -5.0f64..5.0, w in -100.0f64..100.0, scale in any::<bool>()) {
        let mut p = DynamicsParams::gritsbot();
        p.saturation = if scale { Saturation::Scale } else { Saturation::PerWheel };
        let (v2, w2) = limit(&p, v, w);
        let left = (2.0 * v2 - p.axle_length * w2) / (2.0 * p.wheel_radius);
        let right = (2.0 * v2 + p.axle_length * w2) / (2.0 * p.wheel_radius);
        prop_assert!(left.abs() <= p.max_wheel_speed * (1.0 + 1e-12));
        prop_assert!(right.abs() <= p.max_wheel_speed * (1.0 + 1e-12));
        prop_assert!(v2.abs() <= 0.2 + 1e-12);
        if scale && v != 0.0 && v2 != 0.0 {
            // Scaling keeps the curvature ω/v.
            prop_assert!((w2 / v2 - w / v).abs() <= 1e-9 * (w / v).abs().max(1.0));
        }
    }

    #[test]
    fn angles_stay_wrapped(th in -50.0f64..50.0, w in -20.0f64..20.0) {
        let (next, _) = apply(&DynamicsParams::gritsbot(), Pose { x: 0.0, y: 0.0, theta: th }, Command::Unicycle { v: 0.1, omega: w }, 0.033);
        prop_assert!(next.theta > -std::f64::consts::PI - 1e-12 && next.theta <= std::f64::consts::PI + 1e-12);
    }
}

#[test]
fn a_gritsbot_wheel_limit_is_its_speed_limit() {
    let p = DynamicsParams::gritsbot();
    assert!((p.wheel_radius * p.max_wheel_speed - 0.2).abs() < 1e-15);
    let (v, w) = limit(&p, 1.0, 0.0);
    assert!((v - 0.2).abs() < 1e-15 && w == 0.0);
}

#[test]
fn per_wheel_clipping_changes_the_curvature_and_scaling_does_not() {
    let mut p = DynamicsParams::gritsbot();
    let (v, w) = (0.3, 4.0);
    let (v1, w1) = limit(&p, v, w);
    p.saturation = Saturation::Scale;
    let (v2, w2) = limit(&p, v, w);
    assert!((w2 / v2 - w / v).abs() < 1e-12);
    assert!((w1 / v1 - w / v).abs() > 1e-3);
}

#[test]
fn the_turn_rate_cap_applies_before_the_wheels() {
    let p = DynamicsParams {
        max_turn_rate: Some(1.0),
        ..DynamicsParams::gritsbot()
    };
    let (_, w) = limit(&p, 0.0, 5.0);
    assert!((w - 1.0).abs() < 1e-15);
}

#[test]
fn non_finite_commands_stop_the_robot() {
    let pose = Pose {
        x: 0.5,
        y: 0.5,
        theta: 1.0,
    };
    for p in [
        DynamicsParams::gritsbot(),
        DynamicsParams::single_integrator(),
    ] {
        let (next, a) = apply(&p, pose, Command::Velocity(Vec2::new(f64::NAN, 1.0)), 0.1);
        assert!(next.is_finite());
        assert_eq!(a.point_velocity, Vec2::zeros());
        let (next, _) = apply(
            &p,
            pose,
            Command::Unicycle {
                v: f64::INFINITY,
                omega: 0.0,
            },
            0.1,
        );
        assert!(next.is_finite());
    }
}

#[test]
fn the_single_integrator_speed_cap_keeps_the_direction() {
    let p = DynamicsParams {
        max_speed: Some(0.1),
        ..DynamicsParams::single_integrator()
    };
    let (_, a) = step(
        &p,
        Pose {
            x: 0.0,
            y: 0.0,
            theta: 0.0,
        },
        Vec2::new(3.0, 4.0),
        1.0,
    );
    assert!((a.point_velocity - Vec2::new(0.06, 0.08)).norm() < 1e-15);
}

proptest! {
    #[test]
    fn below_the_unsaturated_speed_no_limit_changes_a_command(
        angle in 0.0f64..std::f64::consts::TAU,
        theta in -10.0f64..10.0,
        fraction in 0.0f64..1.0,
        per_wheel in any::<bool>(),
    ) {
        let params = DynamicsParams {
            saturation: if per_wheel { Saturation::PerWheel } else { Saturation::Scale },
            max_turn_rate: Some(3.0),
            ..DynamicsParams::gritsbot()
        };
        let bound = coverage_dynamics::unsaturated_speed(&params).unwrap();
        let u = Vec2::new(angle.cos(), angle.sin()) * bound * fraction;
        let pose = Pose { x: 0.0, y: 0.0, theta };
        let (v, w) = to_unicycle(&params, pose, u);
        let (lv, lw) = limit(&params, v, w);
        prop_assert!((lv - v).abs() <= 1e-12 && (lw - w).abs() <= 1e-9, "{v} {w} -> {lv} {lw}");
        // And the bound is tight: 1% above it, some direction saturates.
        let over = |a: f64| {
            let u = Vec2::new(a.cos(), a.sin()) * bound * 1.01;
            let (v, w) = to_unicycle(&params, Pose { x: 0.0, y: 0.0, theta: 0.0 }, u);
            limit(&params, v, w) != (v, w)
        };
        prop_assert!((0..360).any(|k| over(k as f64 * std::f64::consts::TAU / 360.0)));
    }
}

#[test]
fn a_single_integrator_has_no_unsaturated_speed() {
    assert_eq!(
        coverage_dynamics::unsaturated_speed(&DynamicsParams::single_integrator()),
        None
    );
}
