//! On a static density with the single integrator and no limits, the laws
//! reach a centroidal Voronoi tessellation; the minimum-energy laws decrease
//! J monotonically.

use coverage_density::{Bump, Density, Weight};
use coverage_dynamics::DynamicsParams;
use coverage_laws::{LawKind, LawParams};
use coverage_scenario::Scenario;
use coverage_sim::{simulate, SimOptions};

/// J at a CVT, for this test (the threshold).
const CVT_J: f64 = 1e-8;

fn static_scenario(dt: f64, duration: f64) -> Scenario {
    let text = include_str!("../../../configs/paper.toml");
    let mut s = Scenario::from_toml(text, "paper").unwrap();
    s.dynamics = DynamicsParams::single_integrator();
    s.density = Density {
        base: 1.0,
        bumps: vec![Bump {
            center: [0.3, -0.2],
            width: 0.5,
            weight: Weight::constant(20.0),
            orbit: None,
        }],
        updates: Vec::new(),
    };
    s.time.dt = dt;
    s.time.duration = duration;
    // A spread-out start (the bottom row converges too, only more slowly).
    s.robots.initial = vec![
        [-1.2, -0.7, 0.0],
        [-0.4, 0.6, 0.0],
        [0.5, -0.8, 0.0],
        [1.3, 0.5, 0.0],
        [0.1, 0.2, 0.0],
        [-1.0, 0.3, 0.0],
    ];
    s
}

fn assert_monotone(rows: &[coverage_runlog::TickRow], what: &str) {
    for w in rows.windows(2) {
        // Allow rounding-level wiggles once at the CVT.
        assert!(
            w[1].j <= w[0].j * (1.0 + 1e-9) + 1e-15,
            "{what}: J rose from {} to {} at t = {}",
            w[0].j,
            w[1].j,
            w[1].t
        );
    }
}

#[test]
fn lloyd_reaches_a_cvt() {
    let s = static_scenario(0.033, 200.0);
    let r = simulate(
        &s,
        LawParams::paper(LawKind::Lloyd),
        &SimOptions::default(),
        &mut |_, _| {},
    );
    assert!(r.metrics.final_j < CVT_J, "final J {}", r.metrics.final_j);
    assert_monotone(&r.rows, "lloyd");
}

#[test]
fn eq19_decreases_j_monotonically_to_a_cvt() {
    // With α(s) = s (power 1), eq. (19) gives u ≈ -e/2 near the CVT: a
    // geometric decrease. With the cube root, |u| grows like |e|^(-1/3) as
    // e → 0 and forward Euler at any fixed dt chatters instead (see
    // docs/comparison.md, "The paper's claims (Sec. V), checked").
    let s = static_scenario(0.033, 200.0);
    let law = LawParams {
        alpha_power: 1.0,
        ..LawParams::paper(LawKind::MinEnergyNoSlack)
    };
    let r = simulate(&s, law, &SimOptions::default(), &mut |_, _| {});
    assert!(r.metrics.final_j < CVT_J, "final J {}", r.metrics.final_j);
    assert_monotone(&r.rows, "eq. (19)");
    assert_eq!(r.statuses.ok, 6 * s.steps());
}

#[test]
fn eq18_decreases_j_monotonically_to_a_cvt() {
    // Near the CVT the slack makes eq. (18) slower than eq. (19):
    // u ≈ -w b a for ||a||² ≪ 1/w. A large slack weight keeps it close to
    // eq. (19) down to J ≈ 1e-8.
    let s = static_scenario(0.033, 200.0);
    let law = LawParams {
        alpha_power: 1.0,
        slack_weight: 1e8,
        ..LawParams::paper(LawKind::MinEnergy)
    };
    let r = simulate(&s, law, &SimOptions::default(), &mut |_, _| {});
    assert!(r.metrics.final_j < CVT_J, "final J {}", r.metrics.final_j);
    assert_monotone(&r.rows, "eq. (18)");
}

#[test]
fn eq18_with_the_papers_parameters_decreases_j_monotonically() {
    let s = static_scenario(0.033, 30.0);
    let r = simulate(
        &s,
        LawParams::paper(LawKind::MinEnergy),
        &SimOptions::default(),
        &mut |_, _| {},
    );
    assert_monotone(&r.rows, "eq. (18), cube root, slack weight 1");
    assert!(r.metrics.final_j < 0.5 * r.metrics.initial_j);
}

#[test]
fn lloyd_and_the_minimum_energy_laws_reach_the_same_cvt() {
    let s = static_scenario(0.033, 200.0);
    let a = simulate(
        &s,
        LawParams::paper(LawKind::Lloyd),
        &SimOptions::default(),
        &mut |_, _| {},
    );
    let law = LawParams {
        alpha_power: 1.0,
        ..LawParams::paper(LawKind::MinEnergyNoSlack)
    };
    let b = simulate(&s, law, &SimOptions::default(), &mut |_, _| {});
    for (p, q) in a.final_poses.iter().zip(&b.final_poses) {
        assert!(
            (p.position() - q.position()).norm() < 1e-3,
            "{p:?} vs {q:?}"
        );
    }
}
