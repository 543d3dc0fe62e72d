//! Density updates and operator edits as they travel.
//!
//! The wire has its own plain bump type rather than serialising
//! `coverage_density::Bump`, whose serde attributes suit TOML but not a
//! non-self-describing format like postcard.

use coverage_density::{Bump, DensityUpdate, Orbit, Weight};
use serde::{Deserialize, Serialize};

/// Most bumps an update or an edit may carry.
pub const MAX_BUMPS: usize = 64;

/// The longest transition an update may have (s): the world clamps an
/// edit's wish to it.
pub const MAX_TRANSITION: f64 = 30.0;

/// A Gaussian bump on the wire.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct WireBump {
    /// Centre `[x, y]` (m).
    pub center: [f64; 2],
    /// Width (m², the exponent's denominator).
    pub width: f64,
    /// Weight `[mean, amplitude, frequency, phase]`.
    pub weight: [f64; 4],
    /// Orbit `[radius, period, phase]`, if the centre moves.
    pub orbit: Option<[f64; 3]>,
}

impl WireBump {
    /// All numbers of the bump (for the finiteness check).
    pub(crate) fn numbers(&self) -> impl Iterator<Item = f64> + '_ {
        self.center
            .iter()
            .chain(std::iter::once(&self.width))
            .chain(self.weight.iter())
            .chain(self.orbit.iter().flatten())
            .copied()
    }
}

impl From<&Bump> for WireBump {
    fn from(b: &Bump) -> Self {
        Self {
            center: b.center,
            width: b.width,
            weight: [
                b.weight.mean,
                b.weight.amplitude,
                b.weight.frequency,
                b.weight.phase,
            ],
            orbit: b.orbit.map(|o| [o.radius, o.period, o.phase]),
        }
    }
}

impl From<&WireBump> for Bump {
    fn from(b: &WireBump) -> Self {
        let [mean, amplitude, frequency, phase] = b.weight;
        Self {
            center: b.center,
            width: b.width,
            weight: Weight {
                mean,
                amplitude,
                frequency,
                phase,
            },
            orbit: b.orbit.map(|[radius, period, phase]| Orbit {
                radius,
                period,
                phase,
            }),
        }
    }
}

/// World → everyone: a versioned density update (on the density key, and
/// in reply to a query of it, one reply per update so far).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct DensityMsg {
    /// The version the update brings in.
    pub version: u32,
    /// When the transition starts (s of simulated time).
    pub start: f64,
    /// How long it lasts (s).
    pub duration: f64,
    /// The bumps once it is over.
    pub bumps: Vec<WireBump>,
}

impl From<&DensityUpdate> for DensityMsg {
    fn from(u: &DensityUpdate) -> Self {
        Self {
            version: u.version,
            start: u.start,
            duration: u.duration,
            bumps: u.bumps.iter().map(WireBump::from).collect(),
        }
    }
}

impl DensityMsg {
    /// A digest of the update's content: 64-bit FNV-1a over its encoding.
    /// Each pose names the digest of the version in force, so a robot
    /// takes an update put on the density key only once a pose confirms
    /// it, and a forged update of that version sent blind is refused. It
    /// is no cryptographic hash: one who reads the genuine update can make
    /// another of the same digest (against that, authentication:
    /// DEPLOY.md).
    pub fn digest(&self) -> u64 {
        const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
        const PRIME: u64 = 0x0100_0000_01b3;
        // Serialising this plain struct into a Vec cannot fail.
        let bytes = postcard::to_allocvec(self).unwrap_or_default();
        bytes
            .iter()
            .fold(OFFSET, |h, b| (h ^ u64::from(*b)).wrapping_mul(PRIME))
    }

    /// The update it carries (to be validated by the density it joins).
    pub fn to_update(&self) -> DensityUpdate {
        DensityUpdate {
            version: self.version,
            start: self.start,
            duration: self.duration,
            bumps: self.bumps.iter().map(Bump::from).collect(),
        }
    }
}

/// Operator → world: "make these the bumps". The world schedules it as the
/// next [`DensityMsg`] (it alone picks the version and the start time, so
/// every robot and the world switch at the same simulated time).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct EditMsg {
    /// The version the operator was looking at when editing.
    pub based_on: u32,
    /// The transition asked for (s); the world clamps it to its bounds.
    pub transition: f64,
    /// The bumps wanted.
    pub bumps: Vec<WireBump>,
}

impl EditMsg {
    /// An edit towards `bumps`.
    pub fn new(based_on: u32, transition: f64, bumps: &[Bump]) -> Self {
        Self {
            based_on,
            transition,
            bumps: bumps.iter().map(WireBump::from).collect(),
        }
    }

    /// The bumps, in the density's type.
    pub fn to_bumps(&self) -> Vec<Bump> {
        self.bumps.iter().map(Bump::from).collect()
    }
}
