//! Lee et al.'s centralized law solved sparsely equals a dense solve.

use coverage_density::Density;
use coverage_geometry::{tessellate, CellBuilder, Rect, Vec2};
use coverage_integrals::{CellIntegrals, Integrator};
use coverage_laws::{lee_centralized, lee_neumann, lee_w, Heard, LEE_SOLVE_TOLERANCE};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

fn integrals(sites: &[Vec2], t: f64) -> Vec<CellIntegrals> {
    let d = Rect::new([-1.6, 1.6], [-1.0, 1.0]).unwrap();
    let tess = tessellate(&d, sites, &mut CellBuilder::default()).unwrap();
    let mut moving = Density::paper();
    moving.bumps[0].orbit = Some(coverage_density::Orbit {
        radius: 0.5,
        period: 20.0,
        phase: 0.0,
    });
    let frame = moving.at(t);
    let mut integ = Integrator::default();
    tess.cells
        .iter()
        .map(|c| integ.integrate(c, &frame))
        .collect()
}

fn dense_solve(cells: &[CellIntegrals], kappa: f64) -> Vec<Vec2> {
    let n = cells.len();
    let mut m = DMatrix::<f64>::identity(2 * n, 2 * n);
    let mut r = DVector::<f64>::zeros(2 * n);
    for (i, g) in cells.iter().enumerate() {
        for j in 0..n {
            let block = g.dg_dx(j as u32);
            for a in 0..2 {
                for b in 0..2 {
                    m[(2 * i + a, 2 * j + b)] -= block[(a, b)];
                }
            }
        }
        let w = lee_w(g, kappa);
        r[2 * i] = w.x;
        r[2 * i + 1] = w.y;
    }
    let x = m.lu().solve(&r).expect("I - dG/dx is invertible here");
    (0..n).map(|i| Vec2::new(x[2 * i], x[2 * i + 1])).collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 100, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn sparse_equals_dense(pts in prop::collection::vec((-1.5f64..1.5, -0.9f64..0.9), 2..12), t in 0.0f64..20.0) {
        let sites: Vec<Vec2> = pts.iter().map(|(x, y)| Vec2::new(*x, *y)).collect();
        prop_assume!(sites.iter().enumerate().all(|(i, p)| sites[i + 1..].iter().all(|q| (p - q).norm() > 0.05)));
        let cells = integrals(&sites, t);
        let sparse = lee_centralized(&cells, 1.0);
        prop_assert!(sparse.solve.converged, "{:?}", sparse.solve);
        let dense = dense_solve(&cells, 1.0);
        for (s, d) in sparse.u.iter().zip(&dense) {
            prop_assert!((s - d).norm() <= 1e-10 * d.norm().max(1.0), "{s:?} vs {d:?}");
        }
    }
}

#[test]
fn neumann_is_the_first_order_truncation_of_the_dense_inverse() {
    let sites = [
        Vec2::new(-1.0, -0.5),
        Vec2::new(0.2, 0.1),
        Vec2::new(1.0, -0.3),
        Vec2::new(-0.4, 0.7),
    ];
    let cells = integrals(&sites, 5.0);
    let ws: Vec<Heard> = cells
        .iter()
        .map(|g| Heard::new(g.id, lee_w(g, 1.0)))
        .collect();
    for g in &cells {
        let (u, complete) = lee_neumann(g, 1.0, &ws);
        assert!(complete);
        // (I + dG/dx) w, row i, computed densely.
        let mut expected = ws[g.id as usize].v;
        for h in &ws {
            expected += g.dg_dx(h.id) * h.v;
        }
        assert!((u - expected).norm() < 1e-14);
    }
    // A missing neighbour is reported.
    let (_, complete) = lee_neumann(&cells[1], 1.0, &ws[..1]);
    assert!(!complete);
}

/// Found by `sparse_equals_dense`: two sites 0.065 apart make `I - ∂G/∂x`
/// ill-conditioned (`‖u‖` is about 600 for `‖w‖` of a few units), and
/// rounding kept the relative residual near 5e-13 through all 20 restarts,
/// which was reported as "not converged" although `u` was exact to 1e-12.
/// The backward error says it converged.
#[test]
fn an_ill_conditioned_swarm_converges_by_backward_error() {
    let sites = [
        Vec2::new(-0.7218, 0.0177),
        Vec2::new(-0.6851, 0.0718),
        Vec2::new(-1.0394, -0.1028),
        Vec2::new(-0.4721, 0.4033),
        Vec2::new(1.2215, -0.7852),
    ];
    let cells = integrals(&sites, 7.2951);
    let sparse = lee_centralized(&cells, 1.0);
    let s = sparse.solve;
    assert!(s.converged, "{s:?}");
    assert!(
        s.relative_residual > LEE_SOLVE_TOLERANCE,
        "{s:?}: no longer the ill-conditioned case"
    );
    assert!(s.backward_error <= LEE_SOLVE_TOLERANCE, "{s:?}");
    let dense = dense_solve(&cells, 1.0);
    for (s, d) in sparse.u.iter().zip(&dense) {
        assert!(
            (s - d).norm() <= 1e-10 * d.norm().max(1.0),
            "{s:?} vs {d:?}"
        );
    }
}
