//! How often each law status occurred over a run.

use serde::Serialize;

/// How often each law status occurred (robot-ticks).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct StatusCounts {
    /// Normal commands.
    pub ok: usize,
    /// Infeasible QPs (safe stop).
    pub infeasible: usize,
    /// Failed solves or non-finite values (safe stop).
    pub failed: usize,
    /// Missing neighbour data (Lee–Neumann).
    pub missing_neighbor_data: usize,
    /// Empty cells or coincident ties (Lloyd used).
    pub degenerate: usize,
    /// Safety constraints that could not all hold (least-violating command).
    pub unsafe_fallback: usize,
    /// The robot lacked the density version its pose named (no motion).
    pub missing_density: usize,
}

impl StatusCounts {
    /// Counts one command's status code (see `CommandMsg::status`).
    pub fn add_code(&mut self, code: u8) {
        match code {
            0 => self.ok += 1,
            1 => self.infeasible += 1,
            3 => self.missing_neighbor_data += 1,
            4 => self.degenerate += 1,
            5 => self.unsafe_fallback += 1,
            coverage_core::robot::STATUS_MISSING_DENSITY => self.missing_density += 1,
            _ => self.failed += 1,
        }
    }
}
