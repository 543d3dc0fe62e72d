use serde::{Deserialize, Serialize};

use crate::ClassK;

/// The six laws, by their public names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LawKind {
    /// `u = κ (G - x)`.
    Lloyd,
    /// Eq. (6).
    QuasiStatic,
    /// Eq. (8), solved for the whole swarm at once.
    LeeCentralized,
    /// Eq. (9), the truncated Neumann series.
    LeeNeumann,
    /// Eq. (18), the paper's law.
    MinEnergy,
    /// Eq. (19), without slack.
    MinEnergyNoSlack,
}

impl LawKind {
    /// Every law, in the order of the comparison.
    pub const ALL: [LawKind; 6] = [
        LawKind::Lloyd,
        LawKind::QuasiStatic,
        LawKind::LeeCentralized,
        LawKind::LeeNeumann,
        LawKind::MinEnergy,
        LawKind::MinEnergyNoSlack,
    ];

    /// The public name (`lloyd`, `quasi_static`, ...).
    pub fn name(self) -> &'static str {
        match self {
            LawKind::Lloyd => "lloyd",
            LawKind::QuasiStatic => "quasi_static",
            LawKind::LeeCentralized => "lee_centralized",
            LawKind::LeeNeumann => "lee_neumann",
            LawKind::MinEnergy => "min_energy",
            LawKind::MinEnergyNoSlack => "min_energy_no_slack",
        }
    }

    /// The law named `name`, if any.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// Whether a robot running this law needs its neighbours' `w_j`.
    pub fn needs_neighbor_w(self) -> bool {
        self == LawKind::LeeNeumann
    }

    /// Whether the law can run on one robot with local knowledge.
    pub fn is_decentralized(self) -> bool {
        self != LawKind::LeeCentralized
    }
}

impl std::fmt::Display for LawKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The scenario's `[law]` table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LawParams {
    /// Which law.
    pub kind: LawKind,
    /// The gain κ of Lloyd, eq. (6), (8) and (9).
    #[serde(default = "defaults::one")]
    pub kappa: f64,
    /// The exponent `p` of `α(s) = gain · sign(s)|s|^p` (the paper: 1/3).
    #[serde(default = "defaults::third")]
    pub alpha_power: f64,
    /// The gain of `α`.
    #[serde(default = "defaults::one")]
    pub alpha_gain: f64,
    /// `w` in `min ||u||² + w δ²` (not unit-free: it trades m²/s² against the
    /// units of the coverage constraint).
    #[serde(default = "defaults::one")]
    pub slack_weight: f64,
}

mod defaults {
    pub fn one() -> f64 {
        1.0
    }
    pub fn third() -> f64 {
        1.0 / 3.0
    }
}

/// Why law parameters are invalid; names the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("law.{field}: expected {expected}, got {got}")]
pub struct LawError {
    /// The field.
    pub field: &'static str,
    /// What was expected.
    pub expected: &'static str,
    /// What was given.
    pub got: f64,
}

impl LawParams {
    /// The paper's parameters for `kind` (κ = 1, α = cube root, slack weight 1).
    pub fn paper(kind: LawKind) -> Self {
        Self {
            kind,
            kappa: 1.0,
            alpha_power: 1.0 / 3.0,
            alpha_gain: 1.0,
            slack_weight: 1.0,
        }
    }

    /// The class-K function.
    pub fn alpha(&self) -> ClassK {
        ClassK {
            gain: self.alpha_gain,
            power: self.alpha_power,
        }
    }

    /// Checks every field.
    ///
    /// # Errors
    /// [`LawError`] naming the first invalid field.
    pub fn validate(&self) -> Result<(), LawError> {
        for (field, v) in [
            ("kappa", self.kappa),
            ("alpha_power", self.alpha_power),
            ("alpha_gain", self.alpha_gain),
            ("slack_weight", self.slack_weight),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(LawError {
                    field,
                    expected: "a positive finite number",
                    got: v,
                });
            }
        }
        Ok(())
    }
}
