//! Density updates: taken in version order, fetched from the world when a
//! pose names a version the robot lacks.

use coverage_wire::DensityMsg;

use super::run::{Robot, Stage};
use super::{Ctx, RobotNotice};

impl Robot {
    /// Takes a density update if it is the next version; returns whether
    /// it did. Anything else (a repeat, a gap, an invalid update) is left:
    /// a gap is closed by a query when a pose asks for a version the robot
    /// lacks.
    pub(super) fn on_density(&mut self, cx: &mut Ctx<'_>, d: &DensityMsg) -> bool {
        if d.version != self.density.latest_version().saturating_add(1) {
            return false;
        }
        match self.density.push_update(d.to_update()) {
            Ok(()) => true,
            Err(e) => {
                cx.notice(RobotNotice::DensityRefused {
                    version: d.version,
                    reason: e.to_string(),
                });
                false
            }
        }
    }

    /// The world's answer to the density query: take what is missing, in
    /// order, then the pose that was waiting for it.
    ///
    /// The world answers with the state, not the whole history (see
    /// [`coverage_density::Density::needed_from`]): its oldest update is the
    /// last one over by then. When that is beyond the next version and over
    /// at the waiting pose's time, the robot restarts its history from it.
    /// An oldest update that is not over there means a reply went missing:
    /// the robot stays short of the version, and asks again at its next pose.
    pub(super) fn synced(&mut self, cx: &mut Ctx<'_>, mut got: Vec<DensityMsg>) {
        got.sort_by_key(|d| d.version);
        got.dedup_by_key(|d| d.version);
        let next = self.density.latest_version().saturating_add(1);
        let waiting = match &self.stage {
            Stage::Syncing(p) => Some(p.time.min(p.tick as f64 * self.dt)),
            _ => None,
        };
        let state = got.first().zip(waiting).and_then(|(d, t)| {
            let u = d.to_update();
            (d.version > next && u.is_over_at(t)).then_some(u)
        });
        if let Some(first) = state {
            let version = first.version;
            if let Err(e) = self.density.restart_from(first) {
                cx.notice(RobotNotice::DensityRefused {
                    version,
                    reason: e.to_string(),
                });
            }
        }
        for d in &got {
            self.on_density(cx, d);
        }
        if let Stage::Syncing(p) = self.stage.clone() {
            let have = self.density.latest_version();
            if have < p.density_version {
                cx.notice(RobotNotice::DensityBehind {
                    want: p.density_version,
                    have,
                });
            }
            self.accept_pose(cx, p);
        }
    }
}
