//! Clipped Voronoi cells for coverage control.
//!
//! A robot's cell is the set of points of a rectangular domain that are at
//! least as close to it as to any other robot. This crate computes that cell
//! as a convex counter-clockwise polygon whose every edge carries a label (a
//! wall of the domain or the bisector shared with one neighbour), decides
//! which robots are Delaunay neighbours (a shared edge of positive length), and
//! certifies from a robot's partial knowledge that its cell is exact
//! (Cortés, Martínez, Bullo 2004).
//!
//! Everything here is pure: no clock, no I/O, no allocation in the steady
//! state once a [`CellBuilder`] has warmed up.
//!
//! # Corner cases (documented policy)
//! * **N = 1**: the cell is the whole domain.
//! * **Coincident robots** (closer than [`GeometryTolerances::coincident`]):
//!   the bisector is undefined, so the tie is broken symbolically by id: the
//!   lower id keeps the half-plane `x ≤ x_i`, the higher id `x ≥ x_i`. The
//!   resulting edge is labelled [`EdgeLabel::Tie`]; it does not move with the
//!   robots, so it contributes nothing to position derivatives. A third
//!   robot's bisector with the coincident pair is one line; it is labelled
//!   with the lower id only, so with coincident robots the neighbour relation
//!   may be one-sided (the pair splits that edge, the third robot sees one).
//! * **A robot outside the domain** is rejected with
//!   [`CellError::SiteOutsideDomain`]; callers that prefer to project use
//!   [`Rect::project`] on every position first (consistently for all robots).
//! * **Obstacles** ([`FreeSpace`]): a robot's free region is its Voronoi
//!   cell minus the convex obstacles, returned as the cell and the convex
//!   parts of it that obstacles cover. The cell itself (and so the
//!   neighbours and the certificate) is the obstacle-free one.
//! * **Empty or degenerate cells** (possible only with three or more
//!   coincident robots) are returned with fewer than three vertices;
//!   [`Cell::is_empty`] reports them.

mod builder;
mod cell;
mod certify;
mod clip;
mod grid;
mod obstacle;
mod rect;
mod tessellation;
mod tolerance;

pub use builder::{CellBuilder, CellError};
pub use cell::{Cell, Edge, EdgeLabel, Side};
pub use certify::{is_certified, required_radius};
pub use grid::SpatialGrid;
pub use obstacle::{FreeSpace, Obstacle, ObstacleError, COLLINEAR_TOLERANCE};
pub use rect::{Rect, RectError};
pub use tessellation::{tessellate, Tessellation};
pub use tolerance::GeometryTolerances;

/// A point or vector in the plane.
pub type Vec2 = nalgebra::Vector2<f64>;
