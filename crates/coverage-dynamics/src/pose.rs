use crate::{DynamicsParams, Model, Vec2};

/// A planar pose: position of the axle's centre and heading (radians).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// x (m).
    pub x: f64,
    /// y (m).
    pub y: f64,
    /// Heading (rad), in `(-π, π]` after a step.
    pub theta: f64,
}

impl Pose {
    /// A pose from `[x, y, θ]`.
    pub fn from_array(a: [f64; 3]) -> Self {
        Self {
            x: a[0],
            y: a[1],
            theta: a[2],
        }
    }

    /// The position of the axle's centre.
    pub fn position(&self) -> Vec2 {
        Vec2::new(self.x, self.y)
    }

    /// The point the coverage law controls: the axle's centre for a single
    /// integrator, the point at the projection distance ahead for a unicycle.
    pub fn controlled_point(&self, params: &DynamicsParams) -> Vec2 {
        match params.model {
            Model::SingleIntegrator => self.position(),
            Model::Unicycle => {
                let l = params.projection_distance;
                self.position() + Vec2::new(self.theta.cos(), self.theta.sin()) * l
            }
        }
    }

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.theta.is_finite()
    }
}
