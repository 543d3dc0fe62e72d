//! Density updates: taken in version order, fetched from the world when a
//! pose names a version the robot lacks.

use coverage_wire::{DensityMsg, Message};
use coverage_zenoh::zenoh::query::{ConsolidationMode, QueryTarget};

use super::{Robot, QUERY_TIMEOUT};

impl Robot {
    /// Takes a density update if it is the next version; returns whether
    /// it did. Anything else (a repeat, a gap, an invalid update) is left:
    /// a gap is closed by [`Robot::sync_density`] when a pose asks for a
    /// version the robot lacks.
    pub(super) fn on_density(&mut self, d: &DensityMsg) -> bool {
        let density = &mut self.scenario.density;
        if d.version != density.latest_version() + 1 {
            return false;
        }
        match density.push_update(d.to_update()) {
            Ok(()) => true,
            Err(e) => {
                eprintln!(
                    "robot-node {}: density update {} refused: {e}",
                    self.id, d.version
                );
                false
            }
        }
    }

    /// Asks the world for every density update and takes the ones missing,
    /// until the robot holds `version` (or the query times out).
    pub(super) async fn sync_density(&mut self, version: u32) {
        let query = self
            .session
            .get(self.keys.density())
            .target(QueryTarget::All)
            .consolidation(ConsolidationMode::None)
            .timeout(QUERY_TIMEOUT);
        let mut updates = Vec::new();
        if let Ok(replies) = query.await {
            while let Ok(reply) = replies.recv_async().await {
                if let Ok(sample) = reply.result() {
                    if let Some(Message::Density(d)) = self.traffic.decode_sample(sample) {
                        updates.push(d);
                    }
                }
            }
        }
        updates.sort_by_key(|d| d.version);
        for d in &updates {
            self.on_density(d);
        }
        let have = self.scenario.density.latest_version();
        if have < version {
            eprintln!(
                "robot-node {}: the pose asks for density version {version}, the world gave up to {have}; computing with {have}",
                self.id
            );
        }
    }
}
