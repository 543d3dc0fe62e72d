//! Where a neighbour can be: on the arena (a robot's position is projected
//! onto it, as the cells are made); from its last position taken, no
//! farther than the scenario's limits let it move in the ticks between; and
//! near the grid cell the world's clock puts it in.

use coverage_geometry::{Rect, Vec2};
use coverage_wire::{NeighbourGrid, PositionMsg};

/// Slack of the physical checks of a neighbour's position, as a share of
/// the arena's diagonal: genuine positions lie on the arena (projected
/// onto it) and move by what the limits allow, up to rounding.
pub const POSITION_TOLERANCE: f64 = 1e-9;

/// The arena, how far a position may move per tick, and the slack of both.
#[derive(Debug, Clone)]
pub(crate) struct Reach {
    domain: Rect,
    /// How far a robot's position may move in one tick (m; infinite when
    /// nothing limits its speed).
    max_step: f64,
    slack: f64,
}

impl Reach {
    /// The arena `domain` alone: no speed limit.
    pub fn new(domain: &Rect) -> Self {
        Self {
            domain: *domain,
            max_step: f64::INFINITY,
            slack: POSITION_TOLERANCE * domain.diagonal(),
        }
    }

    /// The same, with at most `max_step` (m) per tick (not finite or
    /// negative: none).
    pub fn with_max_step(mut self, max_step: f64) -> Self {
        self.max_step = if max_step.is_finite() && max_step >= 0.0 {
            max_step
        } else {
            f64::INFINITY
        };
        self
    }

    /// Whether `m` is a place its sender can be, given `last`, its last
    /// position taken; one more than `stale` ticks old is too long ago to
    /// judge by (the robot may have rejoined elsewhere).
    pub fn allows(&self, m: &PositionMsg, last: Option<&PositionMsg>, stale: u64) -> bool {
        let p = Vec2::from(m.point);
        if !self.domain.contains(p, self.slack) {
            return false;
        }
        let Some(old) = last else {
            return true;
        };
        let ticks = m.tick.saturating_sub(old.tick);
        if ticks > stale {
            return true;
        }
        // (0 · ∞ is no distance: a repeat of the tick must be where it was.)
        let moved = if ticks == 0 {
            0.0
        } else {
            self.max_step * ticks as f64
        };
        (p - Vec2::from(old.point)).norm() <= moved + self.slack
    }

    /// Whether `m` lies within one grid cell, and what the limits let its
    /// sender move in `ticks`, of `cell` (row-major), the cell the world's
    /// clock puts it in. (The clock's cell and the position's differ by a
    /// cell at most for float rounding on a border, and by what it moved
    /// between their ticks.) Nothing limits a robot's speed: anywhere.
    pub fn near_cell(&self, m: &PositionMsg, grid: &NeighbourGrid, cell: u32, ticks: u64) -> bool {
        let moved = self.max_step * ticks as f64 / grid.size;
        if !moved.is_finite() || moved > f64::from(grid.nx.max(grid.ny)) {
            return true;
        }
        let nx = i64::from(grid.nx.max(1));
        let (cx, cy) = (i64::from(cell) % nx, i64::from(cell) / nx);
        let at = grid.cell_of(m.point);
        let reach = 1 + moved.ceil() as i64;
        (i64::from(at.x) - cx).abs() <= reach && (i64::from(at.y) - cy).abs() <= reach
    }
}
