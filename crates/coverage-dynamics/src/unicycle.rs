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

/// The fastest the controlled point can move under the limits (`None`:
/// nothing limits it, a single integrator without `max_speed`). A unicycle
/// moves it by `v·h + l·ω·h⊥`, so at most `v_max + l·ω_max`, with `v_max`
/// the smaller of `max_speed` and both wheels at their limit, and `ω_max`
/// the smaller of `max_turn_rate` and the wheels turning opposite ways.
pub fn max_point_speed(params: &DynamicsParams) -> Option<f64> {
    if params.model == crate::Model::SingleIntegrator {
        return params.max_speed;
    }
    let wheel = params.wheel_radius * params.max_wheel_speed;
    let v = params.max_speed.map_or(wheel, |s| s.min(wheel));
    let spin = 2.0 * wheel / params.axle_length;
    let w = params.max_turn_rate.map_or(spin, |t| t.min(spin));
    Some(v + params.projection_distance * w)
}

/// The largest speed of the controlled point that no limit changes, in any
/// direction and at any heading: below it, [`limit`] returns `(v, ω)`
/// unchanged, so the applied velocity is the commanded `u`. For a unicycle
/// `v = u·h` and `ω = u·h⊥ / l`, and a wheel turns at
/// `(|v| + |ω| axle/2) / r ≤ ‖u‖ √(1 + (axle/2l)²) / r`; the bound is the
/// smallest of that wheel limit, `max_speed` and `l · max_turn_rate`. A
/// single integrator's cap scales `u` and keeps its direction: `None`.
pub fn unsaturated_speed(params: &DynamicsParams) -> Option<f64> {
    if params.model == crate::Model::SingleIntegrator {
        return None;
    }
    let c = params.axle_length / (2.0 * params.projection_distance);
    let mut bound = params.wheel_radius * params.max_wheel_speed / (1.0 + c * c).sqrt();
    if let Some(v) = params.max_speed {
        bound = bound.min(v);
    }
    if let Some(w) = params.max_turn_rate {
        bound = bound.min(w * params.projection_distance);
    }
    Some(bound)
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
