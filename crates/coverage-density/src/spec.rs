use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

use crate::update::{blend_into, smoothstep};
use crate::{BumpFrame, DensityFrame, DensityUpdate, Vec2};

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
    /// Versioned changes of the bumps, in order (the TOML array-of-tables
    /// `[[density.update]]`; operator edits are appended at run time).
    #[serde(default, rename = "update", skip_serializing_if = "Vec::is_empty")]
    pub updates: Vec<DensityUpdate>,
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
    /// An update's field is out of range (`field` may name one of its bumps,
    /// as in `bump[1].width`).
    #[error("density.update[{index}].{field}: expected {expected}, got {got}")]
    Update {
        /// Index of the update in `[[density.update]]`.
        index: usize,
        /// Dotted field name inside the update.
        field: String,
        /// What was expected.
        expected: String,
        /// What was given.
        got: f64,
    },
    /// The updates would exceed what a run keeps.
    #[error(
        "density.update: {updates} updates with {bumps} bumps in all; a run keeps at most \
         {max_updates} updates and {max_bumps} bumps over all its updates",
        max_updates = crate::MAX_UPDATES,
        max_bumps = crate::MAX_UPDATE_BUMPS
    )]
    History {
        /// How many updates there would be.
        updates: usize,
        /// How many bumps over all of them.
        bumps: usize,
    },
}

/// Checks one bump: `Err((field, expected, got))`.
fn check_bump(b: &Bump) -> Result<(), (&'static str, &'static str, f64)> {
    for (k, v) in b.center.iter().enumerate() {
        if !v.is_finite() {
            let field = if k == 0 { "center[0]" } else { "center[1]" };
            return Err((field, "a finite number", *v));
        }
    }
    if !(b.width.is_finite() && b.width > 0.0) {
        return Err(("width", "a positive finite number (m²)", b.width));
    }
    let w = b.weight;
    for (field, v) in [
        ("weight.mean", w.mean),
        ("weight.amplitude", w.amplitude),
        ("weight.frequency", w.frequency),
        ("weight.phase", w.phase),
    ] {
        if !v.is_finite() {
            return Err((field, "a finite number", v));
        }
    }
    if w.mean < w.amplitude.abs() {
        return Err((
            "weight.mean",
            "at least |weight.amplitude| (a weight that never goes negative)",
            w.mean,
        ));
    }
    if let Some(o) = b.orbit {
        if !(o.radius.is_finite() && o.radius >= 0.0) {
            return Err(("orbit.radius", "a non-negative finite number", o.radius));
        }
        if !(o.period.is_finite() && o.period > 0.0) {
            return Err(("orbit.period", "a positive finite number (s)", o.period));
        }
        if !o.phase.is_finite() {
            return Err(("orbit.phase", "a finite number", o.phase));
        }
    }
    Ok(())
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
            updates: Vec::new(),
        }
    }

    /// A constant density `base` (for static-density tests).
    pub fn uniform(base: f64) -> Self {
        Self {
            base,
            bumps: Vec::new(),
            updates: Vec::new(),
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
            check_bump(b).map_err(|(field, expected, got)| DensityError::Bump {
                index,
                field,
                expected,
                got,
            })?;
        }
        for index in 0..self.updates.len() {
            self.check_update(index)?;
        }
        let bumps: usize = self.updates.iter().map(|u| u.bumps.len()).sum();
        if self.updates.len() > crate::MAX_UPDATES || bumps > crate::MAX_UPDATE_BUMPS {
            return Err(DensityError::History {
                updates: self.updates.len(),
                bumps,
            });
        }
        Ok(())
    }

    /// Checks update `index` against the one before it.
    pub(crate) fn check_update(&self, index: usize) -> Result<(), DensityError> {
        let u = &self.updates[index];
        let bad = |field: String, expected: String, got: f64| DensityError::Update {
            index,
            field,
            expected,
            got,
        };
        let (min_version, min_start) = match index.checked_sub(1).map(|i| &self.updates[i]) {
            None => (1, 0.0),
            Some(p) => (p.version.saturating_add(1), p.end()),
        };
        if u.version < min_version {
            return Err(bad(
                "version".into(),
                format!("at least {min_version} (versions increase)"),
                f64::from(u.version),
            ));
        }
        if !(u.start.is_finite() && u.start >= min_start) {
            return Err(bad(
                "start".into(),
                format!("a time ≥ {min_start} s (after the previous update has finished)"),
                u.start,
            ));
        }
        if !(u.duration.is_finite() && u.duration > 0.0) {
            return Err(bad(
                "duration".into(),
                "a positive number of seconds (the transition keeps phi smooth in time)".into(),
                u.duration,
            ));
        }
        for (j, b) in u.bumps.iter().enumerate() {
            check_bump(b).map_err(|(field, expected, got)| {
                bad(format!("bump[{j}].{field}"), expected.into(), got)
            })?;
        }
        Ok(())
    }

    /// Appends `update` (an operator edit) after checking it against the
    /// updates already there.
    ///
    /// # Errors
    /// The first invalid field, or a history that would exceed
    /// [`crate::MAX_UPDATES`] or [`crate::MAX_UPDATE_BUMPS`]; the density
    /// is left unchanged.
    pub fn push_update(&mut self, update: DensityUpdate) -> Result<(), DensityError> {
        if !self.has_room_for(update.bumps.len()) {
            let bumps = self.updates.iter().map(|u| u.bumps.len()).sum::<usize>();
            return Err(DensityError::History {
                updates: self.updates.len() + 1,
                bumps: bumps.saturating_add(update.bumps.len()),
            });
        }
        self.updates.push(update);
        let checked = self.check_update(self.updates.len() - 1);
        if checked.is_err() {
            self.updates.pop();
        }
        checked
    }

    /// The version in force at `t`: that of the last update started by `t`
    /// (0 before any).
    pub fn version_at(&self, t: f64) -> u32 {
        self.updates
            .iter()
            .take_while(|u| u.start <= t)
            .last()
            .map_or(0, |u| u.version)
    }

    /// The newest version known (0 without updates).
    pub fn latest_version(&self) -> u32 {
        self.updates.last().map_or(0, |u| u.version)
    }

    /// The bumps in force once every update started by `t` has finished
    /// (what an operator edits).
    pub fn target_bumps(&self, t: f64) -> &[Bump] {
        match self.updates.iter().take_while(|u| u.start <= t).last() {
            Some(u) => &u.bumps,
            None => &self.bumps,
        }
    }

    /// The density frozen at time `t`.
    pub fn at(&self, t: f64) -> DensityFrame {
        let mut frame = DensityFrame {
            time: t,
            base: self.base,
            bumps: Vec::new(),
        };
        self.at_into(t, &mut frame);
        frame
    }

    /// As [`Density::at`], reusing `frame`'s buffer.
    pub fn at_into(&self, t: f64, frame: &mut DensityFrame) {
        frame.time = t;
        frame.base = self.base;
        frame.bumps.clear();
        let started = self.updates.iter().take_while(|u| u.start <= t).count();
        let Some(current) = started.checked_sub(1).map(|i| &self.updates[i]) else {
            frame.bumps.extend(self.bumps.iter().map(|b| b.frame(t)));
            return;
        };
        let s = (t - current.start) / current.duration;
        if s >= 1.0 {
            frame.bumps.extend(current.bumps.iter().map(|b| b.frame(t)));
            return;
        }
        let before = match started.checked_sub(2) {
            Some(i) => &self.updates[i].bumps,
            None => &self.bumps,
        };
        let (sigma, dsigma) = smoothstep(s);
        blend_into(
            before,
            &current.bumps,
            t,
            sigma,
            dsigma / current.duration,
            &mut frame.bumps,
        );
    }
}
