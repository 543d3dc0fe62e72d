//! `min_energy_swarm`: the paper's minimum-energy idea applied to the
//! swarm's cost instead of each robot's own term.
//!
//! With `e_i = x_i - G_i` and `J = Σ_i J_i`, `J_i = ½ ||e_i||²`, robot `i`'s
//! velocity changes `J` through its own term and through its Delaunay
//! neighbours' (their cells move with it):
//!
//! ```text
//! ∂J/∂x_i = (I - ∂G_i/∂x_i)ᵀ e_i - Σ_{j ∈ N_i} (∂G_j/∂x_i)ᵀ e_j
//! ```
//!
//! The second sum is what the paper's Props. 4 and 6 leave out. Neighbour
//! `j` alone knows `(∂G_j/∂x_i)ᵀ e_j` (its own cell), so it sends it to `i`
//! ([`neighbour_terms`]); `i` needs nothing else. Each robot then asks for
//! its share of `dJ/dt ≤ -γ J`:
//!
//! ```text
//! min ||u - ∂G_i/∂t||² + δ² / (2ρ J_i)
//! s.t. (∂J/∂x_i)ᵀ u - e_iᵀ ∂G_i/∂t ≤ -γ J_i + δ
//! ```
//!
//! Summed over the robots the constraints give `dJ/dt ≤ -γ J + Σ δ_i`. The
//! command stays as close as it can to the centroid's own motion (which
//! it must follow anyway), and the slack's weight is relative to `J_i`, so
//! the trade-off does not depend on the arena's units: near its centroid a
//! robot's command is linear in `e_i` (no cube root, no chatter), and where
//! moving barely changes `J` (`∂J/∂x_i ≈ 0`) the slack, not a huge command,
//! takes up the demand. In `u_c = u - ∂G_i/∂t` this is the single-row QP of
//! [`crate::CoverageQp`] with a per-solve weight.

use coverage_integrals::CellIntegrals;

use crate::{Mat2, Vec2};

/// Added to `2ρ J_i` in the slack's inverse weight (m²): a robot exactly at
/// its centroid still gets a finite weight, and the QP a row it can scale.
pub const SWARM_SLACK_FLOOR: f64 = 1e-12;

/// What robot `i` sends its neighbours: for each `j` of its Delaunay
/// neighbours, `(∂G_i/∂x_j)ᵀ e_i`, sorted by `j`.
pub fn neighbour_terms(g: &CellIntegrals) -> impl Iterator<Item = (u32, Vec2)> + '_ {
    let e = g.error();
    g.dg_dx_neighbors
        .iter()
        .map(move |(j, block)| (*j, block.transpose() * e))
}

/// `∂J/∂x_i` from the robot's integrals and its neighbours' terms
/// (`(j, (∂G_j/∂x_i)ᵀ e_j)`), summed in the order of `g.dg_dx_neighbors`;
/// also whether every neighbour's term was there (a missing one counts 0).
pub fn swarm_gradient(g: &CellIntegrals, terms: &[(u32, Vec2)]) -> (Vec2, bool) {
    let mut grad = (Mat2::identity() - g.dg_dx_self).transpose() * g.error();
    let mut complete = true;
    for (j, _) in &g.dg_dx_neighbors {
        match terms.iter().find(|(k, _)| k == j) {
            Some((_, v)) => grad -= v,
            None => complete = false,
        }
    }
    (grad, complete)
}

/// The QP's data in `u_c = u - ∂G_i/∂t`: the row `a = ∂J/∂x_i`, the demand
/// `b = γ J_i - e_iᵀ ∂G_i/∂t + aᵀ ∂G_i/∂t`, and the slack weight
/// `1 / (2ρ J_i + SWARM_SLACK_FLOOR)`, so that `-aᵀ u_c ≥ b - δ`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwarmRow {
    /// `∂J/∂x_i`.
    pub a: Vec2,
    /// The demand.
    pub b: f64,
    /// The slack weight of this tick.
    pub weight: f64,
    /// The feed-forward `∂G_i/∂t`, added to the solution.
    pub feed_forward: Vec2,
}

/// The row of robot `i`'s QP for decay rate `gamma` and relative slack `rho`.
pub fn swarm_row(g: &CellIntegrals, grad: Vec2, gamma: f64, rho: f64) -> SwarmRow {
    let e = g.error();
    let ff = g.dg_dt;
    SwarmRow {
        a: grad,
        b: gamma * g.j - e.dot(&ff) + grad.dot(&ff),
        weight: 1.0 / (2.0 * rho * g.j + SWARM_SLACK_FLOOR),
        feed_forward: ff,
    }
}
