//! Cortés et al. (2004): when a robot's partial knowledge fixes its cell.

use crate::Cell;

/// The radius a robot must know all robots within for its cell to be exact:
/// twice the distance from its site to its farthest vertex.
///
/// A robot j farther than this cannot cut the cell: the bisector with j lies
/// at distance `d_ij / 2` from the site, beyond every vertex.
pub fn required_radius(cell: &Cell) -> f64 {
    2.0 * cell.max_vertex_distance()
}

/// Whether a cell computed from every robot within `known_radius` of its site
/// is provably the exact cell: `known_radius ≥ 2 · max_v ||v - x_i||`.
///
/// # Examples
/// ```
/// use coverage_geometry::{CellBuilder, Rect, Vec2, is_certified};
/// let domain = Rect::new([0.0, 1.0], [0.0, 1.0]).unwrap();
/// let mut b = CellBuilder::default();
/// let cell = b.cell(&domain, 0, Vec2::new(0.25, 0.5), &[(1, Vec2::new(0.75, 0.5))]).unwrap();
/// // The cell is [0, 0.5] × [0, 1]; its farthest vertices are at
/// // sqrt(0.25² + 0.5²) ≈ 0.559 from the robot, so 1.118 m must be known.
/// assert!(is_certified(&cell, 1.12));
/// assert!(!is_certified(&cell, 1.11));
/// ```
pub fn is_certified(cell: &Cell, known_radius: f64) -> bool {
    known_radius >= required_radius(cell)
}
