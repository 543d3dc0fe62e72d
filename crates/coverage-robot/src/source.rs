//! Integrals a driver already has, for a brain to take instead of
//! integrating again.

use coverage_geometry::Cell;
use coverage_integrals::CellIntegrals;

/// Where a brain may find its cell's integrals already computed: in one
/// process with the run's observer, which integrates every cell of a tick
/// (`coverage-sim`'s memo). A source answers only for the very same cell,
/// time and density version, so that what it gives is the same bits as
/// integrating; over a network there is none.
pub trait IntegralsSource: Send + Sync + std::fmt::Debug {
    /// The integrals of `cell` at `t` under density `version` into `out`,
    /// if the very same cell was integrated; returns whether it was.
    fn integrals_of(&self, cell: &Cell, t: f64, version: u32, out: &mut CellIntegrals) -> bool;
}
