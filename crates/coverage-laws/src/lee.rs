//! Lee et al.'s laws: eq. (8) on the whole swarm, eq. (9) per robot.

use coverage_integrals::CellIntegrals;

use crate::gmres::{gmres, GmresOutcome, SparseMatrix};
use crate::{Heard, Vec2};

/// `w_i = κ (G_i - x_i) + ∂G_i/∂t`.
pub fn lee_w(g: &CellIntegrals, kappa: f64) -> Vec2 {
    (g.centroid - g.position) * kappa + g.dg_dt
}

/// Eq. (9): `(I - ∂G/∂x)⁻¹ ≈ I + ∂G/∂x`, row `i`:
/// `u_i = w_i + ∂G_i/∂x_i w_i + Σ_{j ∈ N_i} ∂G_i/∂x_j w_j`.
///
/// The diagonal block `∂G_i/∂x_i` belongs to `∂G/∂x` and so to the series
/// (the project's notes write the sum over neighbours only; the full
/// Jacobian has this self term, and leaving it out is a different law).
/// Returns the command and whether every neighbour's `w_j` was present
/// (a missing one contributes nothing).
pub fn lee_neumann(g: &CellIntegrals, kappa: f64, neighbor_w: &[Heard]) -> (Vec2, bool) {
    let w_i = lee_w(g, kappa);
    let mut u = w_i + g.dg_dx_self * w_i;
    let mut complete = true;
    for (j, block) in &g.dg_dx_neighbors {
        match Heard::find(neighbor_w, *j) {
            Some(h) => u += block * h.v,
            None => complete = false,
        }
    }
    (u, complete)
}

/// The outcome of the centralized solve.
#[derive(Debug, Clone, PartialEq)]
pub struct LeeCentralizedOutcome {
    /// `u_i` for every robot, indexed like the input.
    pub u: Vec<Vec2>,
    /// How the sparse solve ended.
    pub solve: GmresOutcome,
}

/// Relative residual at which the sparse solve stops; the solve also counts
/// as converged when its backward error is this small (see [`GmresOutcome`]).
pub const LEE_SOLVE_TOLERANCE: f64 = 1e-13;

/// Eq. (8): solve `(I - ∂G/∂x) u = κ (G - x) + ∂G/∂t` for the whole swarm,
/// with `cells[i]` the integrals of robot `i` (ids = indices).
///
/// The 2N×2N matrix is assembled sparsely (block `(i, j)` is non-zero only
/// for Delaunay neighbours) and solved with restarted GMRES. If the solve
/// does not converge, the best iterate is returned with the outcome, and a
/// non-finite one is replaced by the right-hand side (the zeroth-order
/// Neumann term).
pub fn lee_centralized(cells: &[CellIntegrals], kappa: f64) -> LeeCentralizedOutcome {
    let n = cells.len();
    let mut m = SparseMatrix::new(2 * n);
    let mut rhs = vec![0.0; 2 * n];
    for (i, g) in cells.iter().enumerate() {
        let w = lee_w(g, kappa);
        rhs[2 * i] = w.x;
        rhs[2 * i + 1] = w.y;
        for a in 0..2 {
            let row = 2 * i + a;
            for b in 0..2 {
                let id = if a == b { 1.0 } else { 0.0 };
                m.push(row, 2 * i + b, id - g.dg_dx_self[(a, b)]);
                for (j, block) in &g.dg_dx_neighbors {
                    let j = *j as usize;
                    if j < n {
                        m.push(row, 2 * j + b, -block[(a, b)]);
                    }
                }
            }
        }
    }
    m.finish();
    let (x, solve) = gmres(&m, &rhs, LEE_SOLVE_TOLERANCE, 2 * n.max(1), 20);
    let finite = x.iter().all(|v| v.is_finite());
    let src = if finite { &x } else { &rhs };
    let u = (0..n)
        .map(|i| Vec2::new(src[2 * i], src[2 * i + 1]))
        .collect();
    LeeCentralizedOutcome { u, solve }
}
