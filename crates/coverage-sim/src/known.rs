use coverage_density::Density;
use coverage_geometry::{CellError, SpatialGrid, Vec2};
use coverage_robot::{Observation, RobotBrain};

/// Gives `brain` the robots within a growing radius of `own` until its cell
/// is certified (Cortés' test), starting from `start_radius` and doubling;
/// past `max_radius` it is given everyone. This is what a robot with perfect
/// local sensing would know; the cell is the exact one, bit for bit.
///
/// # Errors
/// As [`RobotBrain::observe`].
#[allow(clippy::too_many_arguments)]
pub fn gather_certified(
    brain: &mut RobotBrain,
    grid: &SpatialGrid,
    own: Vec2,
    start_radius: f64,
    max_radius: f64,
    density: &Density,
    t: f64,
    scratch: &mut Vec<(u32, Vec2)>,
) -> Result<Observation, CellError> {
    let mut r = start_radius.max(f64::MIN_POSITIVE);
    loop {
        scratch.clear();
        let everyone = r >= max_radius;
        let radius = if everyone { f64::INFINITY } else { r };
        grid.within(
            own,
            if everyone { f64::MAX.sqrt() } else { r },
            brain.id(),
            scratch,
        );
        let obs = brain.locate(own, scratch, radius)?;
        if obs.certified || everyone {
            brain.integrate(density, t);
            return Ok(obs);
        }
        r = (2.0 * r).max(obs.required_radius);
    }
}
