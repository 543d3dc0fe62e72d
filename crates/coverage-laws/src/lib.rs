//! The coverage control laws, each a per-robot step that sees only what the
//! robot may know (see the table in the project's paper notes):
//!
//! | law | robot i needs |
//! | --- | --- |
//! | [`LawKind::Lloyd`], [`LawKind::QuasiStatic`], [`LawKind::MinEnergy`], [`LawKind::MinEnergyNoSlack`] | its cell's integrals (own position, Delaunay neighbours, `phi`, `t`) |
//! | [`LawKind::LeeNeumann`] | the above plus `w_j` from each Delaunay neighbour |
//! | [`LawKind::MinEnergySwarm`] | the above plus `(∂G_j/∂x_i)ᵀ e_j` and the rate `∂G_j/∂t − κ_f e_j` from each Delaunay neighbour ([`swarm_law`]) |
//! | [`LawKind::LeeCentralized`] | every robot's integrals: [`lee_centralized`] runs on the whole swarm |
//!
//! The minimum-energy laws solve eq. (18)/(19) with clarabel in a
//! [`CoverageQp`] built once per robot and re-solved each tick by updating
//! its data in place. An infeasible or failed solve is a [`LawStatus`] with a
//! defined safe command (zero velocity), never a panic.

mod class_k;
mod closed_form;
mod controller;
mod gmres;
mod heard;
mod lee;
mod params;
mod qp;
mod safety;
pub mod swarm_law;

pub use class_k::ClassK;
pub use closed_form::{min_energy_closed_form, ClosedForm};
pub use controller::{Controller, LawOutput, LawStatus};
pub use gmres::{gmres, GmresOutcome, SparseMatrix};
pub use heard::Heard;
pub use lee::{lee_centralized, lee_neumann, lee_w, LeeCentralizedOutcome, LEE_SOLVE_TOLERANCE};
pub use params::{
    LawError, LawKind, LawParams, DEFAULT_DECAY_RATE, DEFAULT_NEIGHBOUR_FEED_FORWARD,
    DEFAULT_PULL_GAIN, DEFAULT_RELATIVE_SLACK, MAX_NEIGHBOUR_FEED_FORWARD,
};
pub use qp::{CoverageQp, QpLayout, QpSolution, QpStatus, CONE_QP_TOLERANCE, QP_TOLERANCE};
pub use safety::{
    obstacle_rows, safety_rows, Clearance, ObstacleParams, SafeQp, SafetyError, SafetyInput,
    SafetyParams, SafetyRows, MAX_OBSTACLE_ROWS, MAX_PAIRS,
};

/// A point or vector in the plane.
pub type Vec2 = nalgebra::Vector2<f64>;
/// A 2×2 matrix.
pub type Mat2 = nalgebra::Matrix2<f64>;
