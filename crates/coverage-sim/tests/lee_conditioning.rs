//! Why Lee et al.'s centralized law asks for huge velocities on the paper
//! scenario: `I - ∂G/∂x` is nearly singular along the run that starts from
//! a row of robots. Run with `--nocapture` to see the table
//! docs/comparison.md quotes:
//! `cargo test --release -p coverage-sim --test lee_conditioning -- --nocapture`.

use coverage_laws::{lee_centralized, LawKind, LawParams};
use coverage_runlog::Observer;
use coverage_scenario::Scenario;
use coverage_sim::{simulate, SimOptions};
use nalgebra::DMatrix;

#[test]
fn i_minus_dg_dx_is_nearly_singular_along_the_papers_run() {
    let text = include_str!("../../../configs/paper.toml");
    let s = Scenario::from_toml_with(text, "paper", &["dynamics.model=single_integrator".into()])
        .unwrap();
    let opts = SimOptions {
        record_trajectory: true,
        ..SimOptions::default()
    };
    let r = simulate(
        &s,
        LawParams {
            kind: LawKind::LeeCentralized,
            ..s.law
        },
        &opts,
        &mut |_, _| {},
    );
    let mut obs = Observer::new(s.rect(), s.quadrature_settings());
    let mut smallest = f64::INFINITY;
    println!(
        "{:>6} {:>7} {:>12} {:>12} {:>10}",
        "tick", "t (s)", "σ_min", "max ‖u_i‖", "J"
    );
    for (k, poses) in r.trajectory.iter().enumerate().step_by(101) {
        let pts: Vec<_> = poses
            .iter()
            .map(|p| p.controlled_point(&s.dynamics))
            .collect();
        let t = k as f64 * s.time.dt;
        obs.observe(&pts, &s.density, t).unwrap();
        let n = pts.len();
        let mut m = DMatrix::<f64>::identity(2 * n, 2 * n);
        for (i, g) in obs.integrals.iter().enumerate() {
            for j in 0..n {
                let b = g.dg_dx(j as u32);
                for a in 0..2 {
                    for c in 0..2 {
                        m[(2 * i + a, 2 * j + c)] -= b[(a, c)];
                    }
                }
            }
        }
        let sigma = m.singular_values().min();
        let umax = lee_centralized(&obs.integrals, 1.0)
            .u
            .iter()
            .map(|v| v.norm())
            .fold(0.0, f64::max);
        println!(
            "{k:>6} {t:>7.2} {sigma:>12.3e} {umax:>12.3e} {:>10.3e}",
            r.rows[k].j
        );
        smallest = smallest.min(sigma);
    }
    // The finding docs/comparison.md reports: far below 1, hence commands far above the
    // 0.2 m/s the robots can drive.
    assert!(smallest < 1e-2, "σ_min = {smallest}");
}
