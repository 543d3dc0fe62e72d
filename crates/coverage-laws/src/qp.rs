//! The per-robot quadratic program of eq. (18)/(19), solved with clarabel.
//!
//! Variables `z = [u_x, u_y, σ]` with the scaled slack `σ = √w δ` (or
//! `[u_x, u_y]` without slack), so the cost is `||u||² + σ²` with every
//! variable weighted alike (an interior-point method then resolves `u` and
//! the slack equally well, whatever `w`). The coverage constraint
//! `-aᵀu ≥ b - δ` is the first row, `[aᵀ, -1/√w] z + s = -b`, `s ≥ 0`. An optional speed bound `||u|| ≤ v_max` is a
//! second-order cone (three more rows). The layout is fixed when the QP is
//! built, so each tick only overwrites `A`'s values and `b` in place
//! (presolve and zero-dropping off, equilibration off so that a re-solve
//! depends on the current data alone).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT,
    SecondOrderConeT, SolverStatus, SupportedConeT,
};

use crate::Vec2;

/// Which constraints the QP carries (fixed for its lifetime).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QpLayout {
    /// `Some(w)`: eq. (18) with slack weight `w`; `None`: eq. (19).
    pub slack_weight: Option<f64>,
    /// `Some(v)`: add `||u|| ≤ v` as a second-order cone.
    pub speed_bound: Option<f64>,
}

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QpStatus {
    /// Solved to tolerance.
    Solved,
    /// Solved to the reduced tolerance.
    AlmostSolved,
    /// No command satisfies the constraints (possible only without slack).
    Infeasible,
    /// The solver stopped without a solution (iteration limit, numerics),
    /// or the data was not finite.
    Failed,
}

/// A solution, or the safe command when there is none.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QpSolution {
    /// The command (zero when the status is not a solution).
    pub u: Vec2,
    /// The slack (zero without slack).
    pub delta: f64,
    /// How the solve ended.
    pub status: QpStatus,
    /// Interior-point iterations.
    pub iterations: u32,
}

/// Convergence tolerance for gap and feasibility of the coverage QP with
/// its single row: the solve is scaled (see [`CoverageQp::solve`]), so this
/// is relative to the command, and the solution agrees with the closed form
/// to 1e-7 of its size (clarabel's default; tighter costs one more
/// interior-point iteration, an eighth of the solve, for accuracy no robot
/// can use).
pub const QP_TOLERANCE: f64 = 1e-8;
/// The tolerance where a cone shares the gap (the speed bound, the safety
/// QP): an inactive cone's barrier pulls the iterate by about tolerance /
/// margin, so these solve tighter.
pub const CONE_QP_TOLERANCE: f64 = 1e-10;

/// Below this norm the coverage row `[a, -1/√w]` is treated as zero (only
/// possible without slack) and the data goes to the solver unscaled.
const MIN_ROW_NORM: f64 = 1e-12;
/// The smallest variable scale, relative to the speed bound (or 1 m/s): at
/// `b ≈ 0` the constraint passes through the origin and the solution is
/// `u ≈ 0`, which needs no finer scale, and a far smaller one would put the
/// speed cone at an extreme distance.
const MIN_SCALE: f64 = 1e-6;

/// A QP built once and re-solved every tick.
pub struct CoverageQp {
    layout: QpLayout,
    solver: DefaultSolver<f64>,
    a_values: Vec<f64>,
    b_values: Vec<f64>,
}

impl std::fmt::Debug for CoverageQp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CoverageQp")
            .field("layout", &self.layout)
            .finish_non_exhaustive()
    }
}

pub(crate) fn settings(tolerance: f64) -> DefaultSettings<f64> {
    // The builder only fails on a missing field; every field has a default.
    DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .input_sparse_dropzeros(false)
        .equilibrate_enable(false)
        .tol_gap_abs(tolerance)
        .tol_gap_rel(tolerance)
        .tol_feas(tolerance)
        .max_iter(100)
        .iterative_refinement_enable(false)
        .build()
        .unwrap_or_default()
}

impl CoverageQp {
    /// Builds the QP for `layout`.
    ///
    /// Returns `None` if clarabel rejects the set-up, which only happens for
    /// an invalid layout (a non-positive or non-finite weight or bound).
    pub fn new(layout: QpLayout) -> Option<Self> {
        if let Some(w) = layout.slack_weight {
            if !(w.is_finite() && w > 0.0) {
                return None;
            }
        }
        if let Some(v) = layout.speed_bound {
            if !(v.is_finite() && v > 0.0) {
                return None;
            }
        }
        let slack = layout.slack_weight.is_some();
        let n = if slack { 3 } else { 2 };
        let soc = layout.speed_bound.is_some();
        let m = if soc { 4 } else { 1 };

        // P (upper triangle): diag(2, 2, 2) in (u, σ = √w δ).
        let p_diag = vec![2.0; n];
        let p = CscMatrix::new(n, n, (0..=n).collect(), (0..n).collect(), p_diag);

        // A, column by column: u_x -> rows {0, 1?}, u_y -> rows {0, 2?}, δ -> row 0.
        let mut colptr = vec![0];
        let mut rowval = Vec::new();
        let mut a_values = Vec::new();
        for col in 0..2 {
            rowval.push(0);
            a_values.push(1.0);
            if soc {
                rowval.push(1 + col + 1);
                a_values.push(-1.0);
            }
            colptr.push(rowval.len());
        }
        if let Some(w) = layout.slack_weight {
            rowval.push(0);
            a_values.push(-1.0 / w.sqrt());
            colptr.push(rowval.len());
        }
        let a = CscMatrix::new(m, n, colptr, rowval, a_values.clone());
        let mut b_values = vec![0.0; m];
        let mut cones: Vec<SupportedConeT<f64>> = vec![NonnegativeConeT(1)];
        if let Some(v) = layout.speed_bound {
            b_values[1] = v;
            cones.push(SecondOrderConeT(3));
        }
        let q = vec![0.0; n];
        let tolerance = if soc { CONE_QP_TOLERANCE } else { QP_TOLERANCE };
        let solver = DefaultSolver::new(&p, &q, &a, &b_values, &cones, settings(tolerance)).ok()?;
        Some(Self {
            layout,
            solver,
            a_values,
            b_values,
        })
    }

    /// How the data of one solve is conditioned: the coverage row is divided
    /// by its norm `‖[a, -1/√w]‖` (`row`), and the variables by `scale`, the
    /// distance from the origin to the row's boundary when the row excludes
    /// the origin (`b > 0`). The solver then sees the same canonical problem
    /// every tick, projecting the origin onto a half-space at distance 1, so
    /// its tolerance is relative to the command's size and its iteration
    /// count does not drift with the units of `a` and `b`. When `b ≤ 0` the
    /// answer is `u = 0` and the scale is its floor: the half-space then
    /// lies far around the origin, and what the solver leaves off 0 shrinks
    /// with the scale.
    fn scaling(&self, a: Vec2, b: f64, weight: Option<f64>) -> (f64, f64) {
        let slack = weight.map_or(0.0, |w| 1.0 / w);
        let norm = (a.norm_squared() + slack).sqrt();
        if !(norm.is_finite() && norm > MIN_ROW_NORM) {
            // Eq. (19) with a = 0: infeasible if b > 0, trivial otherwise.
            return (1.0, 1.0);
        }
        let floor = MIN_SCALE * self.layout.speed_bound.unwrap_or(1.0);
        (1.0 / norm, (b / norm).max(floor))
    }

    /// The layout.
    pub fn layout(&self) -> QpLayout {
        self.layout
    }

    /// Solves `min ||u||² (+ w δ²)` s.t. `-aᵀu ≥ b (- δ)` (and the speed bound).
    pub fn solve(&mut self, a: Vec2, b: f64) -> QpSolution {
        self.solve_weighted(a, b, self.layout.slack_weight.unwrap_or(1.0))
    }

    /// [`CoverageQp::solve`] with the slack weight `w` of this solve instead
    /// of the layout's (ignored without slack). A weight that is not
    /// positive and finite is a [`QpStatus::Failed`].
    pub fn solve_weighted(&mut self, a: Vec2, b: f64, w: f64) -> QpSolution {
        let weight = self.layout.slack_weight.map(|_| w);
        let safe = |status| QpSolution {
            u: Vec2::zeros(),
            delta: 0.0,
            status,
            iterations: 0,
        };
        let weight_ok = weight.is_none_or(|w| w.is_finite() && w > 0.0);
        if !(a.x.is_finite() && a.y.is_finite() && b.is_finite() && weight_ok) {
            return safe(QpStatus::Failed);
        }
        let soc = self.layout.speed_bound.is_some();
        let (row, scale) = self.scaling(a, b, weight);
        // Values in CSC order (see `new`).
        let stride = if soc { 2 } else { 1 };
        self.a_values[0] = a.x * row;
        self.a_values[stride] = a.y * row;
        if let Some(w) = weight {
            self.a_values[2 * stride] = -row / w.sqrt();
        }
        self.b_values[0] = -b * row / scale;
        if let Some(v) = self.layout.speed_bound {
            self.b_values[1] = v / scale;
        }
        if self.solver.update_A(&self.a_values).is_err()
            || self.solver.update_b(&self.b_values).is_err()
        {
            return safe(QpStatus::Failed);
        }
        self.solver.solve();
        let sol = &self.solver.solution;
        let status = match sol.status {
            SolverStatus::Solved => QpStatus::Solved,
            SolverStatus::AlmostSolved => QpStatus::AlmostSolved,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                return safe(QpStatus::Infeasible)
            }
            _ => return safe(QpStatus::Failed),
        };
        let u = Vec2::new(sol.x[0], sol.x[1]) * scale;
        let delta = match weight {
            Some(w) => sol.x[2] * scale / w.sqrt(),
            None => 0.0,
        };
        if !(u.x.is_finite() && u.y.is_finite() && delta.is_finite()) {
            return safe(QpStatus::Failed);
        }
        QpSolution {
            u,
            delta,
            status,
            iterations: sol.iterations,
        }
    }
}
