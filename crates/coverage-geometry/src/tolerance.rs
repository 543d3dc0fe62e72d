/// Tolerances of the cell computation, each relative to the domain's diagonal.
///
/// All comparisons in this crate use these; there is no bare epsilon in an
/// algorithm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeometryTolerances {
    /// Two robots closer than `coincident · diagonal` are treated as
    /// coincident (their bisector is replaced by the id tie-break).
    pub coincident: f64,
    /// A vertex within `on_line · diagonal` of a clipping line counts as on it.
    pub on_line: f64,
    /// Consecutive vertices closer than `merge · diagonal` are merged, and an
    /// edge shorter than this has no positive length (no Delaunay neighbour).
    pub merge: f64,
    /// A site may lie this far (relative) outside the domain and still be
    /// accepted as on its boundary.
    pub outside: f64,
}

impl Default for GeometryTolerances {
    fn default() -> Self {
        Self {
            coincident: 1e-12,
            on_line: 1e-13,
            merge: 1e-12,
            outside: 1e-12,
        }
    }
}
