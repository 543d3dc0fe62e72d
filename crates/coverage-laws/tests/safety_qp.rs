//! The safety QP against an independent exact solution (enumerating active
//! sets of the linear constraints) on random small instances.

use coverage_laws::{SafeQp, SafetyRows, Vec2, CONE_QP_TOLERANCE};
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

/// How far the solver's cost may exceed the exact minimum: its duality
/// gap is held to [`CONE_QP_TOLERANCE`] (1e-10), and these costs are of
/// order 1.
const COST_TOLERANCE: f64 = 10.0 * CONE_QP_TOLERANCE;
/// How far the solver's `(u, σ)` may lie from the exact one. The cost
/// `||u - u_ref||² + σ²` grows by at least the squared distance from its
/// minimum over the feasible set, so a cost within [`COST_TOLERANCE`]
/// puts the point within its square root (3.2e-5) of the exact one; not
/// closer, where the optimum is degenerate (property-test cases once drew
/// σ 5.5e-6 and `u` 1.2e-6 away, their costs within 3e-11).
const POINT_TOLERANCE: f64 = 1e-4;

/// Whether the solver's answer `s` agrees with the exact one `z`.
fn agrees(
    s: &coverage_laws::QpSolution,
    u_ref: Vec2,
    w: f64,
    coverage: bool,
    z: [f64; 3],
) -> Result<(), String> {
    let zu = Vec2::new(z[0], z[1]);
    let sigma = if coverage { s.delta * w.sqrt() } else { 0.0 };
    let cost = |u: Vec2, sigma: f64| (u - u_ref).norm_squared() + sigma * sigma;
    let (got, exact) = (cost(s.u, sigma), cost(zu, z[2]));
    if (got - exact).abs() > COST_TOLERANCE {
        return Err(format!("cost {got} vs {exact}"));
    }
    let off = ((s.u - zu).norm_squared() + (sigma - z[2]).powi(2)).sqrt();
    if off > POINT_TOLERANCE {
        return Err(format!(
            "(u, σ) = ({:?}, {sigma}) vs {z:?}: {off:e} apart",
            s.u
        ));
    }
    Ok(())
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
        if let Err(e) = agrees(&s, u_ref, w, cov.is_some(), z) {
            prop_assert!(false, "{} ({:?})", e, s.status);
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

/// A case the property test once drew (2026-12-24): the coverage row
/// holds with equality at σ = 0 beside a row that reads 0 ≤ 0; the solver
/// put σ at 5.5e-6, the cost within 3e-11 of the exact one.
#[test]
fn a_degenerate_coverage_row_agrees_in_cost() {
    let w = 0.1;
    let mut qp = SafeQp::new(Some(w), None).unwrap();
    let rows = SafetyRows {
        rows: vec![([0.0, 0.0], 0.0)],
    };
    let cov = Some((Vec2::new(0.0, -0.5608564476375738), 0.0));
    let s = qp.solve(Vec2::zeros(), cov, &rows);
    let all = vec![
        ([0.0, 0.0, 0.0], 0.0),
        ([0.0, -0.5608564476375738, -1.0 / w.sqrt()], -0.0),
    ];
    let z = reference(Vec2::zeros(), &all).unwrap();
    assert_eq!(z, [0.0, 0.0, 0.0]);
    agrees(&s, Vec2::zeros(), w, true, z).unwrap();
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
