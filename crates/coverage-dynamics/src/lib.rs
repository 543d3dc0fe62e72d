//! Robot dynamics for coverage experiments, pure and deterministic.
//!
//! * [`Model::SingleIntegrator`]: `ẋ = u`, optionally capped at `max_speed`.
//! * [`Model::Unicycle`]: `ẋ = v cos θ, ẏ = v sin θ, θ̇ = ω`, driven through the
//!   near-identity diffeomorphism at projection distance `l`: the controlled
//!   point is `p = (x, y) + l (cos θ, sin θ)`, and a single-integrator command
//!   `u` for `p` maps to `v = cos θ u_x + sin θ u_y`,
//!   `ω = (-sin θ u_x + cos θ u_y) / l`. Limits then apply in this order: the
//!   optional cap on `|ω|`, then the wheels (`(2v ∓ Lω)/(2R)` bounded by the
//!   wheel-speed limit, per wheel or by scaling both), then `|v| ≤ max_speed`.
//!   One forward-Euler step at `dt` follows, and `θ` is wrapped with
//!   `atan2(sin θ, cos θ)`.

mod params;
mod pose;
mod unicycle;

pub use params::{DynamicsError, DynamicsParams, Model, Saturation};
pub use pose::Pose;
pub use unicycle::{limit, max_point_speed, to_unicycle, unsaturated_speed, Applied, Command};

/// A point or vector in the plane.
pub type Vec2 = nalgebra::Vector2<f64>;

/// Advances `pose` by one step of `dt` under the single-integrator command `u`
/// for the controlled point, enforcing the limits of `params`.
///
/// Returns the new pose and what was actually applied.
pub fn step(params: &DynamicsParams, pose: Pose, u: Vec2, dt: f64) -> (Pose, Applied) {
    let command = match params.model {
        Model::SingleIntegrator => Command::Velocity(u),
        Model::Unicycle => {
            let (v, w) = to_unicycle(params, pose, u);
            Command::Unicycle { v, omega: w }
        }
    };
    apply(params, pose, command, dt)
}

/// Advances `pose` by one step of `dt` under `command`, enforcing the limits
/// of `params` whatever the command asks (the world's side of the loop).
/// A non-finite command is treated as zero.
pub fn apply(params: &DynamicsParams, pose: Pose, command: Command, dt: f64) -> (Pose, Applied) {
    match (params.model, command) {
        (Model::SingleIntegrator, cmd) => {
            let mut u = match cmd {
                Command::Velocity(u) => u,
                // A unicycle command to a point robot: move along the heading.
                Command::Unicycle { v, .. } => Vec2::new(pose.theta.cos(), pose.theta.sin()) * v,
            };
            if !(u.x.is_finite() && u.y.is_finite()) {
                u = Vec2::zeros();
            }
            if let Some(max) = params.max_speed {
                let n = u.norm();
                if n > max {
                    u *= max / n;
                }
            }
            let next = Pose {
                x: pose.x + u.x * dt,
                y: pose.y + u.y * dt,
                theta: pose.theta,
            };
            (
                next,
                Applied {
                    v: u.norm(),
                    omega: 0.0,
                    point_velocity: u,
                },
            )
        }
        (Model::Unicycle, cmd) => {
            let (v, w) = match cmd {
                Command::Unicycle { v, omega } => (v, omega),
                Command::Velocity(u) => to_unicycle(params, pose, u),
            };
            let (v, w) = if v.is_finite() && w.is_finite() {
                (v, w)
            } else {
                (0.0, 0.0)
            };
            let (v, w) = limit(params, v, w);
            let (s, c) = pose.theta.sin_cos();
            let theta = pose.theta + w * dt;
            let next = Pose {
                x: pose.x + v * c * dt,
                y: pose.y + v * s * dt,
                theta: theta.sin().atan2(theta.cos()),
            };
            let l = params.projection_distance;
            let point_velocity = Vec2::new(c, s) * v + Vec2::new(-s, c) * (l * w);
            (
                next,
                Applied {
                    v,
                    omega: w,
                    point_velocity,
                },
            )
        }
    }
}
