//! Which bumps a cell can leave out: a bound on everything a bump adds to
//! the cell's integrals, against a lower bound of the cell's own mass.
//!
//! # The bound
//! Let the cell `V` (convex, with the site `x_i` inside) lie in the box
//! `[lo, hi]` of width `W` and height `H`, and let bump `k` be
//! `w exp(-||q - c||² / s)` with `w ≥ 0` (weights never go negative), at
//! most `d_far` from any point of the box.
//!
//! Every term the integrator adds for the bump belongs to a node `q` of a
//! contour integral `∮ F dy`, with `F(q) = ∫_{x_i}^{q_x} f(x, q_y) phi_k(x,
//! q_y) dx`. The segment from `(x_i, q_y)` to `q` lies in the box; if it is
//! `d` from `c`, then `|F| ≤ W · max|f| · w exp(-d²/s)`, and the weights
//! `|dy|` of all nodes sum to `2H`. The rates have `|∂phi_k/∂t| ≤ ρ phi_k`
//! with `ρ = |w'|/w + 2 |c'| d_far / s`. The edge integrals of `phi_k` (for
//! `∂G_i/∂x_j`) weigh each node by its length, `P` in all (the perimeter),
//! and `phi_k(q) ≤ w exp(-d²/s)` there too. So with `R` the farthest corner
//! of the box from the site, the nodes that are at least `d` from `c`
//! together add at most
//! - `S = 2 H W w exp(-d²/s)` times `1`, `R`, `R²` to `m_i`,
//!   `∫ (q - x_i) phi` and `∫ ||q - x_i||² phi`, and `ρ S` times the same to
//!   their rates;
//! - `P w exp(-d²/s)` times `1`, `R`, `R²` to the line moments of the edges.
//!
//! With obstacles the integrals are over the free region, the cell's
//! minus its holes' (convex parts of the cell, so inside its box, each
//! with a perimeter below `P`): the mass is bounded below on the free area,
//! and each hole's contour adds at most as much as the cell's, so the
//! budget below is divided by `C = 1 + holes` as well (`C = 1` without).
//!
//! The bump's nodes are left out from the distance `d` at which
//! `(1 + τ ρ) S ≤ ε m_lo / (B C)` and `P w exp(-d²/s) ≤ ε b_lo / (B C)` (the whole
//! bump when the box is that far), where `ε` = [`CULL_TOLERANCE`], `τ` =
//! [`CULL_RATE_SCALE`], `B` is the number of bumps in the frame (so that all
//! of them together stay within `ε`), and `m_lo`, `b_lo` are lower bounds of
//! the cell's mass and of the integral of `phi` along its boundary, from
//! `phi ≥ base + Σ_k w_k exp(-d_far,k² / s_k)` on the box. So what culling
//! leaves out is below `ε` of the cell's own mass (of `m R`, `m R²`; per `τ`
//! for rates) and of its boundary's: far inside the integrals' documented
//! accuracy (1e-9 relative).

use coverage_density::DensityFrame;
use coverage_geometry::Cell;

use crate::Vec2;

/// What all the bumps a cell leaves out may add together, relative to the
/// cell's own values.
pub const CULL_TOLERANCE: f64 = 1e-13;

/// The time scale (seconds) at which a rate is compared with a value: a
/// bump's rate terms count as its value terms times `1 + τ ρ`.
pub const CULL_RATE_SCALE: f64 = 1.0;

/// What a cell's culling needs of its shape.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CellBox {
    lo: Vec2,
    hi: Vec2,
    area: f64,
    perimeter: f64,
    /// The contours integrated: the cell's and one per hole.
    contours: f64,
}

impl CellBox {
    /// The box of `cell`'s vertices, the area of its free region (all of
    /// it without obstacles: the mass is integrated over that), its
    /// perimeter, and how many holes are integrated with it.
    pub(crate) fn of(cell: &Cell, free_area: f64, holes: usize) -> Self {
        let mut lo = Vec2::repeat(f64::INFINITY);
        let mut hi = Vec2::repeat(f64::NEG_INFINITY);
        for v in &cell.vertices {
            lo = lo.inf(v);
            hi = hi.sup(v);
        }
        let perimeter = cell.edges().map(|e| e.length()).sum();
        Self {
            lo,
            hi,
            area: free_area,
            perimeter,
            contours: (1 + holes) as f64,
        }
    }

    /// `d²` and `d_far²` of a point: to the box and to its farthest corner.
    fn distances2(&self, c: Vec2) -> (f64, f64) {
        let near = Vec2::new(
            c.x.clamp(self.lo.x, self.hi.x),
            c.y.clamp(self.lo.y, self.hi.y),
        );
        let far = Vec2::new(
            if c.x - self.lo.x > self.hi.x - c.x {
                self.lo.x
            } else {
                self.hi.x
            },
            if c.y - self.lo.y > self.hi.y - c.y {
                self.lo.y
            } else {
                self.hi.y
            },
        );
        ((near - c).norm_squared(), (far - c).norm_squared())
    }
}

/// For each bump of `frame`, into `cut2`: the squared distance from its
/// centre beyond which `cell` leaves it out, node by node (`inf`: never). A
/// node `q` of the contour integrals is left out for a bump when the
/// horizontal segment from the site to `q` (along which its antiderivative
/// runs) is at least that far from the bump's centre. A bump whose whole box
/// is that far is left out of the cell: its `cut2` is `-inf`. See the
/// module's bound, with `d` the segment's distance.
pub(crate) fn cut_distances(cell: &CellBox, frame: &DensityFrame, cut2: &mut Vec<f64>) {
    cut2.clear();
    let n = frame.bumps.len();
    // The lower bound of phi on the box.
    let mut floor = frame.base.max(0.0);
    for b in &frame.bumps {
        let (_, far2) = cell.distances2(b.center);
        floor += b.weight.max(0.0) * (-far2 / b.width).exp();
    }
    let budget = CULL_TOLERANCE / (n.max(1) as f64 * cell.contours);
    let area_budget = budget * floor * cell.area;
    let edge_budget = budget * floor * cell.perimeter;
    let (w, h) = (cell.hi.x - cell.lo.x, cell.hi.y - cell.lo.y);
    for b in &frame.bumps {
        let (d2, far2) = cell.distances2(b.center);
        let weight = b.weight.abs();
        // ρ w = |w'| + 2 w |c'| d_far / s (finite even for w = 0).
        let rho_w = b.weight_rate.abs() + 2.0 * weight * b.velocity.norm() * far2.sqrt() / b.width;
        // What the bump adds is at most `k · exp(-d²/s)` of the budget.
        let area = ratio(
            2.0 * h * w * (weight + CULL_RATE_SCALE * rho_w),
            area_budget,
        );
        let edge = ratio(cell.perimeter * weight, edge_budget);
        let cut = b.width * area.max(edge).ln();
        cut2.push(if d2 >= cut { f64::NEG_INFINITY } else { cut });
    }
}

/// `num / budget`, 0 for nothing to bound, infinite for no budget.
fn ratio(num: f64, budget: f64) -> f64 {
    if num == 0.0 {
        0.0
    } else if budget > 0.0 {
        num / budget
    } else {
        f64::INFINITY
    }
}

/// The squared distance from `c` to the segment from `(x0, y)` to
/// `(x1, y)`.
#[inline]
pub(crate) fn segment_distance2(c: Vec2, x0: f64, x1: f64, y: f64) -> f64 {
    let (lo, hi) = if x0 <= x1 { (x0, x1) } else { (x1, x0) };
    let gap = (c.x - hi).max(lo - c.x).max(0.0);
    let dy = y - c.y;
    gap * gap + dy * dy
}
