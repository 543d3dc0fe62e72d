//! The scenario: everything a run needs, from one TOML file.
//!
//! ```toml
//! name = "paper"
//! [arena]
//! x = [-1.6, 1.6]
//! y = [-1.0, 1.0]
//! [time]
//! dt = 0.033
//! duration = 60.0
//! [robots]
//! initial = [[-1.2, -0.8, 1.5707963267948966]]   # x, y, θ (axle centre)
//! [dynamics]
//! model = "unicycle"            # or "single_integrator"
//! [density]
//! base = 1.0
//! [[density.bump]]
//! center = [-0.2, -0.1]
//! width = 0.4
//! weight = { mean = 500.0, amplitude = -500.0, frequency = 0.001, phase = 0.0 }
//! [law]
//! kind = "min_energy"
//! ```
//!
//! Units are SI and angles radians. Unknown fields are errors. Optional
//! tables: `[quadrature]` (`nodes_per_segment`, `segment_per_sqrt_width`).
//!
//! Robots whose controlled point leaves the arena (the world does not stop
//! them at the walls) are **projected** onto the arena for the tessellation,
//! consistently by every robot and by the observer; initial positions must
//! lie inside the arena and outside its obstacles (`[[arena.obstacle]]`,
//! convex polygons inside the arena that do not overlap).

mod error;
mod spec;

pub use error::ScenarioError;
pub use spec::{
    Arena, ObstacleSpec, QuadratureSpec, Robots, Scenario, TimeSpec, LEE_CENTRALIZED_MAX_ROBOTS,
    MAX_OBSTACLES, MAX_OBSTACLE_VERTICES, MAX_ROBOTS,
};
