//! Integrals of a density over a clipped Voronoi cell and the derivatives of
//! its centroid, as the coverage laws need them.
//!
//! # Method
//! * **Area integrals** (`m_i`, `∫ q phi`, `H_i`, `Ṁ_i`, `∫ q ∂phi/∂t`) are turned
//!   into contour integrals by Green's theorem, `∫∫_V f = ∮_{∂V} F dy` with
//!   `F` an antiderivative of `f` in `x`. For a Gaussian bump
//!   `exp(-((x-c_x)² + (y-c_y)²)/w)` times a polynomial, `F` is closed-form
//!   (an error function and Gaussians), so each area integral becomes a
//!   smooth one-dimensional integral along the cell's edges, computed with
//!   composite Gauss–Legendre. The constant base is a polynomial and is
//!   integrated exactly by the same rule.
//! * **Edge integrals** (`∂G_i/∂x_i`, `∂G_i/∂x_j`) are one-dimensional by
//!   definition and use the same rule on the shared edges.
//! * Each edge is cut into segments no longer than
//!   `segment_per_sqrt_width · sqrt(min width)`, each with
//!   `nodes_per_segment` nodes. With the defaults (8 nodes, segments of
//!   `sqrt(w)`) the relative error on the paper's density is below 1e-12 (see
//!   the tests against the independent 2-D [`reference`] quadrature).
//! * A bump far from a cell is left out when a bound on everything it would
//!   add (to the values, their rates and the edge integrals) is below
//!   [`CULL_TOLERANCE`] of the cell's own mass (see the `cull` module's
//!   bound); the cost of a cell grows with the bumps near it, not with all.
//! * The inner loop's special functions are the crate's own: an inlined
//!   exponential (`exp`, within 2 ulp) and `erfc(x) = exp(-x²) erfcx(x)`
//!   from the node's Gaussian, already computed (`erfcx`, within 4e-16);
//!   with 64 bumps they made a cell a third cheaper than libm's (BENCHMARKS).
//!
//! * **Obstacles**: over the free region, the cell's integrals minus those
//!   of the parts of it obstacles cover ([`Integrator::with_free_space`]).
//!
//! All quantities are computed in coordinates relative to the robot, which
//! keeps cancellation small.

mod cell_integrals;
mod cull;
mod erf;
mod erfcx;
mod erfcx_table;
mod exp;
mod exp_table;
mod gauss;
pub mod reference;
mod settings;

pub use cell_integrals::{CellIntegrals, Integrator, EMPTY_FREE_FRACTION};
pub use cull::{CULL_RATE_SCALE, CULL_TOLERANCE};
pub use gauss::GaussLegendre;
pub use settings::{QuadratureError, QuadratureSettings};

/// A point or vector in the plane.
pub type Vec2 = nalgebra::Vector2<f64>;
/// A 2×2 matrix (a Jacobian block).
pub type Mat2 = nalgebra::Matrix2<f64>;
