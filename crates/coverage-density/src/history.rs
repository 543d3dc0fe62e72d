//! A density's history, kept bounded: a cap on what a run may add, and the
//! folding of updates that are over.
//!
//! An update that is over (its cross-fade finished) is needed by no later
//! time except as "the bumps in force", and only the newest such update
//! is. So a robot or a page needs the last update over by now and those
//! after it, never the whole history: [`Density::needed_from`] is that
//! suffix, [`Density::forget_before`] drops the rest, and
//! [`Density::restart_from`] starts a density from a suffix received from
//! someone who folded theirs. A run's full history (which `scenario.toml`
//! keeps, to reproduce the run) is capped by [`MAX_UPDATES`] and
//! [`MAX_UPDATE_BUMPS`].

use crate::{Density, DensityError, DensityUpdate};

/// At most this many updates in one density (scripted and edited).
pub const MAX_UPDATES: usize = 1024;

/// At most this many bumps over all of a density's updates: with
/// [`MAX_UPDATES`] it bounds a run's memory for its history and the size
/// of its `scenario.toml` (a bump is about 150 bytes of TOML, so the
/// updates stay under 2 MB).
pub const MAX_UPDATE_BUMPS: usize = 8192;

impl Density {
    /// Index of the first update a time ≥ `t` needs: the last one over at
    /// `t` (0 if none is).
    fn first_needed(&self, t: f64) -> usize {
        // Updates do not overlap, so those over at `t` come first.
        let over = self.updates.iter().take_while(|u| u.is_over_at(t)).count();
        over.saturating_sub(1)
    }

    /// The updates every time ≥ `t` needs: the last one over at `t`, if
    /// any, and all after it. With the density's own bumps set to the first
    /// one's (as [`Density::restart_from`] does), they give the same
    /// density, version and target bumps as the whole history at every
    /// time ≥ `t`.
    pub fn needed_from(&self, t: f64) -> &[DensityUpdate] {
        &self.updates[self.first_needed(t)..]
    }

    /// Drops the updates no time ≥ `t` needs (see [`Density::needed_from`]);
    /// returns how many. [`Density::at`], [`Density::version_at`] and
    /// [`Density::target_bumps`] answer as before for every time ≥ `t`, and
    /// [`Density::latest_version`] is unchanged; earlier times are
    /// forgotten.
    pub fn forget_before(&mut self, t: f64) -> usize {
        let drop = self.first_needed(t);
        self.updates.drain(..drop);
        if let Some(first) = self.updates.first().filter(|u| u.is_over_at(t)) {
            self.bumps.clone_from(&first.bumps);
        }
        drop
    }

    /// Starts the history afresh from `first`, an update received from
    /// someone who folded theirs (the oldest of [`Density::needed_from`]):
    /// its bumps become the density's own and it is the only update. A
    /// density restarted from an update that is over at `t` is exact from
    /// `t` on.
    ///
    /// # Errors
    /// An invalid field of `first`; the density is left unchanged.
    pub fn restart_from(&mut self, first: DensityUpdate) -> Result<(), DensityError> {
        let fresh = Density {
            base: self.base,
            bumps: first.bumps.clone(),
            updates: vec![first],
        };
        fresh.check_update(0)?;
        *self = fresh;
        Ok(())
    }

    /// Whether one more update of `bumps` bumps stays within
    /// [`MAX_UPDATES`] and [`MAX_UPDATE_BUMPS`].
    pub(crate) fn has_room_for(&self, bumps: usize) -> bool {
        let kept: usize = self.updates.iter().map(|u| u.bumps.len()).sum();
        self.updates.len() < MAX_UPDATES && kept.saturating_add(bumps) <= MAX_UPDATE_BUMPS
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Bump, Weight};

    fn bump(x: f64, mean: f64) -> Bump {
        Bump {
            center: [x, 0.0],
            width: 0.2,
            weight: Weight::constant(mean),
            orbit: None,
        }
    }

    fn with_updates(n: u32) -> Density {
        let mut d = Density::paper();
        for v in 1..=n {
            let start = f64::from(v) * 2.0;
            d.push_update(DensityUpdate {
                version: v,
                start,
                duration: 1.0,
                bumps: vec![bump(f64::from(v) * 0.1, 3.0), bump(-0.5, 1.0)],
            })
            .unwrap();
        }
        d
    }

    #[test]
    fn nothing_is_forgotten_before_the_first_update_is_over() {
        let mut d = with_updates(3);
        assert_eq!(d.forget_before(2.5), 0);
        assert_eq!(d.updates.len(), 3);
        assert_eq!(d.bumps, Density::paper().bumps);
    }

    #[test]
    fn the_last_update_over_is_kept_and_becomes_the_bumps() {
        let mut d = with_updates(3);
        // v1 over at 3, v2 over at 5, v3 starts at 6.
        assert_eq!(d.forget_before(5.5), 1);
        assert_eq!(
            d.updates.iter().map(|u| u.version).collect::<Vec<_>>(),
            [2, 3]
        );
        assert_eq!(d.bumps, d.updates[0].bumps);
        assert_eq!(d.latest_version(), 3);
        // Folding again at the same time changes nothing.
        let again = d.clone();
        assert_eq!(d.forget_before(5.5), 0);
        assert_eq!(d, again);
    }

    #[test]
    fn restarting_from_a_folded_suffix_checks_the_update() {
        let d = with_updates(3);
        let mut fresh = Density::paper();
        fresh.restart_from(d.needed_from(5.5)[0].clone()).unwrap();
        assert_eq!(fresh.version_at(5.5), 2);
        let mut bad = d.updates[0].clone();
        bad.duration = 0.0;
        let before = fresh.clone();
        assert!(fresh.restart_from(bad).is_err());
        assert_eq!(fresh, before);
    }

    #[test]
    fn a_full_history_refuses_more() {
        let mut d = Density::uniform(1.0);
        let big: Vec<Bump> = (0..64).map(|i| bump(f64::from(i) * 0.01, 2.0)).collect();
        let mut v = 0;
        loop {
            v += 1;
            let u = DensityUpdate {
                version: v,
                start: f64::from(v),
                duration: 0.5,
                bumps: big.clone(),
            };
            if d.push_update(u).is_err() {
                break;
            }
        }
        assert_eq!(d.updates.len(), MAX_UPDATE_BUMPS / 64);
        let err = d
            .push_update(DensityUpdate {
                version: v,
                start: f64::from(v),
                duration: 0.5,
                bumps: vec![bump(0.0, 2.0)],
            })
            .unwrap_err();
        assert!(err.to_string().contains("8192"), "{err}");
    }
}
