//! Lockstep and real time: the two ways a robot decides when it has heard
//! enough to compute. The world says which (`ClockMsg::lockstep`); each is
//! its own type with its own state.

use super::tuning::STALE_TICKS;
use crate::time::Time;

/// Lockstep: the tick's counts say how many robots publish in each grid
/// cell, and the robot waits until it has heard every one of them in the
/// cells it watches. Deterministic: the cell is the one the in-process
/// simulation computes, bit for bit.
#[derive(Debug, Clone, Default)]
pub struct Lockstep {
    /// The latest occupancy counts (row-major over the neighbourhood grid).
    pub occupancy: Vec<u16>,
    /// The tick they belong to.
    pub counts_tick: Option<u64>,
    /// When the robot started waiting for the robots the counts announce
    /// (or, Lee–Neumann, for its neighbours' `w`).
    pub waiting_since: Time,
    /// Whether every robot the counts announced was heard.
    pub complete: bool,
}

/// Real time: the robot computes at a deadline after its pose, or as soon
/// as everyone it heard last tick has sent this tick, with positions up to
/// [`STALE_TICKS`] old.
#[derive(Debug, Clone, Default)]
pub struct Realtime {
    /// Consecutive ticks whose cell came out uncertified.
    pub short_ticks: u32,
    /// The robots heard for the tick before the current one (by the time
    /// the current pose came), waited for before the deadline.
    pub heard_last: Vec<u32>,
    /// The first tick computed in real time (since the world was last
    /// lost).
    pub first_tick: Option<u64>,
    /// Until when that tick waits for a certified cell, while it does
    /// ([`super::tuning::FIRST_CELL_PATIENCE`]).
    pub first_cell_until: Option<Time>,
}

impl Realtime {
    /// Whether a robot publishes its position at tick `k`, if it publishes
    /// every `every` ticks ([`super::tuning::POSITION_EVERY`]): up to its
    /// first tick computed in real time (its neighbours' first cells wait
    /// for everyone's, and a robot that joins is heard at once), then on
    /// the ticks of its [`last_due`] schedule and no others. Its neighbours
    /// wait for its positions of those ticks only, so that an extra one
    /// would reach some of them in time and others not, and their cells
    /// would be built around different positions of it.
    pub fn publishes(&self, id: u32, k: u64, every: u64) -> bool {
        let starting = self.first_tick.is_none_or(|first| k <= first);
        starting || last_due(id, k, every) == k
    }

    /// Whether tick `k` is waiting for the positions that certify the
    /// robot's first cell at `now`.
    pub fn awaits_first_cell(&self, k: u64, now: Time) -> bool {
        self.first_tick == Some(k) && self.first_cell_until.is_some_and(|u| now < u)
    }
}

/// The last tick up to `k` on which robot `id`, publishing every `every`
/// ticks in real time, is due to publish: the ticks `t` with `(t + id)`
/// a multiple of `every` (`every` 0 counts as 1).
pub fn last_due(id: u32, k: u64, every: u64) -> u64 {
    let every = every.max(1);
    let phase = (k % every + u64::from(id) % every) % every;
    k.saturating_sub(phase)
}

/// Which of the two a robot follows now.
#[derive(Debug, Clone)]
pub enum Timing {
    /// See [`Lockstep`].
    Lockstep(Lockstep),
    /// See [`Realtime`].
    Realtime(Realtime),
}

impl Default for Timing {
    /// Until the world's clock says otherwise, lockstep (the cautious one:
    /// it waits for everyone).
    fn default() -> Self {
        Timing::Lockstep(Lockstep {
            complete: true,
            ..Lockstep::default()
        })
    }
}

impl Timing {
    /// Whether this is lockstep.
    pub fn is_lockstep(&self) -> bool {
        matches!(self, Timing::Lockstep(_))
    }

    /// Follows the world's mode, starting afresh when it changes.
    pub fn follow(&mut self, lockstep: bool) {
        if lockstep != self.is_lockstep() {
            *self = if lockstep {
                Timing::default()
            } else {
                Timing::Realtime(Realtime::default())
            };
        }
    }

    /// Whether a neighbour's message of tick `sent` counts at tick `tick`:
    /// in lockstep only this tick's, in real time up to [`STALE_TICKS`] old.
    pub fn fresh(&self, sent: u64, tick: u64) -> bool {
        match self {
            Timing::Lockstep(_) => sent == tick,
            Timing::Realtime(_) => sent.saturating_add(STALE_TICKS) >= tick,
        }
    }
}

/// The grid cell index a count refers to, with the robot's own cell
/// counted out (it does not hear itself).
pub(crate) fn expected(occupancy: &[u16], index: usize, own: bool) -> u16 {
    let n = occupancy.get(index).copied().unwrap_or(0);
    if own {
        n.saturating_sub(1)
    } else {
        n
    }
}

/// Counts per grid cell (row-major index) of the positions heard this
/// tick: a handful of cells, so a short list beats a map, and clearing it
/// keeps its memory.
#[derive(Debug, Clone, Default)]
pub struct CellCounts(Vec<(usize, u16)>);

impl CellCounts {
    /// Forgets every count.
    pub fn clear(&mut self) {
        self.0.clear();
    }

    /// The count of cell `i`.
    pub fn get(&self, i: usize) -> u16 {
        self.0.iter().find(|(c, _)| *c == i).map_or(0, |(_, n)| *n)
    }

    /// Adds one to cell `i`; returns the new count.
    pub fn bump(&mut self, i: usize) -> u16 {
        match self.0.iter_mut().find(|(c, _)| *c == i) {
            Some((_, n)) => {
                *n = n.saturating_add(1);
                *n
            }
            None => {
                self.0.push((i, 1));
                1
            }
        }
    }
}
