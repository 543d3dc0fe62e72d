use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

use crate::{BumpFrame, DensityFrame, Vec2};

/// A time-varying weight `mean + amplitude · sin(2π · frequency · t + phase)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Weight {
    /// Mean value.
    pub mean: f64,
    /// Amplitude of the sinusoid (may be negative).
    #[serde(default)]
    pub amplitude: f64,
    /// Frequency in Hz.
    #[serde(default)]
    pub frequency: f64,
    /// Phase in radians.
    #[serde(default)]
    pub phase: f64,
}

impl Weight {
    /// A constant weight.
    pub fn constant(value: f64) -> Self {
        Self {
            mean: value,
            amplitude: 0.0,
            frequency: 0.0,
            phase: 0.0,
        }
    }

    /// The weight and its time derivative at `t`.
    pub fn eval(&self, t: f64) -> (f64, f64) {
        let arg = TAU * self.frequency * t + self.phase;
        let (s, c) = arg.sin_cos();
        (
            self.mean + self.amplitude * s,
            self.amplitude * TAU * self.frequency * c,
        )
    }
}

/// A circular orbit of a bump's centre:
/// `c(t) = center + radius · (cos(2πt/period + phase), sin(2πt/period + phase))`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Orbit {
    /// Radius in metres.
    pub radius: f64,
    /// Period in seconds (positive; the sense of rotation is counter-clockwise).
    pub period: f64,
    /// Phase in radians.
    #[serde(default)]
    pub phase: f64,
}

/// One Gaussian bump `w(t) · exp(-||q - c(t)||² / width)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bump {
    /// The centre (of the orbit, if the bump orbits), metres.
    pub center: [f64; 2],
    /// The width in m² (the denominator of the exponent; `2σ²`).
    pub width: f64,
    /// The weight.
    pub weight: Weight,
    /// Optional circular motion of the centre.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orbit: Option<Orbit>,
}

impl Bump {
    /// The bump's centre, centre velocity, weight and weight rate at `t`.
    pub fn frame(&self, t: f64) -> BumpFrame {
        let base = Vec2::new(self.center[0], self.center[1]);
        let (center, velocity) = match self.orbit {
            None => (base, Vec2::zeros()),
            Some(o) => {
                let omega = TAU / o.period;
                let (s, c) = (omega * t + o.phase).sin_cos();
                (
                    base + Vec2::new(c, s) * o.radius,
                    Vec2::new(-s, c) * (o.radius * omega),
                )
            }
        };
        let (weight, weight_rate) = self.weight.eval(t);
        BumpFrame {
            center,
            velocity,
            width: self.width,
            weight,
            weight_rate,
        }
    }
}

/// A density: a positive base plus Gaussian bumps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Density {
    /// The constant floor (positive, so every cell has positive mass).
    pub base: f64,
    /// The bumps (the TOML array-of-tables `[[density.bump]]`).
    #[serde(default, rename = "bump")]
    pub bumps: Vec<Bump>,
}

/// Why a density is invalid. Each variant names the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DensityError {
    /// `base` must be positive and finite.
    #[error("density.base: expected a positive finite number, got {0}")]
    Base(f64),
    /// A bump's field is out of range.
    #[error("density.bump[{index}].{field}: expected {expected}, got {got}")]
    Bump {
        /// Index of the bump in `[[density.bump]]`.
        index: usize,
        /// Dotted field name inside the bump.
        field: &'static str,
        /// What was expected.
        expected: &'static str,
        /// What was given.
        got: f64,
    },
}

impl Density {
    /// The paper's density, eq. (20), with the typo fixed (a Gaussian: the
    /// squares in the exponents add).
    pub fn paper() -> Self {
        Self {
            base: 1.0,
            bumps: vec![
                Bump {
                    center: [-0.2, -0.1],
                    width: 0.4,
                    weight: Weight {
                        mean: 500.0,
                        amplitude: -500.0,
                        frequency: 1e-3,
                        phase: 0.0,
                    },
                    orbit: None,
                },
                Bump {
                    center: [0.6, 0.2],
                    width: 0.1,
                    weight: Weight {
                        mean: 250.0,
                        amplitude: -250.0,
                        frequency: 1e-3,
                        phase: -std::f64::consts::FRAC_PI_2,
                    },
                    orbit: None,
                },
            ],
        }
    }

    /// A constant density `base` (for static-density tests).
    pub fn uniform(base: f64) -> Self {
        Self {
            base,
            bumps: Vec::new(),
        }
    }

    /// Checks every field.
    ///
    /// # Errors
    /// The first out-of-range field, named as in the scenario file.
    pub fn validate(&self) -> Result<(), DensityError> {
        if !(self.base.is_finite() && self.base > 0.0) {
            return Err(DensityError::Base(self.base));
        }
        for (index, b) in self.bumps.iter().enumerate() {
            let bad = |field, expected, got| DensityError::Bump {
                index,
                field,
                expected,
                got,
            };
            for (k, v) in b.center.iter().enumerate() {
                if !v.is_finite() {
                    return Err(bad(
                        if k == 0 { "center[0]" } else { "center[1]" },
                        "a finite number",
                        *v,
                    ));
                }
            }
            if !(b.width.is_finite() && b.width > 0.0) {
                return Err(bad("width", "a positive finite number (m²)", b.width));
            }
            let w = b.weight;
            for (field, v) in [
                ("weight.mean", w.mean),
                ("weight.amplitude", w.amplitude),
                ("weight.frequency", w.frequency),
                ("weight.phase", w.phase),
            ] {
                if !v.is_finite() {
                    return Err(bad(field, "a finite number", v));
                }
            }
            if w.mean < w.amplitude.abs() {
                return Err(bad(
                    "weight.mean",
                    "at least |weight.amplitude| (a weight that never goes negative)",
                    w.mean,
                ));
            }
            if let Some(o) = b.orbit {
                if !(o.radius.is_finite() && o.radius >= 0.0) {
                    return Err(bad(
                        "orbit.radius",
                        "a non-negative finite number",
                        o.radius,
                    ));
                }
                if !(o.period.is_finite() && o.period > 0.0) {
                    return Err(bad(
                        "orbit.period",
                        "a positive finite number (s)",
                        o.period,
                    ));
                }
                if !o.phase.is_finite() {
                    return Err(bad("orbit.phase", "a finite number", o.phase));
                }
            }
        }
        Ok(())
    }

    /// The density frozen at time `t`.
    pub fn at(&self, t: f64) -> DensityFrame {
        DensityFrame {
            time: t,
            base: self.base,
            bumps: self.bumps.iter().map(|b| b.frame(t)).collect(),
        }
    }

    /// As [`Density::at`], reusing `frame`'s buffer.
    pub fn at_into(&self, t: f64, frame: &mut DensityFrame) {
        frame.time = t;
        frame.base = self.base;
        frame.bumps.clear();
        frame.bumps.extend(self.bumps.iter().map(|b| b.frame(t)));
    }
}
