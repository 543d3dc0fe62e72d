//! The density as the robot holds it: taken in version order once a pose
//! of the world names the version and its digest, fetched from the world
//! when a pose names a version the robot lacks, and forgotten back to the
//! scenario's when the world is lost.
//!
//! An update put on the density key is only *offered*: anybody can put
//! there. The world's poses name the version in force and the digest of
//! its update ([`DensityMsg::digest`]), and only an offered update they
//! confirm is taken; one of a version a pose named with another digest is
//! refused and counted.

use coverage_density::Density;
use coverage_wire::DensityMsg;

use super::RobotNotice;

/// Offered updates a robot keeps at most, waiting for a pose to confirm
/// them (the world schedules one edit at a time; a flood goes no further).
pub const MAX_OFFERED: usize = 16;

/// The robot's density.
#[derive(Debug, Clone)]
pub(crate) struct Densities {
    /// Updates put on the density key that no pose confirmed yet, oldest
    /// first.
    offered: Vec<DensityMsg>,
    /// The density as far as the robot holds its updates.
    held: Density,
    /// The scenario's own density, without updates: what a world that
    /// starts afresh has.
    scenario: Density,
}

impl Densities {
    /// The scenario's density, with no update yet.
    pub fn new(scenario: &Density) -> Self {
        Self {
            offered: Vec::new(),
            held: scenario.clone(),
            scenario: scenario.clone(),
        }
    }

    /// An update put on the density key: kept until a pose confirms it.
    /// Returns whether it is refused at once: of a version held, with
    /// other content than the one held.
    pub fn offer(&mut self, d: &DensityMsg) -> bool {
        if d.version <= self.version() {
            let held = self.held.updates.iter().find(|u| u.version == d.version);
            return held.is_some_and(|u| *u != d.to_update());
        }
        if self.offered.contains(d) {
            return false;
        }
        if self.offered.len() >= MAX_OFFERED {
            self.offered.remove(0);
        }
        self.offered.push(d.clone());
        false
    }

    /// A pose names `version` in force, whose update has `digest`: the
    /// offered updates up to it are taken in order — the named version's
    /// only with that digest, an earlier one only if it alone was offered
    /// for its version. The world puts an update before the poses that
    /// name it, so whatever this pose does not confirm is dropped: returned
    /// as the count of updates refused, with the notices of updates that
    /// did not validate. (One that was merely late is fetched by the
    /// density query the pose starts.)
    pub fn confirm(&mut self, version: u32, digest: u64) -> (Vec<RobotNotice>, u64) {
        let mut notices = Vec::new();
        while self.version() < version {
            let next = self.version().saturating_add(1);
            let mut of_next = self.offered.iter().filter(|d| d.version == next);
            let pick = if next == version {
                of_next.position(|d| d.digest() == digest)
            } else {
                match (of_next.next(), of_next.next()) {
                    (Some(_), None) => Some(0),
                    _ => None,
                }
            };
            let Some(i) = pick else { break };
            // `pick` counts among the offered of version `next`.
            let Some(at) = self
                .offered
                .iter()
                .enumerate()
                .filter(|(_, d)| d.version == next)
                .nth(i)
                .map(|(at, _)| at)
            else {
                break;
            };
            let d = self.offered.remove(at);
            match self.take(&d) {
                Ok(true) => {}
                Ok(false) => break,
                Err(n) => {
                    notices.push(n);
                    break;
                }
            }
        }
        let refused = self.offered.len() as u64;
        self.offered.clear();
        (notices, refused)
    }

    /// The density held.
    pub fn held(&self) -> &Density {
        &self.held
    }

    /// Its newest version.
    pub fn version(&self) -> u32 {
        self.held.latest_version()
    }

    /// Takes an update if it is the next version; returns whether it did.
    /// (Only a confirmed update or a reply of the world comes here.)
    /// Anything else (a repeat, a gap) is left: a gap is closed by a query
    /// when a pose asks for a version the robot lacks.
    ///
    /// # Errors
    /// The next version did not validate: a notice saying why.
    fn take(&mut self, d: &DensityMsg) -> Result<bool, RobotNotice> {
        if d.version != self.version().saturating_add(1) {
            return Ok(false);
        }
        self.held
            .push_update(d.to_update())
            .map(|()| true)
            .map_err(|e| RobotNotice::DensityRefused {
                version: d.version,
                reason: e.to_string(),
            })
    }

    /// The world's answer to the density query, for a pose of time `t`
    /// waiting for it (`None`: none waits): what is missing is taken, in
    /// order. Returns the notices of updates refused.
    ///
    /// The world answers with the state, not the whole history (see
    /// [`Density::needed_from`]): its oldest update is the last one over by
    /// then. When that is beyond the next version and over at the waiting
    /// pose's time, the robot restarts its history from it. An oldest
    /// update that is not over there means a reply went missing: the robot
    /// stays short of the version, and asks again at its next pose.
    ///
    /// `named` is the version and digest the waiting pose names: a reply of
    /// that version with another digest is dropped (counted in the second
    /// value returned), as are replies beyond it.
    pub fn sync(
        &mut self,
        mut got: Vec<DensityMsg>,
        t: Option<f64>,
        named: Option<(u32, u64)>,
    ) -> (Vec<RobotNotice>, u64) {
        let mut notices = Vec::new();
        let before = got.len();
        if let Some((version, digest)) = named {
            got.retain(|d| d.version < version || (d.version == version && d.digest() == digest));
        }
        let refused = (before - got.len()) as u64;
        got.sort_by_key(|d| d.version);
        got.dedup_by_key(|d| d.version);
        let next = self.version().saturating_add(1);
        let state = got.first().zip(t).and_then(|(d, t)| {
            let u = d.to_update();
            (d.version > next && u.is_over_at(t)).then_some(u)
        });
        if let Some(first) = state {
            let version = first.version;
            if let Err(e) = self.held.restart_from(first) {
                notices.push(RobotNotice::DensityRefused {
                    version,
                    reason: e.to_string(),
                });
            }
        }
        for d in &got {
            if let Err(n) = self.take(d) {
                notices.push(n);
            }
        }
        (notices, refused)
    }

    /// Poses only move forward: no later computation needs what was over by
    /// time `t`, so the history stays bounded.
    pub fn forget_before(&mut self, t: f64) {
        self.held.forget_before(t);
    }

    /// The world is lost: back to the scenario's density (a world that
    /// comes back starts its own clock from it; one that was only stalled
    /// names its versions again, and the robot fetches them).
    pub fn reset(&mut self) {
        self.offered.clear();
        self.held.clone_from(&self.scenario);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use coverage_density::{Bump, DensityUpdate, Weight};

    fn update(version: u32, start: f64) -> DensityMsg {
        DensityMsg::from(&DensityUpdate {
            version,
            start,
            duration: 0.1,
            bumps: vec![Bump {
                center: [0.5, 0.5],
                width: 0.2,
                weight: Weight::constant(1.0),
                orbit: None,
            }],
        })
    }

    #[test]
    fn updates_are_taken_in_order_once_confirmed_and_a_reset_forgets_them() {
        let mut d = Densities::new(&Density::uniform(1.0));
        assert!(!d.offer(&update(2, 2.0)));
        assert_eq!(d.confirm(2, update(2, 2.0).digest()), (vec![], 1), "a gap");
        assert_eq!(d.version(), 0);
        assert!(!d.offer(&update(1, 1.0)));
        assert!(!d.offer(&update(2, 2.0)));
        assert_eq!(d.version(), 0, "offered, not taken");
        assert_eq!(d.confirm(2, update(2, 2.0).digest()), (vec![], 0));
        assert_eq!(d.version(), 2, "1 alone offered, 2 confirmed");
        assert!(!d.offer(&update(2, 2.0)), "a repeat");
        assert!(d.offer(&update(2, 2.5)), "another version 2");
        assert_eq!(d.confirm(2, update(2, 2.0).digest()), (vec![], 0));
        let got = vec![update(4, 4.0), update(3, 3.0), update(3, 3.0)];
        let named = Some((4, update(4, 4.0).digest()));
        assert_eq!(d.sync(got, Some(1.0), named), (vec![], 0));
        assert_eq!(d.version(), 4);
        d.reset();
        assert_eq!(d.version(), 0);
    }

    #[test]
    fn a_forged_update_of_the_next_version_is_refused_and_counted() {
        let mut d = Densities::new(&Density::uniform(1.0));
        let genuine = update(1, 1.0);
        let forged = update(1, 0.5);
        assert!(!d.offer(&forged));
        // A pose that names version 0 does not confirm it: dropped.
        assert_eq!(d.confirm(0, 0), (vec![], 1));
        assert_eq!(d.version(), 0);
        assert!(!d.offer(&forged));
        assert!(!d.offer(&genuine));
        assert_eq!(d.confirm(1, genuine.digest()), (vec![], 1));
        assert_eq!(d.held().updates.last(), Some(&genuine.to_update()));
        // A forged reply to the density query is dropped the same way.
        let mut e = Densities::new(&Density::uniform(1.0));
        let (_, refused) = e.sync(vec![forged], Some(2.0), Some((1, genuine.digest())));
        assert_eq!((refused, e.version()), (1, 0));
    }
}
