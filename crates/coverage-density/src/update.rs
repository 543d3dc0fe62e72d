//! Versioned changes of the bumps (operator edits, scripted objectives).
//!
//! An update replaces the whole set of bumps, not one bump: from `start`
//! the bumps in force cross-fade into the update's bumps over `duration`
//! seconds with the quintic smoothstep `σ(s) = 10s³ − 15s⁴ + 6s⁵`,
//! `s = (t − start) / duration`:
//!
//! `phi(q, t) = base + (1 − σ) Σ_old + σ Σ_new`.
//!
//! `σ` has zero first and second derivatives at both ends, so `phi` and
//! `∂phi/∂t` stay continuous in time, and `∂phi/∂t` stays exact: it is the
//! derivative of this expression, carried by each bump's `weight_rate`.
//! A bump present, unchanged, in both sets is not faded at all (the two
//! terms add up to it). Updates do not overlap: one starts at the earliest
//! when the one before has finished, so at most one transition is under way.

use serde::{Deserialize, Serialize};

use crate::{Bump, BumpFrame};

/// One versioned change of the bumps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DensityUpdate {
    /// Version in force once the update has started (1, 2, …; the scenario's
    /// own bumps are version 0).
    pub version: u32,
    /// When the transition starts (s of simulated time).
    pub start: f64,
    /// How long the cross-fade lasts (s, positive).
    pub duration: f64,
    /// The bumps in force once the transition is over (the TOML
    /// array-of-tables `[[density.update.bump]]`).
    #[serde(default, rename = "bump")]
    pub bumps: Vec<Bump>,
}

impl DensityUpdate {
    /// When the transition is over.
    pub fn end(&self) -> f64 {
        self.start + self.duration
    }

    /// Whether the cross-fade is over at `t`, by the very expressions
    /// [`crate::Density::at`] evaluates (so over at `t` means over at every
    /// later time, division being monotone).
    pub fn is_over_at(&self, t: f64) -> bool {
        self.start <= t && (t - self.start) / self.duration >= 1.0
    }
}

/// The quintic smoothstep and its derivative with respect to `s`.
pub(crate) fn smoothstep(s: f64) -> (f64, f64) {
    let s = s.clamp(0.0, 1.0);
    let s2 = s * s;
    (
        s2 * s * (10.0 + s * (-15.0 + 6.0 * s)),
        30.0 * s2 * (1.0 - s) * (1.0 - s),
    )
}

/// `frame` scaled by `k(t)` whose rate is `dk`: `(k w)' = k w' + k' w`.
fn scaled(mut frame: BumpFrame, k: f64, dk: f64) -> BumpFrame {
    frame.weight_rate = k * frame.weight_rate + dk * frame.weight;
    frame.weight *= k;
    frame
}

/// Pushes the frames at `t` of the cross-fade from `old` to `new`, `sigma`
/// and `dsigma` (per second) into `out`.
pub(crate) fn blend_into(
    old: &[Bump],
    new: &[Bump],
    t: f64,
    sigma: f64,
    dsigma: f64,
    out: &mut Vec<BumpFrame>,
) {
    // Unchanged bumps are matched one to one (the r-th copy of a bump in
    // `old` with the r-th copy in `new`) and not faded. Bump sets are small,
    // so counting beats allocating.
    let copies = |set: &[Bump], b: &Bump| set.iter().filter(|x| *x == b).count();
    for (i, b) in old.iter().enumerate() {
        if copies(&old[..i], b) < copies(new, b) {
            out.push(b.frame(t));
        } else {
            out.push(scaled(b.frame(t), 1.0 - sigma, -dsigma));
        }
    }
    for (j, b) in new.iter().enumerate() {
        if copies(&new[..j], b) >= copies(old, b) {
            out.push(scaled(b.frame(t), sigma, dsigma));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smoothstep_ends_are_flat() {
        let (s0, d0) = smoothstep(0.0);
        let (s1, d1) = smoothstep(1.0);
        assert_eq!((s0, d0), (0.0, 0.0));
        assert_eq!((s1, d1), (1.0, 0.0));
        // Monotone, and its derivative matches a central difference.
        let h = 1e-6;
        for i in 1..100 {
            let s = i as f64 / 100.0;
            let (a, da) = smoothstep(s);
            let fd = (smoothstep(s + h).0 - smoothstep(s - h).0) / (2.0 * h);
            assert!(da >= 0.0 && a > 0.0 && a < 1.0);
            assert!((fd - da).abs() < 1e-7, "s = {s}: {fd} vs {da}");
        }
    }
}
