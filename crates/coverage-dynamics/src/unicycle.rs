use crate::{DynamicsParams, Pose, Saturation, Vec2};

/// What a robot asks the world to do.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Command {
    /// A velocity for the controlled point (single integrator).
    Velocity(Vec2),
    /// Linear and angular velocity (unicycle).
    Unicycle {
        /// Linear velocity (m/s).
        v: f64,
        /// Angular velocity (rad/s).
        omega: f64,
    },
}

/// What the world applied after the limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Applied {
    /// Linear velocity (m/s).
    pub v: f64,
    /// Angular velocity (rad/s).
    pub omega: f64,
    /// Velocity of the controlled point: `||·||² = v² + l²ω²` for a unicycle.
    pub point_velocity: Vec2,
}

/// The near-identity diffeomorphism: `(v, ω)` that moves the controlled point
/// at `u` (before limits).
pub fn to_unicycle(params: &DynamicsParams, pose: Pose, u: Vec2) -> (f64, f64) {
    let (s, c) = pose.theta.sin_cos();
    let v = c * u.x + s * u.y;
    let w = (-s * u.x + c * u.y) / params.projection_distance;
    (v, w)
}

/// Applies the unicycle limits: the optional cap on `|ω|`, the wheel-speed
/// limit (per wheel, or scaling both wheels together so the curvature is
/// kept), then `|v| ≤ max_speed`.
pub fn limit(params: &DynamicsParams, v: f64, w: f64) -> (f64, f64) {
    let mut w = w;
    if let Some(cap) = params.max_turn_rate {
        w = w.clamp(-cap, cap);
    }
    let r = params.wheel_radius;
    let axle = params.axle_length;
    let max = params.max_wheel_speed;
    let left = (2.0 * v - axle * w) / (2.0 * r);
    let right = (2.0 * v + axle * w) / (2.0 * r);
    let (left, right) = match params.saturation {
        Saturation::PerWheel => (left.clamp(-max, max), right.clamp(-max, max)),
        Saturation::Scale => {
            let big = left.abs().max(right.abs());
            if big > max {
                let k = max / big;
                (left * k, right * k)
            } else {
                (left, right)
            }
        }
    };
    let mut v = r * (left + right) / 2.0;
    let w = r * (right - left) / axle;
    if let Some(max_speed) = params.max_speed {
        v = v.clamp(-max_speed, max_speed);
    }
    (v, w)
}
