//! Importance densities `phi(q, t)` for time-varying coverage.
//!
//! `phi(q, t) = base + Σ_k w_k(t) · exp(-||q - c_k(t)||² / width_k)` with
//! `w_k(t) = mean + amplitude · sin(2π · frequency · t + phase)` and a centre
//! `c_k(t)` that is fixed or orbits a circle. Every part has its analytic time
//! derivative, so `∂phi/∂t` is exact.
//!
//! A [`Density`] is the configuration (it deserialises from the scenario's
//! `[density]` table); [`Density::at`] freezes it at one time into a
//! [`DensityFrame`], whose per-bump values the quadrature reuses at every node.
//! A density may carry versioned [`DensityUpdate`]s (operator edits): the
//! bumps cross-fade smoothly into new ones, with `∂phi/∂t` still exact.

mod frame;
mod history;
mod spec;
mod update;

pub use frame::{BumpFrame, DensityFrame};
pub use history::{MAX_UPDATES, MAX_UPDATE_BUMPS};
pub use spec::{Bump, Density, DensityError, Orbit, Weight};
pub use update::DensityUpdate;

/// A point or vector in the plane.
pub type Vec2 = nalgebra::Vector2<f64>;
