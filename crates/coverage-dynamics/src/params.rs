use serde::{Deserialize, Serialize};

/// Which dynamics the robots have.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Model {
    /// `ẋ = u`.
    SingleIntegrator,
    /// The differential-drive unicycle.
    Unicycle,
}

/// How the wheel-speed limit is enforced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Saturation {
    /// Clip each wheel independently (the Robotarium simulators; changes the
    /// curvature).
    PerWheel,
    /// Scale both wheels by the same factor (keeps the curvature).
    Scale,
}

/// The scenario's `[dynamics]` table. Defaults are the GRITSBot's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DynamicsParams {
    /// The model.
    pub model: Model,
    /// Projection distance `l` of the near-identity diffeomorphism (m).
    #[serde(default = "defaults::projection_distance")]
    pub projection_distance: f64,
    /// Maximum linear speed (m/s); for a single integrator, a cap on `||u||`
    /// (absent = unlimited).
    #[serde(default)]
    pub max_speed: Option<f64>,
    /// Wheel radius (m).
    #[serde(default = "defaults::wheel_radius")]
    pub wheel_radius: f64,
    /// Distance between the wheels (m).
    #[serde(default = "defaults::axle_length")]
    pub axle_length: f64,
    /// Wheel angular-speed limit (rad/s).
    #[serde(default = "defaults::max_wheel_speed")]
    pub max_wheel_speed: f64,
    /// Optional cap on `|ω|` before the wheels (rad/s).
    #[serde(default)]
    pub max_turn_rate: Option<f64>,
    /// How the wheel limit is applied.
    #[serde(default = "defaults::saturation")]
    pub saturation: Saturation,
}

mod defaults {
    pub fn projection_distance() -> f64 {
        0.05
    }
    pub fn wheel_radius() -> f64 {
        0.016
    }
    pub fn axle_length() -> f64 {
        0.105
    }
    pub fn max_wheel_speed() -> f64 {
        12.5
    }
    pub fn saturation() -> super::Saturation {
        super::Saturation::PerWheel
    }
}

/// Why dynamics parameters are invalid; names the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("dynamics.{field}: expected {expected}, got {got}")]
pub struct DynamicsError {
    /// The field.
    pub field: &'static str,
    /// What was expected.
    pub expected: &'static str,
    /// What was given.
    pub got: f64,
}

impl DynamicsParams {
    /// The GRITSBot unicycle (max speed 0.2 m/s, wheel radius 0.016 m, axle
    /// 0.105 m, 12.5 rad/s per wheel, l = 0.05 m, per-wheel saturation).
    pub fn gritsbot() -> Self {
        Self {
            model: Model::Unicycle,
            projection_distance: defaults::projection_distance(),
            max_speed: Some(0.2),
            wheel_radius: defaults::wheel_radius(),
            axle_length: defaults::axle_length(),
            max_wheel_speed: defaults::max_wheel_speed(),
            max_turn_rate: None,
            saturation: Saturation::PerWheel,
        }
    }

    /// A single integrator without limits.
    pub fn single_integrator() -> Self {
        Self {
            model: Model::SingleIntegrator,
            max_speed: None,
            ..Self::gritsbot()
        }
    }

    /// Checks every field.
    ///
    /// # Errors
    /// [`DynamicsError`] naming the first invalid field.
    pub fn validate(&self) -> Result<(), DynamicsError> {
        let positive = |field, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(DynamicsError {
                    field,
                    expected: "a positive finite number",
                    got: v,
                })
            }
        };
        positive("projection_distance", self.projection_distance)?;
        positive("wheel_radius", self.wheel_radius)?;
        positive("axle_length", self.axle_length)?;
        positive("max_wheel_speed", self.max_wheel_speed)?;
        if let Some(v) = self.max_speed {
            positive("max_speed", v)?;
        }
        if let Some(v) = self.max_turn_rate {
            positive("max_turn_rate", v)?;
        }
        Ok(())
    }
}
