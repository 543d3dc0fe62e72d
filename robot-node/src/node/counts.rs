//! Lockstep: whether every robot the tick's counts announce in the
//! watched cells has been heard, and fetching those still missing.

use std::collections::HashMap;

use coverage_geometry::Vec2;
use coverage_wire::Message;
use coverage_zenoh::zenoh::query::{ConsolidationMode, QueryTarget};

use super::{Robot, COMPLETE_TIMEOUT, QUERY_TIMEOUT, RECHECK};

impl Robot {
    /// Cells of the watched block, with how many robots each should hold
    /// (by the tick's counts) and how many of them were heard.
    pub(super) fn shortfall(
        &self,
        tick: u64,
        cells: &[coverage_wire::CellKey],
    ) -> Vec<coverage_wire::CellKey> {
        let grid = self.nb.grid;
        let own = self
            .point()
            .map(|p| self.brain.project(p))
            .map(|p| grid.cell_of([p.x, p.y]));
        let mut heard: HashMap<usize, u16> = HashMap::new();
        for m in self.positions.values().filter(|m| m.tick == tick) {
            let p = self.brain.project(Vec2::new(m.point[0], m.point[1]));
            *heard
                .entry(grid.index(grid.cell_of([p.x, p.y])))
                .or_default() += 1;
        }
        cells
            .iter()
            .copied()
            .filter(|c| {
                let i = grid.index(*c);
                let mut expected = self.occupancy.get(i).copied().unwrap_or(0);
                if own == Some(*c) {
                    expected = expected.saturating_sub(1);
                }
                heard.get(&i).copied().unwrap_or(0) < expected
            })
            .collect()
    }

    /// Lockstep: computes once every robot of the watched cells has been
    /// heard; on a re-check, queries the cells still short first.
    pub(super) async fn try_complete(&mut self, tick: u64, recheck: bool) -> Result<(), String> {
        let block = self.nb.block();
        let mut short = self.shortfall(tick, &block);
        if !short.is_empty() && recheck {
            self.fetch(&short).await;
            short = self.shortfall(tick, &block);
        }
        if short.is_empty() || self.waiting_since.elapsed() >= COMPLETE_TIMEOUT {
            self.complete = short.is_empty();
            if !short.is_empty() {
                eprintln!("robot-node {}: tick {tick}: still missing robots in {} cells after {COMPLETE_TIMEOUT:?}; going on", self.id, short.len());
            }
            self.deadline = None;
            return self.after_positions(tick).await;
        }
        self.deadline = Some(tokio::time::Instant::now() + RECHECK);
        Ok(())
    }

    /// Real time: whether everyone heard last tick has sent tick `k`.
    pub(super) fn heard_all_again(&self, k: u64) -> bool {
        !self.heard_last.is_empty()
            && self
                .heard_last
                .iter()
                .all(|j| self.positions.get(j).is_some_and(|m| m.tick >= k))
    }

    pub(super) fn all_w(&self, tick: u64) -> bool {
        self.brain
            .integrals()
            .dg_dx_neighbors
            .iter()
            .all(|(j, _)| self.ws.get(j).is_some_and(|w| w.tick == tick))
    }

    /// Every robot's latest position in `cells`, by query.
    pub(super) async fn fetch(&mut self, cells: &[coverage_wire::CellKey]) {
        for c in cells {
            let query = self
                .session
                .get(self.keys.neighbourhood_cell(*c))
                .target(QueryTarget::All)
                .consolidation(ConsolidationMode::None)
                .timeout(QUERY_TIMEOUT);
            let Ok(replies) = query.await else {
                continue;
            };
            while let Ok(reply) = replies.recv_async().await {
                if let Ok(sample) = reply.result() {
                    if let Some(Message::Position(m)) =
                        self.traffic.decode_robot_sample(sample, &self.keys)
                    {
                        if m.id != self.id {
                            self.on_position(m);
                        }
                    }
                }
            }
        }
    }
}
