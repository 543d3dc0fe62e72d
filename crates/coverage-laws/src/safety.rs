//! Composable safety in the per-robot QP: a speed bound (second-order
//! cone), pairwise collision barriers and arena-wall barriers, each a hard
//! constraint; only the coverage constraint keeps its slack.
//!
//! The QP (variables `u`, and the scaled coverage slack `σ`):
//!
//! ```text
//! min ||u - u_ref||² + σ²
//! s.t. coverage (min_energy only):  aᵀu - σ/√w ≤ -b
//!      walls:   u_x ≥ -γ_w (x - x_min - m),  -u_x ≥ -γ_w (x_max - m - x),  same in y
//!      pairs:   -Δ_ijᵀ u ≤ (γ/4) D² h_ij³,   h_ij = (||Δ_ij||² - D²) / D²,  Δ_ij = x_i - x_j
//!      obstacles: -n_kᵀ u ≤ γ_w (d_k - m),  d_k the distance to obstacle k, n_k its gradient
//!      speed:   ||u|| ≤ v_max
//! ```
//!
//! The obstacle rows are the wall rows' generalisation (a wall is a
//! half-plane, an obstacle a convex polygon, whose distance is convex and
//! differentiable outside it): `h_k = d_k - m ≥ 0` with `ḣ_k = n_kᵀ u ≥ -γ_w h_k`,
//! the same margin and rate as the walls. They are in force with or without
//! a `[safety]` table ([`crate::Controller::guarded`]).
//!
//! With `u_ref = 0` and the coverage row this is eq. (18) with safety; for
//! the other laws the coverage row is switched off and `u_ref` is the law's
//! command, which makes the QP a minimally invasive safety filter. Each
//! robot takes half of each pairwise condition `ḣ_ij ≥ -γ h_ij³`
//! (`ḣ_ij = 2Δ_ijᵀ(u_i - u_j)/D²`), so the pair holds it when both do.
//! The barrier is normalised by `D²`, so `γ` is in 1/s.
//!
//! The pattern is fixed (a fixed number of pair rows, unused ones switched
//! off as `0 ≤ 1`), so every tick only updates values in place.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSolver, IPSolver, NonnegativeConeT, SecondOrderConeT, SolverStatus, SupportedConeT,
};
use serde::{Deserialize, Serialize};

use crate::qp::{settings, CONE_QP_TOLERANCE};
use crate::{QpSolution, QpStatus, Vec2};

/// The scenario's `[safety]` table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SafetyParams {
    /// `D_s`: the smallest allowed distance between two controlled points (m).
    pub safety_distance: f64,
    /// `γ` of the pairwise barrier `ḣ ≥ -γ h³` (1/s, `h` normalised by D²).
    #[serde(default = "defaults::gamma")]
    pub gamma: f64,
    /// Distance the controlled points keep from the walls (m).
    #[serde(default = "defaults::wall_margin")]
    pub wall_margin: f64,
    /// `γ_w` of the wall barriers `ḣ ≥ -γ_w h` (1/s).
    #[serde(default = "defaults::wall_gamma")]
    pub wall_gamma: f64,
    /// Optional speed bound `||u|| ≤ v_max` (m/s), as a second-order cone.
    #[serde(default)]
    pub max_speed: Option<f64>,
    /// Robots within this many safety distances take part in the barriers.
    #[serde(default = "defaults::range")]
    pub range: f64,
}

mod defaults {
    pub fn gamma() -> f64 {
        5.0
    }
    pub fn wall_margin() -> f64 {
        0.06
    }
    pub fn wall_gamma() -> f64 {
        2.0
    }
    pub fn range() -> f64 {
        3.0
    }
}

/// Why safety parameters are invalid; names the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("safety.{field}: expected {expected}, got {got}")]
pub struct SafetyError {
    /// The field.
    pub field: &'static str,
    /// What was expected.
    pub expected: &'static str,
    /// What was given.
    pub got: f64,
}

impl SafetyParams {
    /// Checks every field.
    ///
    /// # Errors
    /// [`SafetyError`] naming the first invalid field.
    pub fn validate(&self) -> Result<(), SafetyError> {
        let positive = |field, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(SafetyError {
                    field,
                    expected: "a positive finite number",
                    got: v,
                })
            }
        };
        positive("safety_distance", self.safety_distance)?;
        positive("gamma", self.gamma)?;
        positive("wall_gamma", self.wall_gamma)?;
        positive("range", self.range)?;
        if !(self.wall_margin.is_finite() && self.wall_margin >= 0.0) {
            return Err(SafetyError {
                field: "wall_margin",
                expected: "a non-negative finite number",
                got: self.wall_margin,
            });
        }
        if let Some(v) = self.max_speed {
            positive("max_speed", v)?;
        }
        Ok(())
    }
}

/// The pair rows the QP has room for (the nearest robots first).
pub const MAX_PAIRS: usize = 10;

/// The obstacle rows the QP has room for (the nearest obstacles first).
pub const MAX_OBSTACLE_ROWS: usize = 8;

/// One obstacle as a robot's barrier sees it: the distance from the
/// controlled point (negative inside) and the unit vector along which it
/// grows fastest (away from the obstacle).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clearance {
    /// Signed distance (m).
    pub distance: f64,
    /// Unit gradient of the distance.
    pub normal: Vec2,
}

/// How the controlled points keep from the obstacles: the walls' margin and
/// rate (`wall_margin`, `wall_gamma` of `[safety]`, or their defaults).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObstacleParams {
    /// Distance the controlled points keep from every obstacle (m).
    pub margin: f64,
    /// `γ_w` of the barrier `ḣ ≥ -γ_w h` (1/s).
    pub gamma: f64,
    /// A bound on `‖u‖` while obstacles are in force: the speed below which
    /// the world's actuator limits leave the command as it is (a wheel limit
    /// that bent a command could bend it into an obstacle). `None`: the
    /// limits keep the command's direction.
    pub max_speed: Option<f64>,
}

impl ObstacleParams {
    /// The walls' margin and rate of `safety`, or their defaults.
    pub fn from_safety(safety: Option<&SafetyParams>) -> Self {
        match safety {
            Some(s) => Self {
                margin: s.wall_margin,
                gamma: s.wall_gamma,
                max_speed: None,
            },
            None => Self {
                margin: defaults::wall_margin(),
                gamma: defaults::wall_gamma(),
                max_speed: None,
            },
        }
    }
}

/// Appends the obstacle rows (`row · u ≤ rhs`) of the nearest
/// [`MAX_OBSTACLE_ROWS`] obstacles in `clearances` to `rows`.
pub fn obstacle_rows(p: &ObstacleParams, clearances: &[Clearance], rows: &mut SafetyRows) {
    let mut near: Vec<&Clearance> = clearances
        .iter()
        .filter(|c| c.distance.is_finite())
        .collect();
    // By distance, ties by the normal: rows do not depend on input order.
    near.sort_by(|a, b| {
        a.distance
            .total_cmp(&b.distance)
            .then(a.normal.x.total_cmp(&b.normal.x))
            .then(a.normal.y.total_cmp(&b.normal.y))
    });
    for c in near.into_iter().take(MAX_OBSTACLE_ROWS) {
        rows.rows.push((
            [-c.normal.x, -c.normal.y],
            p.gamma * (c.distance - p.margin),
        ));
    }
}

/// What one robot's safety constraints see.
#[derive(Debug, Clone, Copy)]
pub struct SafetyInput<'a> {
    /// The robot's controlled point.
    pub position: Vec2,
    /// Nearby robots' controlled points.
    pub others: &'a [Vec2],
    /// Arena corners `[x_min, y_min]`, `[x_max, y_max]`.
    pub arena: [Vec2; 2],
    /// The obstacles, as seen from the controlled point.
    pub obstacles: &'a [Clearance],
}

/// The constraint rows of one solve, in the layout of [`SafeQp`].
#[derive(Debug, Clone, PartialEq)]
pub struct SafetyRows {
    /// `A` rows over `(u_x, u_y)` with right-hand sides: `row · u ≤ rhs`.
    pub rows: Vec<([f64; 2], f64)>,
}

/// Builds the wall and pair rows (`row · u ≤ rhs`) for `input`.
pub fn safety_rows(p: &SafetyParams, input: &SafetyInput<'_>) -> SafetyRows {
    let x = input.position;
    let [lo, hi] = input.arena;
    let m = p.wall_margin;
    let gw = p.wall_gamma;
    let mut rows = vec![
        ([-1.0, 0.0], gw * (x.x - lo.x - m)),
        ([1.0, 0.0], gw * (hi.x - m - x.x)),
        ([0.0, -1.0], gw * (x.y - lo.y - m)),
        ([0.0, 1.0], gw * (hi.y - m - x.y)),
    ];
    let d2 = p.safety_distance * p.safety_distance;
    let mut near: Vec<(f64, Vec2)> = input
        .others
        .iter()
        .map(|q| ((x - q).norm_squared(), x - q))
        .filter(|(r2, _)| *r2 <= (p.range * p.safety_distance).powi(2) && *r2 > 0.0)
        .collect();
    // Sorted by distance, ties broken by the offset itself, so that the rows
    // (and so the solution, to the last bit) do not depend on the order in
    // which the robot heard its neighbours.
    near.sort_by(|a, b| {
        a.0.total_cmp(&b.0)
            .then(a.1.x.total_cmp(&b.1.x))
            .then(a.1.y.total_cmp(&b.1.y))
    });
    for (r2, delta) in near.into_iter().take(MAX_PAIRS) {
        let h = (r2 - d2) / d2;
        rows.push(([-delta.x, -delta.y], 0.25 * p.gamma * d2 * h * h * h));
    }
    SafetyRows { rows }
}

/// The per-robot QP with safety rows, built once and updated every tick.
pub struct SafeQp {
    solver: DefaultSolver<f64>,
    /// Rows of the layout: coverage, 4 walls, `MAX_PAIRS` pairs, the
    /// obstacle rows (then the cone).
    linear_rows: usize,
    slack_scale: f64,
    /// Eq. (19): the coverage row is hard (no slack).
    hard_coverage: bool,
    speed: Option<f64>,
    a_values: Vec<f64>,
    b_values: Vec<f64>,
    q: Vec<f64>,
}

impl std::fmt::Debug for SafeQp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SafeQp")
            .field("speed", &self.speed)
            .finish_non_exhaustive()
    }
}

/// Rows of the layout without obstacles: coverage, 4 walls, `MAX_PAIRS`
/// pairs (then the cone).
const BASE_ROWS: usize = 1 + 4 + MAX_PAIRS;

impl SafeQp {
    /// A QP with the coverage slack weight `w` (`None`: the coverage row is
    /// hard, eq. (19)) and an optional speed bound. `None` if clarabel
    /// refuses the set-up (non-positive `w` or bound).
    pub fn new(slack_weight: Option<f64>, max_speed: Option<f64>) -> Option<Self> {
        Self::with_obstacle_rows(slack_weight, max_speed, 0)
    }

    /// As [`SafeQp::new`], with room for `obstacles` obstacle rows (at
    /// most [`MAX_OBSTACLE_ROWS`]; without any, the layout and so every
    /// solution is that of [`SafeQp::new`]).
    pub fn with_obstacle_rows(
        slack_weight: Option<f64>,
        max_speed: Option<f64>,
        obstacles: usize,
    ) -> Option<Self> {
        let linear = BASE_ROWS + obstacles.min(MAX_OBSTACLE_ROWS);
        let hard_coverage = slack_weight.is_none();
        let slack_weight = slack_weight.unwrap_or(1.0);
        if !(slack_weight.is_finite() && slack_weight > 0.0)
            || max_speed.is_some_and(|v| !(v.is_finite() && v > 0.0))
        {
            return None;
        }
        let n = 3;
        let m = linear + if max_speed.is_some() { 3 } else { 0 };
        let p = CscMatrix::new(n, n, vec![0, 1, 2, 3], vec![0, 1, 2], vec![2.0; 3]);
        // Columns u_x, u_y: every linear row, then the cone row; σ: row 0.
        let mut colptr = vec![0];
        let mut rowval = Vec::new();
        let mut a_values = Vec::new();
        for col in 0..2 {
            for r in 0..linear {
                rowval.push(r);
                a_values.push(0.0);
            }
            if max_speed.is_some() {
                rowval.push(linear + 1 + col);
                a_values.push(-1.0);
            }
            colptr.push(rowval.len());
        }
        let slack_scale = 1.0 / slack_weight.sqrt();
        rowval.push(0);
        a_values.push(-slack_scale);
        colptr.push(rowval.len());
        let a = CscMatrix::new(m, n, colptr, rowval, a_values.clone());
        let mut b_values = vec![1.0; m];
        let mut cones: Vec<SupportedConeT<f64>> = vec![NonnegativeConeT(linear)];
        if let Some(v) = max_speed {
            b_values[linear] = v;
            b_values[linear + 1] = 0.0;
            b_values[linear + 2] = 0.0;
            cones.push(SecondOrderConeT(3));
        }
        let q = vec![0.0; n];
        let solver =
            DefaultSolver::new(&p, &q, &a, &b_values, &cones, settings(CONE_QP_TOLERANCE)).ok()?;
        Some(Self {
            solver,
            linear_rows: linear,
            slack_scale,
            hard_coverage,
            speed: max_speed,
            a_values,
            b_values,
            q,
        })
    }

    /// Solves with `u_ref`, the coverage row `(a, b)` (`None`: switched off)
    /// and the safety rows. If they cannot all hold (a robot already inside
    /// another's safety distance, squeezed from both sides), it returns the
    /// least-violating command with [`QpStatus::Infeasible`]: the one that
    /// makes no barrier worse. If even that fails, zero.
    pub fn solve(
        &mut self,
        u_ref: Vec2,
        coverage: Option<(Vec2, f64)>,
        safety: &SafetyRows,
    ) -> QpSolution {
        let safe = |status| QpSolution {
            u: Vec2::zeros(),
            delta: 0.0,
            status,
            iterations: 0,
        };
        let finite = u_ref.x.is_finite()
            && u_ref.y.is_finite()
            && coverage.is_none_or(|(a, b)| a.x.is_finite() && a.y.is_finite() && b.is_finite())
            && safety
                .rows
                .iter()
                .all(|(r, v)| r[0].is_finite() && r[1].is_finite() && v.is_finite());
        if !finite {
            return safe(QpStatus::Failed);
        }
        let linear = self.linear_rows;
        let stride = linear + if self.speed.is_some() { 1 } else { 0 };
        // Every linear row off (0 ≤ 1) unless set below.
        for r in 0..linear {
            self.a_values[r] = 0.0;
            self.a_values[stride + r] = 0.0;
            self.b_values[r] = 1.0;
        }
        match coverage {
            Some((a, b)) => {
                self.a_values[0] = a.x;
                self.a_values[stride] = a.y;
                self.b_values[0] = -b;
                self.a_values[2 * stride] = if self.hard_coverage {
                    0.0
                } else {
                    -self.slack_scale
                };
            }
            None => self.a_values[2 * stride] = 0.0,
        }
        for (k, (row, rhs)) in safety.rows.iter().take(linear - 1).enumerate() {
            self.a_values[1 + k] = row[0];
            self.a_values[stride + 1 + k] = row[1];
            self.b_values[1 + k] = *rhs;
        }
        self.q[0] = -2.0 * u_ref.x;
        self.q[1] = -2.0 * u_ref.y;
        if self.solver.update_A(&self.a_values).is_err()
            || self.solver.update_b(&self.b_values).is_err()
            || self.solver.update_q(&self.q).is_err()
        {
            return safe(QpStatus::Failed);
        }
        self.solver.solve();
        let infeasible = matches!(
            self.solver.solution.status,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible
        );
        if infeasible {
            // The least-violating command: every safety row relaxed to "no
            // worse than now" (right-hand side at least 0, which u = 0
            // meets), so the robot still moves where it safely can.
            for k in 0..safety.rows.len().min(linear - 1) {
                self.b_values[1 + k] = self.b_values[1 + k].max(0.0);
            }
            // Eq. (19)'s hard coverage row may be what cannot hold (with a
            // speed bound it asks more than the bound allows): it takes the
            // slack for this solve, so the robot still goes the coverage
            // row's way as far as the safety rows let it.
            if coverage.is_some() && self.hard_coverage {
                self.a_values[2 * stride] = -self.slack_scale;
                if self.solver.update_A(&self.a_values).is_err() {
                    return safe(QpStatus::Failed);
                }
            }
            if self.solver.update_b(&self.b_values).is_err() {
                return safe(QpStatus::Failed);
            }
            self.solver.solve();
        }
        let sol = &self.solver.solution;
        let status = match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved if infeasible => QpStatus::Infeasible,
            SolverStatus::Solved => QpStatus::Solved,
            SolverStatus::AlmostSolved => QpStatus::AlmostSolved,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                return safe(QpStatus::Infeasible)
            }
            _ => return safe(QpStatus::Failed),
        };
        let u = Vec2::new(sol.x[0], sol.x[1]);
        let delta = if coverage.is_some() && !self.hard_coverage {
            sol.x[2] * self.slack_scale
        } else {
            0.0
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
