//! The density as the robot holds it: taken in version order, fetched from
//! the world when a pose names a version the robot lacks, and forgotten
//! back to the scenario's when the world is lost.

use coverage_density::Density;
use coverage_wire::DensityMsg;

use super::RobotNotice;

/// The robot's density.
#[derive(Debug, Clone)]
pub(crate) struct Densities {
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
            held: scenario.clone(),
            scenario: scenario.clone(),
        }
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
    /// Anything else (a repeat, a gap) is left: a gap is closed by a query
    /// when a pose asks for a version the robot lacks.
    ///
    /// # Errors
    /// The next version did not validate: a notice saying why.
    pub fn take(&mut self, d: &DensityMsg) -> Result<bool, RobotNotice> {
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
    pub fn sync(&mut self, mut got: Vec<DensityMsg>, t: Option<f64>) -> Vec<RobotNotice> {
        let mut notices = Vec::new();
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
        notices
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
    fn updates_are_taken_in_order_and_a_reset_forgets_them() {
        let mut d = Densities::new(&Density::uniform(1.0));
        assert_eq!(d.take(&update(2, 1.0)), Ok(false), "a gap");
        assert_eq!(d.take(&update(1, 1.0)), Ok(true));
        assert_eq!(d.take(&update(1, 1.0)), Ok(false), "a repeat");
        assert_eq!(d.version(), 1);
        let got = vec![update(3, 3.0), update(2, 2.0), update(2, 2.0)];
        assert!(d.sync(got, Some(1.0)).is_empty());
        assert_eq!(d.version(), 3);
        d.reset();
        assert_eq!(d.version(), 0);
    }
}
