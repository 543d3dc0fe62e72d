//! `network.json`: each robot's counters over the run, from the commands
//! it sent (every command carries the robot's counts of the tick).

use std::collections::BTreeMap;

use serde::Serialize;

use coverage_wire::{CommandMsg, Losses, Rejections};

/// Percentile `q` of sorted values.
pub(crate) fn percentile<T: Copy>(sorted: &[T], q: f64) -> Option<T> {
    if sorted.is_empty() {
        return None;
    }
    let i = ((sorted.len() - 1) as f64 * q).round() as usize;
    Some(sorted[i.min(sorted.len() - 1)])
}

/// One robot's network counters over the run.
#[derive(Debug, Clone, Default)]
struct Net {
    ticks: u64,
    positions_sum: u64,
    positions_max: u32,
    from_delaunay_sum: u64,
    degree_sum: u64,
    bytes_in: u64,
    bytes_out: u64,
    rejected: u64,
    rejections: Rejections,
    compute_us: Vec<u32>,
    missing: u64,
    losses: Losses,
}

/// Every robot's counters, by id.
#[derive(Debug, Clone, Default)]
pub(crate) struct NetCounters(BTreeMap<u32, Net>);

impl NetCounters {
    /// Robot `id` sent no command the world could apply at a tick.
    pub fn missed(&mut self, id: u32) {
        self.0.entry(id).or_default().missing += 1;
    }

    /// Robot `id`'s command of its tick, on time.
    pub fn command(&mut self, id: u32, c: &CommandMsg) {
        let n = self.0.entry(id).or_default();
        n.ticks += 1;
        n.positions_sum += u64::from(c.stats.positions_this_tick);
        n.positions_max = n.positions_max.max(c.stats.positions_this_tick);
        n.from_delaunay_sum += u64::from(c.stats.from_delaunay_this_tick);
        n.degree_sum += c.neighbors.len() as u64;
        n.bytes_in = c.stats.bytes_in;
        n.bytes_out = c.stats.bytes_out;
        n.rejected = c.stats.rejected;
        n.rejections = c.stats.rejections;
        n.losses = c.stats.losses;
        n.compute_us.push(c.compute_us);
    }

    /// The robots' counts of the messages of a tick they never took, summed
    /// (each robot's as its last command gave them).
    pub fn losses(&self) -> LossTotals {
        let mut t = LossTotals::default();
        for n in self.0.values() {
            t.pose += u64::from(n.losses.pose);
            t.pose_replaced += u64::from(n.losses.pose_replaced);
            t.clock += u64::from(n.losses.clock);
            t.position += u64::from(n.losses.position);
        }
        t
    }

    /// `network.json`, with the world's own counts of rejected payloads.
    pub fn file(&self, world_rejected: u64, world_rejections: Rejections) -> NetFile {
        let robots: Vec<NetRobot> = self
            .0
            .iter()
            .map(|(id, n)| {
                let mut c = n.compute_us.clone();
                c.sort_unstable();
                let ticks = n.ticks.max(1) as f64;
                NetRobot {
                    id: *id,
                    position_msgs_per_tick_mean: n.positions_sum as f64 / ticks,
                    position_msgs_per_tick_max: n.positions_max,
                    delaunay_share: if n.positions_sum > 0 {
                        n.from_delaunay_sum as f64 / n.positions_sum as f64
                    } else {
                        0.0
                    },
                    bytes_in: n.bytes_in,
                    bytes_out: n.bytes_out,
                    rejected_payloads: n.rejected,
                    rejections: n.rejections,
                    mean_delaunay_degree: n.degree_sum as f64 / ticks,
                    compute_us_p50: percentile(&c, 0.5).unwrap_or(0),
                    compute_us_p99: percentile(&c, 0.99).unwrap_or(0),
                    missed_ticks: n.missing,
                    losses: n.losses,
                }
            })
            .collect();
        let k = robots.len().max(1) as f64;
        NetFile {
            robots_count: robots.len(),
            mean_delaunay_degree: robots.iter().map(|r| r.mean_delaunay_degree).sum::<f64>() / k,
            position_msgs_per_tick_mean: robots
                .iter()
                .map(|r| r.position_msgs_per_tick_mean)
                .sum::<f64>()
                / k,
            world_rejected_payloads: world_rejected,
            world_rejections,
            robots,
        }
    }
}

/// One robot's line of `network.json`.
#[derive(Debug, Clone, Serialize)]
pub struct NetRobot {
    id: u32,
    position_msgs_per_tick_mean: f64,
    position_msgs_per_tick_max: u32,
    delaunay_share: f64,
    bytes_in: u64,
    bytes_out: u64,
    rejected_payloads: u64,
    /// Of those, the ones that decoded but were implausible, by reason.
    rejections: Rejections,
    mean_delaunay_degree: f64,
    compute_us_p50: u32,
    compute_us_p99: u32,
    missed_ticks: u64,
    /// The messages of a tick it never took, by kind.
    losses: Losses,
}

/// The robots' counts of the messages of a tick they never took.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LossTotals {
    /// Poses skipped (lost or replaced).
    pub pose: u64,
    /// Of those, replaced by a newer one before they were taken.
    pub pose_replaced: u64,
    /// Clocks skipped.
    pub clock: u64,
    /// Neighbours' positions missed.
    pub position: u64,
}

/// `network.json`.
#[derive(Debug, Clone, Serialize)]
pub struct NetFile {
    robots_count: usize,
    mean_delaunay_degree: f64,
    position_msgs_per_tick_mean: f64,
    world_rejected_payloads: u64,
    /// Of those, the ones that decoded but were implausible, by reason.
    world_rejections: Rejections,
    robots: Vec<NetRobot>,
}
