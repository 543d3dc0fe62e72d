//! The safety QP against an independent exact solution (enumerating active
//! sets of the linear constraints) on random small instances.

use coverage_laws::{SafeQp, SafetyRows, Vec2};
use proptest::prelude::*;

/// `min ||u - u_ref||² + σ²` s.t. `rows · (u, σ) ≤ rhs`, by trying every
/// active set of at most three rows (three variables) and keeping the best
/// feasible KKT point with non-negative multipliers.
fn reference(u_ref: Vec2, rows: &[([f64; 3], f64)]) -> Option<[f64; 3]> {
    let target = [u_ref.x, u_ref.y, 0.0];
    let feasible = |z: &[f64; 3]| {
        rows.iter()
            .all(|(r, b)| r[0] * z[0] + r[1] * z[1] + r[2] * z[2] <= b + 1e-9)
    };
    let cost = |z: &[f64; 3]| (0..3).map(|k| (z[k] - target[k]).powi(2)).sum::<f64>();
    let mut best: Option<[f64; 3]> = None;
    let n = rows.len();
    let mut sets: Vec<Vec<usize>> = vec![vec![]];
    for a in 0..n {
        sets.push(vec![a]);
        for b in a + 1..n {
            sets.push(vec![a, b]);
            for c in b + 1..n {
                sets.push(vec![a, b, c]);
            }
        }
    }
    for set in sets {
        // KKT: z = target - Σ λ_k r_k / 2 with r_k · z = b_k on the set.
        let m = set.len();
        let mut g = nalgebra::DMatrix::<f64>::zeros(m, m);
        let mut rhs = nalgebra::DVector::<f64>::zeros(m);
        for (i, &ki) in set.iter().enumerate() {
            let ri = rows[ki].0;
            rhs[i] = ri[0] * target[0] + ri[1] * target[1] + ri[2] * target[2] - rows[ki].1;
            for (j, &kj) in set.iter().enumerate() {
                let rj = rows[kj].0;
                g[(i, j)] = 0.5 * (ri[0] * rj[0] + ri[1] * rj[1] + ri[2] * rj[2]);
            }
        }
        let lambda = if m == 0 {
            nalgebra::DVector::zeros(0)
        } else {
            match g.lu().solve(&rhs) {
                Some(l) => l,
                None => continue,
            }
        };
        if lambda.iter().any(|l| *l < -1e-12) {
            continue;
        }
        let mut z = target;
        for (i, &k) in set.iter().enumerate() {
            for (zd, rd) in z.iter_mut().zip(rows[k].0) {
                *zd -= 0.5 * lambda[i] * rd;
            }
        }
        if feasible(&z) && best.is_none_or(|b| cost(&z) < cost(&b)) {
            best = Some(z);
        }
    }
    best
}

fn row(v: f64) -> impl Strategy<Value = f64> {
    -v..v
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 500, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn the_safety_qp_equals_the_exact_solution(
        ux in row(1.0), uy in row(1.0),
        coverage in prop::option::of((row(2.0), row(2.0), row(1.0))),
        safety in prop::collection::vec((row(1.0), row(1.0), 0.0f64..0.5), 1..8),
        w in 0.1f64..10.0,
    ) {
        let mut qp = SafeQp::new(Some(w), None).unwrap();
        let rows = SafetyRows { rows: safety.iter().map(|(a, b, c)| ([*a, *b], *c)).collect() };
        let cov = coverage.map(|(ax, ay, b)| (Vec2::new(ax, ay), b));
        let u_ref = if cov.is_some() { Vec2::zeros() } else { Vec2::new(ux, uy) };
        let s = qp.solve(u_ref, cov, &rows);
        // The same problem for the reference, in (u, σ = √w δ).
        let mut all: Vec<([f64; 3], f64)> = rows.rows.iter().map(|(r, b)| ([r[0], r[1], 0.0], *b)).collect();
        if let Some((a, b)) = cov {
            all.push(([a.x, a.y, -1.0 / w.sqrt()], -b));
        }
        let z = reference(u_ref, &all).expect("u = 0 is feasible (every rhs ≥ 0), so a solution exists");
        prop_assert!((s.u - Vec2::new(z[0], z[1])).norm() <= 1e-6, "u {:?} vs {:?} ({:?})", s.u, z, s.status);
        if cov.is_some() {
            prop_assert!((s.delta * w.sqrt() - z[2]).abs() <= 1e-6, "σ {} vs {}", s.delta * w.sqrt(), z[2]);
        }
    }

    #[test]
    fn the_speed_cone_holds_with_every_other_constraint(
        ux in row(3.0), uy in row(3.0), v in 0.05f64..1.0,
        safety in prop::collection::vec((row(1.0), row(1.0), 0.0f64..0.5), 1..8),
    ) {
        let mut qp = SafeQp::new(Some(1.0), Some(v)).unwrap();
        let rows = SafetyRows { rows: safety.iter().map(|(a, b, c)| ([*a, *b], *c)).collect() };
        let s = qp.solve(Vec2::new(ux, uy), None, &rows);
        prop_assert!(s.u.norm() <= v * (1.0 + 1e-6));
        for (r, b) in &rows.rows {
            prop_assert!(r[0] * s.u.x + r[1] * s.u.y <= b + 1e-6);
        }
    }
}

#[test]
fn conflicting_barriers_give_the_least_violating_command() {
    // Squeezed from both sides with negative margins: no u satisfies both;
    // the fallback makes neither worse (and stays put along x).
    let mut qp = SafeQp::new(Some(1.0), None).unwrap();
    let rows = SafetyRows {
        rows: vec![([1.0, 0.0], -0.1), ([-1.0, 0.0], -0.1)],
    };
    let s = qp.solve(Vec2::new(0.3, 0.2), None, &rows);
    assert_eq!(s.status, coverage_laws::QpStatus::Infeasible);
    assert!(
        s.u.x.abs() < 1e-6 && (s.u.y - 0.2).abs() < 1e-6,
        "{:?}",
        s.u
    );
}
