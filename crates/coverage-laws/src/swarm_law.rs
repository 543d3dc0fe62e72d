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
//! takes up the demand. In `u_c = u - f_i` (below; `f_i = ∂G_i/∂t` when
//! β = 0) this is the single-row QP of [`crate::CoverageQp`] with a
//! per-solve weight.
//!
//! The centroid also moves because the robot and its neighbours do; with
//! `neighbour_feed_forward` β > 0 the preferred command is a share of the
//! first-order series of `(I - ∂G/∂x)⁻¹ w` (the centroids' motion when
//! every robot follows its own), from the neighbours' shared rates `w_j`:
//!
//! ```text
//! w_i = ∂G_i/∂t - κ_f e_i
//! f_i = w_i + β (∂G_i/∂x_i w_i + Σ_{j ∈ N_i} ∂G_i/∂x_j w_j)
//! ```
//!
//! and the QP is the same with `f_i` in place of `∂G_i/∂t`. The pull
//! `pull_gain` κ_f adds a feedback toward the centroid to what is fed
//! forward, so that far from the centroids (a scattered start) the robots
//! do not wait for the constraint alone to move them. With β = 1, `f_i` is
//! Lee–Neumann's eq. (9) at gain κ_f: the law is that gentler Lee–Neumann,
//! corrected by the least change that makes the robot's share of
//! `dJ/dt ≤ -γ J` hold (or pays for it with the slack). With κ_f = 0 the
//! rate is `∂G_i/∂t` to the bit.

use coverage_integrals::CellIntegrals;

use crate::{Heard, LawParams, Mat2, Vec2};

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
/// (`v = (∂G_j/∂x_i)ᵀ e_j` from each `j`), summed in the order of
/// `g.dg_dx_neighbors`; also whether every neighbour's term was there (a
/// missing one counts 0).
pub fn swarm_gradient(g: &CellIntegrals, heard: &[Heard]) -> (Vec2, bool) {
    let mut grad = (Mat2::identity() - g.dg_dx_self).transpose() * g.error();
    let mut complete = true;
    for (j, _) in &g.dg_dx_neighbors {
        match Heard::find(heard, *j) {
            Some(h) => grad -= h.v,
            None => complete = false,
        }
    }
    (grad, complete)
}

/// The rate a robot feeds forward and sends its neighbours (in
/// `TermsMsg::dg_dt`): `w_i = ∂G_i/∂t - κ_f e_i`, with `pull` κ_f; exactly
/// `∂G_i/∂t` when κ_f = 0.
pub fn shared_rate(g: &CellIntegrals, pull: f64) -> Vec2 {
    if pull == 0.0 {
        return g.dg_dt;
    }
    g.dg_dt - g.error() * pull
}

/// The preferred command `f_i` for feed-forward weight `beta` and pull
/// κ_f (see the module's text), the neighbours' `dg_dt` being their
/// [`shared_rate`]s; a neighbour not heard from adds nothing.
pub fn feed_forward(g: &CellIntegrals, heard: &[Heard], beta: f64, pull: f64) -> Vec2 {
    let own = shared_rate(g, pull);
    if beta == 0.0 {
        return own;
    }
    let mut series = g.dg_dx_self * own;
    for (j, block) in &g.dg_dx_neighbors {
        if let Some(h) = Heard::find(heard, *j) {
            series += block * h.dg_dt;
        }
    }
    own + series * beta
}

/// The QP's data in `u_c = u - f_i`: the row `a = ∂J/∂x_i`, the demand
/// `b = γ J_i - e_iᵀ ∂G_i/∂t + aᵀ f_i`, and the slack weight
/// `1 / (2ρ J_i + SWARM_SLACK_FLOOR)`, so that `-aᵀ u_c ≥ b - δ`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwarmRow {
    /// `∂J/∂x_i`.
    pub a: Vec2,
    /// The demand.
    pub b: f64,
    /// The slack weight of this tick.
    pub weight: f64,
    /// The feed-forward `f_i`, added to the solution.
    pub feed_forward: Vec2,
}

/// The row of robot `i`'s QP with `params`' decay rate γ, relative slack ρ
/// and feed-forward weight β, from its gradient and what it heard.
pub fn swarm_row(g: &CellIntegrals, grad: Vec2, params: &LawParams, heard: &[Heard]) -> SwarmRow {
    let e = g.error();
    let (gamma, rho) = (params.decay_rate, params.relative_slack);
    let ff = feed_forward(g, heard, params.neighbour_feed_forward, params.pull_gain);
    SwarmRow {
        a: grad,
        b: gamma * g.j - e.dot(&g.dg_dt) + grad.dot(&ff),
        weight: 1.0 / (2.0 * rho * g.j + SWARM_SLACK_FLOOR),
        feed_forward: ff,
    }
}
