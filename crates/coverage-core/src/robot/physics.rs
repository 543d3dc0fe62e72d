//! Where a neighbour can be: on the arena (a robot's position is projected
//! onto it, as the cells are made) and, from its last position taken, no
//! farther than the scenario's limits let it move in the ticks between.

use coverage_geometry::{Rect, Vec2};
use coverage_wire::PositionMsg;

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
}
