//! A law written outside the workspace (in Python, say): the brain hands it
//! the robot's local view and takes its command.

use coverage_dynamics::{Command, Pose};
use coverage_geometry::{Cell, Vec2};
use coverage_integrals::CellIntegrals;

/// What one robot knows at a tick, as a law outside the crate sees it:
/// nothing beyond its own cell and its Delaunay neighbours.
#[derive(Debug, Clone, Copy)]
pub struct LocalView<'a> {
    /// The robot's id.
    pub id: u32,
    /// Its pose (axle centre and heading for a unicycle).
    pub pose: Pose,
    /// The time the integrals were taken at (s).
    pub t: f64,
    /// The point the law moves: the cell's site (`l` ahead of the axle for
    /// a unicycle).
    pub position: Vec2,
    /// Its cell.
    pub cell: &'a Cell,
    /// Its Delaunay neighbours and their positions, as it knows them.
    pub neighbours: &'a [(u32, Vec2)],
    /// The cell's integrals (mass, centroid, `∂G_i/∂x_i`, `∂G_i/∂x_j`,
    /// `∂G_i/∂t`, `J_i`, ...).
    pub integrals: &'a CellIntegrals,
}

/// What an outside law answers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ExternalCommand {
    /// A velocity for the controlled point, as the built-in laws give
    /// (turned into `(v, ω)` for a unicycle, through the safety
    /// constraints if any).
    Point(Vec2),
    /// A command for the robot's dynamics as is (`(v, ω)` for a unicycle),
    /// which only the world's limits change.
    Direct(Command),
}

/// Whether a robot running `kind`, with `external` if any, must take its
/// integrals in full (the centroid's rates and derivatives), or the mass,
/// centroid, `J_i` and `H_i` suffice: the one rule the brain and a driver
/// that integrates for it (the in-process run's observer) both follow.
pub fn needs_derivatives(
    kind: coverage_laws::LawKind,
    external: Option<&std::sync::Arc<dyn ExternalLaw>>,
) -> bool {
    kind.needs_centroid_derivatives() || external.is_some_and(|e| e.needs_derivatives())
}

/// A law the driver injects into a brain. `None` leaves the tick to the
/// scenario's law; an error stops the robot for the tick (status
/// `Failed`, no motion), and the law reports it itself.
pub trait ExternalLaw: Send + Sync + std::fmt::Debug {
    /// The command for the robot whose view is `view`.
    ///
    /// # Errors
    /// Why the law could not give one, in one line.
    fn command(&self, view: &LocalView<'_>) -> Option<Result<ExternalCommand, String>>;

    /// Whether it reads the centroid's rates and derivatives (`Ṁ_i`,
    /// `∂G_i/∂t`, `∂G_i/∂x`), so that the integrals must be taken in full
    /// whatever the scenario's law reads. A law that only ever gives direct
    /// commands does not.
    fn needs_derivatives(&self) -> bool {
        true
    }
}
