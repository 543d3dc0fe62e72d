//! A lockstep robot's occupancy counts, tick by tick: those in force are of
//! the clock of the robot's own tick; a later tick's wait for its pose.
//!
//! The world puts a tick's clock once, before its poses, and a recount of
//! the tick (a robot was lost) only ever lowers its counts. Two different
//! clocks of one tick (one of them forged, which cannot be told from the
//! other) leave the smaller count of each cell: a forged flood of robots
//! never makes a robot wait for ghosts, and a forged low count costs it at
//! most that tick's wait.

use coverage_wire::{ClockMsg, Phase};

use crate::io::Rejection;

/// The counts in force and those of a later tick.
#[derive(Debug, Clone, Default)]
pub(crate) struct TickCounts {
    /// The counts in force (row-major over the neighbourhood grid).
    in_force: Vec<u16>,
    /// The tick they belong to.
    of: Option<u64>,
    /// The tick whose pose the robot took last (`None`: none, or the world
    /// was lost).
    tick: Option<u64>,
    /// A later tick's counts, kept until the robot takes its pose.
    ahead: Option<(u64, Vec<u16>)>,
}

impl TickCounts {
    /// The counts in force.
    pub fn in_force(&self) -> &[u16] {
        &self.in_force
    }

    /// The tick of the counts in force.
    pub fn of(&self) -> Option<u64> {
        self.of
    }

    /// The counts of clock `c` (a tick's clock or a recount): returns
    /// whether the counts in force changed, and a refusal to count when `c`
    /// conflicts with counts held for its tick (all but a recount that
    /// lowers them).
    pub fn clock(&mut self, c: &ClockMsg) -> (bool, Option<Rejection>) {
        let later = self.tick.is_some_and(|t| c.tick > t);
        let held = if later {
            self.ahead
                .as_mut()
                .filter(|(t, _)| *t == c.tick)
                .map(|(_, counts)| counts)
        } else if self.of == Some(c.tick) {
            Some(&mut self.in_force)
        } else {
            None
        };
        match held {
            Some(counts) if *counts == c.occupancy => (false, None),
            Some(counts) => {
                let recount = c.phase == Phase::Recount && lowers(counts, &c.occupancy);
                let merged = least(counts, &c.occupancy);
                let changed = merged != *counts;
                *counts = merged;
                (
                    changed && !later,
                    (!recount).then_some(Rejection::ConflictingClock),
                )
            }
            None if later => {
                self.ahead = Some((c.tick, c.occupancy.clone()));
                (false, None)
            }
            None => {
                self.in_force.clone_from(&c.occupancy);
                self.of = Some(c.tick);
                (true, None)
            }
        }
    }

    /// The robot took the pose of tick `k`: returns whether counts kept for
    /// it are now in force.
    pub fn begin(&mut self, k: u64) -> bool {
        self.tick = Some(k);
        match self.ahead.take() {
            Some((t, counts)) if t == k => {
                self.in_force = counts;
                self.of = Some(k);
                true
            }
            Some(later) if later.0 > k => {
                self.ahead = Some(later);
                false
            }
            _ => false,
        }
    }

    /// The world was lost: no tick to judge clocks by.
    pub fn forget(&mut self) {
        self.tick = None;
        self.ahead = None;
    }
}

/// Whether `new` counts no more robots than `old` in any cell (a recount
/// after a loss), over the same grid.
fn lowers(old: &[u16], new: &[u16]) -> bool {
    old.len() == new.len() && new.iter().zip(old).all(|(n, o)| n <= o)
}

/// The smaller count of each cell of two clocks over the same grid (one of
/// another grid is forged: `held` stands).
fn least(held: &[u16], other: &[u16]) -> Vec<u16> {
    if held.len() != other.len() {
        return held.to_vec();
    }
    held.iter().zip(other).map(|(a, b)| (*a).min(*b)).collect()
}
