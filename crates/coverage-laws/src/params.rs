use serde::{Deserialize, Serialize};

use crate::ClassK;

/// The laws, by their public names: the six of the paper and one beyond it.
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
    /// Beyond the paper: the minimum-energy command that makes the swarm's
    /// `J` (not the robot's own term alone) decay at `decay_rate`, with a
    /// slack relative to `J_i` and the centroid's motion fed forward (see
    /// [`crate::swarm_law`]).
    MinEnergySwarm,
}

impl LawKind {
    /// Every law, in the order of the comparison.
    pub const ALL: [LawKind; 7] = [
        LawKind::Lloyd,
        LawKind::QuasiStatic,
        LawKind::LeeCentralized,
        LawKind::LeeNeumann,
        LawKind::MinEnergy,
        LawKind::MinEnergyNoSlack,
        LawKind::MinEnergySwarm,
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
            LawKind::MinEnergySwarm => "min_energy_swarm",
        }
    }

    /// The law named `name`, if any.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// Whether a robot running this law needs a second exchange with its
    /// Delaunay neighbours after its cell: Lee–Neumann's `w_j`, or
    /// `min_energy_swarm`'s neighbour terms.
    pub fn needs_neighbor_w(self) -> bool {
        matches!(self, LawKind::LeeNeumann | LawKind::MinEnergySwarm)
    }

    /// Whether the law reads the centroid's rates and derivatives
    /// (`Ṁ_i`, `∂G_i/∂t`, `∂G_i/∂x_j`): every law but Lloyd's, which moves
    /// toward the centroid alone. A robot running Lloyd's law integrates
    /// only the mass, the centroid, `J_i` and `H_i`, bit-identical to what
    /// the full integration gives, with 11–25% fewer instructions
    /// (BENCHMARKS.md, "Many bumps").
    pub fn needs_centroid_derivatives(self) -> bool {
        self != LawKind::Lloyd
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
    /// `min_energy_swarm`: the rate γ (1/s) at which the swarm's `J` must
    /// decay, `dJ/dt ≤ -γ J`.
    #[serde(default = "defaults::decay_rate")]
    pub decay_rate: f64,
    /// `min_energy_swarm`: ρ, the slack's weight relative to `J_i`
    /// (`min ||u - f_i||² + δ² / (2ρ J_i)`, `f_i` the feed-forward), unit-free.
    #[serde(default = "defaults::relative_slack")]
    pub relative_slack: f64,
    /// `min_energy_swarm`: β, how much of the first-order series of the
    /// centroids' motion is fed forward,
    /// `∂G_i/∂t + β (∂G_i/∂x_i ∂G_i/∂t + Σ_j ∂G_i/∂x_j ∂G_j/∂t)`, in
    /// `[0, MAX_NEIGHBOUR_FEED_FORWARD]` (0: the robot's own `∂G_i/∂t` alone;
    /// default 1).
    #[serde(default = "defaults::neighbour_feed_forward")]
    pub neighbour_feed_forward: f64,
    /// `min_energy_swarm`: κ_f (1/s, ≥ 0), the pull toward the centroid in
    /// the preferred command: each robot's rate `w_i = ∂G_i/∂t - κ_f e_i`
    /// takes the place of `∂G_i/∂t` in the feed-forward and its series
    /// (0: the density's motion alone; default 0.6).
    #[serde(default = "defaults::pull_gain")]
    pub pull_gain: f64,
}

/// `min_energy_swarm`'s default γ (1/s); docs/min-energy-swarm.md, "Its
/// parameters", says how it was chosen.
pub const DEFAULT_DECAY_RATE: f64 = 3.5;
/// `min_energy_swarm`'s default ρ; docs/min-energy-swarm.md, "Its
/// parameters", says how it was chosen.
pub const DEFAULT_RELATIVE_SLACK: f64 = 0.6;
/// `min_energy_swarm`'s default β: the whole first-order term
/// (docs/min-energy-swarm.md, "Its parameters", says how the four
/// defaults were chosen).
pub const DEFAULT_NEIGHBOUR_FEED_FORWARD: f64 = 1.0;
/// The largest β: 1 is the whole first-order term of the series.
pub const MAX_NEIGHBOUR_FEED_FORWARD: f64 = 1.0;
/// `min_energy_swarm`'s default κ_f (1/s); docs/min-energy-swarm.md, "Its
/// parameters", says how it was chosen.
pub const DEFAULT_PULL_GAIN: f64 = 0.6;

mod defaults {
    pub fn one() -> f64 {
        1.0
    }
    pub fn third() -> f64 {
        1.0 / 3.0
    }
    pub fn decay_rate() -> f64 {
        super::DEFAULT_DECAY_RATE
    }
    pub fn relative_slack() -> f64 {
        super::DEFAULT_RELATIVE_SLACK
    }
    pub fn neighbour_feed_forward() -> f64 {
        super::DEFAULT_NEIGHBOUR_FEED_FORWARD
    }
    pub fn pull_gain() -> f64 {
        super::DEFAULT_PULL_GAIN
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
            decay_rate: DEFAULT_DECAY_RATE,
            relative_slack: DEFAULT_RELATIVE_SLACK,
            neighbour_feed_forward: DEFAULT_NEIGHBOUR_FEED_FORWARD,
            pull_gain: DEFAULT_PULL_GAIN,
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
            ("decay_rate", self.decay_rate),
            ("relative_slack", self.relative_slack),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(LawError {
                    field,
                    expected: "a positive finite number",
                    got: v,
                });
            }
        }
        let beta = self.neighbour_feed_forward;
        if !(0.0..=MAX_NEIGHBOUR_FEED_FORWARD).contains(&beta) {
            return Err(LawError {
                field: "neighbour_feed_forward",
                expected: "a number from 0 to 1",
                got: beta,
            });
        }
        if !(self.pull_gain.is_finite() && self.pull_gain >= 0.0) {
            return Err(LawError {
                field: "pull_gain",
                expected: "a finite number ≥ 0",
                got: self.pull_gain,
            });
        }
        Ok(())
    }
}
