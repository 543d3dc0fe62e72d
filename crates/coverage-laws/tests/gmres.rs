//! Restarted GMRES against nalgebra's dense LU, and what its outcome reports.

use coverage_laws::{gmres, SparseMatrix};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

fn sparse(n: usize, entries: &[(usize, usize, f64)]) -> SparseMatrix {
    let mut m = SparseMatrix::new(n);
    for &(r, c, v) in entries {
        m.push(r, c, v);
    }
    m.finish();
    m
}

fn dense(m: &SparseMatrix) -> DMatrix<f64> {
    let d = m.to_dense();
    DMatrix::from_fn(m.dim(), m.dim(), |r, c| d[r][c])
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, failure_persistence: None, ..ProptestConfig::default() })]

    /// A diagonally dominant sparse matrix: GMRES converges and equals LU.
    #[test]
    fn equals_lu_on_diagonally_dominant_systems(
        n in 1usize..30,
        off in prop::collection::vec((0usize..30, 0usize..30, -1.0f64..1.0), 0..60),
        b in prop::collection::vec(-10.0f64..10.0, 30),
    ) {
        let mut entries: Vec<_> = off.into_iter().filter(|(r, c, _)| r < &n && c < &n && r != c).collect();
        for i in 0..n {
            entries.push((i, i, 1.0 + entries.iter().filter(|e| e.0 == i).map(|e| e.2.abs()).sum::<f64>()));
        }
        let a = sparse(n, &entries);
        let b = &b[..n];
        let (x, out) = gmres(&a, b, 1e-13, n, 20);
        prop_assert!(out.converged, "{out:?}");
        prop_assert!(out.relative_residual <= 1e-13 || out.backward_error <= 1e-13, "{out:?}");
        let lu = dense(&a).lu().solve(&DVector::from_column_slice(b)).unwrap();
        let scale = lu.norm().max(1.0);
        for (xi, li) in x.iter().zip(lu.iter()) {
            prop_assert!((xi - li).abs() <= 1e-10 * scale, "{xi} vs {li}");
        }
    }
}

#[test]
fn norm_inf_is_the_largest_absolute_row_sum_after_duplicates_are_summed() {
    let a = sparse(
        3,
        &[
            (0, 0, 1.0),
            (0, 2, -2.0),
            (1, 1, 0.5),
            (1, 1, 0.5),
            (2, 0, -4.0),
            (2, 2, 0.5),
        ],
    );
    assert_eq!(a.norm_inf(), 4.5);
    assert_eq!(SparseMatrix::new(0).norm_inf(), 0.0);
}

#[test]
fn a_zero_right_hand_side_is_solved_by_zero_at_once() {
    let a = sparse(2, &[(0, 0, 2.0), (1, 1, 3.0)]);
    let (x, out) = gmres(&a, &[0.0, 0.0], 1e-13, 2, 5);
    assert_eq!(x, vec![0.0, 0.0]);
    assert!(out.converged && out.iterations == 0, "{out:?}");
}

/// A singular system with `b` outside its range has no solution. GMRES
/// returns a huge `x`, which an `A` changed by rounding's size would map to
/// `b`: the backward error is small, so the solve counts as converged, and
/// the relative residual is what shows that no exact system has this
/// solution. Both numbers stay finite.
#[test]
fn an_inconsistent_singular_system_has_a_small_backward_error_only() {
    let a = sparse(2, &[(0, 0, 1.0)]);
    let (x, out) = gmres(&a, &[1.0, 1.0], 1e-13, 2, 5);
    assert!(x.iter().all(|v| v.is_finite()));
    assert!(out.relative_residual.is_finite() && out.backward_error.is_finite());
    assert!(out.relative_residual > 0.5, "{out:?}");
    assert!(out.backward_error <= 1e-13 && out.converged, "{out:?}");
}

/// `A = [[1, 1], [0, ε]]` is ill-conditioned: the solution of `b = (1, ε)`
/// is exact after one cycle, and the outcome agrees that it converged.
#[test]
fn an_ill_conditioned_system_converges_to_double_precision() {
    let eps = 1e-9;
    let a = sparse(2, &[(0, 0, 1.0), (0, 1, 1.0), (1, 1, eps)]);
    let (x, out) = gmres(&a, &[2.0, eps], 1e-13, 2, 5);
    assert!(out.converged, "{out:?}");
    assert!(
        (x[0] - 1.0).abs() < 1e-6 && (x[1] - 1.0).abs() < 1e-6,
        "{x:?}"
    );
}
