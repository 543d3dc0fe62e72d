//! Lockstep: the tick's counts say how many robots publish in each grid
//! cell, and the robot waits until it has heard every one of them in the
//! cells it watches, fetching those still missing. Deterministic: the cell
//! is the one the in-process simulation computes, bit for bit.

use coverage_geometry::Vec2;
use coverage_wire::{CellKey, ClockMsg, Phase, PositionMsg};

use super::neighbourhood::{Counted, Neighbourhood};
use super::pace::{Go, Look, Pace, Short};
use super::tick_counts::TickCounts;
use super::Tuning;
use crate::io::Rejection;
use crate::time::Time;

/// Where a lockstep robot is in gathering its tick.
#[derive(Debug, Clone, PartialEq)]
enum Gathering {
    /// Waiting for the tick's counts (or no tick under way).
    Counts,
    /// Counts known: waiting until every robot they announce in the
    /// watched cells has been heard.
    Completing,
    /// The cell asks for farther robots: fetching the cells within `need`
    /// until they hold as many robots as the counts say.
    Widening { need: f64, cells: Vec<CellKey> },
}

/// The lockstep policy and what only it keeps.
#[derive(Debug, Clone)]
pub(crate) struct Lockstep {
    recheck: std::time::Duration,
    complete_timeout: std::time::Duration,
    growth: f64,
    /// The occupancy counts of each tick, from its clocks.
    counts: TickCounts,
    /// When the robot started waiting for the robots the counts announce
    /// (or for its neighbours' `w`).
    waiting_since: Time,
    /// Whether every robot the counts announced was heard.
    complete: bool,
    /// How many robots the counts announce in the watched cells that have
    /// not been heard yet (`None`: to be counted again).
    missing: Option<u32>,
    gathering: Gathering,
}

impl Lockstep {
    pub fn new(tuning: Tuning) -> Self {
        Self {
            recheck: tuning.recheck,
            complete_timeout: tuning.complete_timeout,
            growth: tuning.lockstep_growth,
            counts: TickCounts::default(),
            waiting_since: Time::ZERO,
            complete: true,
            missing: None,
            gathering: Gathering::Counts,
        }
    }

    /// How many robots the counts announce in `cell` besides this one.
    fn announced(&self, cell: CellKey, hood: &Neighbourhood) -> u16 {
        let watch = &hood.watch;
        // The robot's own cell is where its key is: the cell of its site.
        let own = watch.own_cell() == Some(cell);
        let n = self
            .counts
            .in_force()
            .get(watch.grid.index(cell))
            .copied()
            .unwrap_or(0);
        if own {
            n.saturating_sub(1)
        } else {
            n
        }
    }

    /// How many robots announced in the watched cells are still unheard:
    /// counted once, then kept as positions arrive (each arrival is then
    /// O(1), not a pass over the watched cells).
    fn missing(&mut self, hood: &Neighbourhood) -> u32 {
        if let Some(m) = self.missing {
            return m;
        }
        let m = hood
            .watch
            .block()
            .iter()
            .map(|c| u32::from(self.announced(*c, hood).saturating_sub(hood.heard_in(*c))))
            .sum();
        self.missing = Some(m);
        m
    }

    /// Cells of `cells` that hold fewer robots heard than the counts say.
    fn shortfall(&self, cells: &[CellKey], hood: &Neighbourhood) -> Vec<CellKey> {
        cells
            .iter()
            .copied()
            .filter(|c| hood.heard_in(*c) < self.announced(*c, hood))
            .collect()
    }

    fn timed_out(&self, now: Time) -> bool {
        now.since(self.waiting_since) >= self.complete_timeout
    }

    /// Computes once every robot of the watched cells has been heard (or
    /// the wait timed out); else looks again after the recheck.
    fn try_complete(&mut self, look: &Look<'_>) -> Go {
        if self.missing(look.hood) == 0 {
            self.done_waiting(0)
        } else if self.timed_out(look.now) {
            let short = self.shortfall(look.hood.watch.block(), look.hood).len();
            self.done_waiting(short)
        } else if !look.timer_set && !look.fetching {
            Go::WaitUntil(look.now + self.recheck)
        } else {
            Go::Stay
        }
    }

    /// The wait is over: compute with what was heard.
    fn done_waiting(&mut self, short: usize) -> Go {
        self.complete = short == 0;
        self.gathering = Gathering::Counts;
        Go::Compute {
            radius: None,
            short,
        }
    }

    /// Completing or widening, `cells` still short: compute if none is (or
    /// the time is up), else `more`.
    fn short_or(&mut self, look: &Look<'_>, more: impl FnOnce(Vec<CellKey>) -> Go) -> Go {
        match self.gathering.clone() {
            Gathering::Completing => {
                let short = self.shortfall(look.hood.watch.block(), look.hood);
                if short.is_empty() || self.timed_out(look.now) {
                    self.done_waiting(short.len())
                } else {
                    more(short)
                }
            }
            Gathering::Widening { need, cells } => {
                let short = self.shortfall(&cells, look.hood);
                if short.is_empty() || self.timed_out(look.now) {
                    self.gathering = Gathering::Counts;
                    Go::Compute {
                        radius: Some(need),
                        short: 0,
                    }
                } else {
                    more(short)
                }
            }
            Gathering::Counts => Go::Stay,
        }
    }
}

impl Pace for Lockstep {
    fn name(&self) -> &'static str {
        "lockstep"
    }

    fn fits(&self, c: &ClockMsg) -> bool {
        c.lockstep
    }

    /// Only this tick's.
    fn fresh(&self, sent: u64, tick: u64) -> bool {
        sent == tick
    }

    fn publishes(&self, _: u32, _: u64) -> bool {
        true
    }

    fn agreed_site(&self, _: Option<&PositionMsg>, _: u64) -> Option<Vec2> {
        None
    }

    /// While its neighbours wait for the robot, the world waits too, and
    /// nothing moves: the watchdog runs only once its command is out.
    fn holds_watchdog(&self, busy: bool) -> bool {
        busy
    }

    fn complete(&self) -> bool {
        self.complete
    }

    fn waits_for_command(&self, k: u64) -> bool {
        self.counts.of() == Some(k)
    }

    fn world_lost(&mut self) {
        self.counts.forget();
    }

    fn took_over(&mut self, _: Option<Time>) -> Option<Time> {
        None
    }

    /// A tick's counts come with its poses' clock (and its recounts);
    /// see [`TickCounts::clock`] for which stand.
    fn clock(&mut self, c: &ClockMsg, current: bool) -> (bool, Option<Rejection>) {
        if !(current && matches!(c.phase, Phase::Poses | Phase::Recount)) {
            return (false, None);
        }
        let (changed, refused) = self.counts.clock(c);
        if changed {
            self.missing = None;
        }
        (changed, refused)
    }

    fn heard(&mut self, counted: Counted, hood: &Neighbourhood) {
        if let Some(missing) = self.missing.filter(|m| *m > 0) {
            let announced = self.announced(counted.cell, hood);
            if counted.heard <= announced && hood.watch.block().contains(&counted.cell) {
                self.missing = Some(missing - 1);
            }
        }
    }

    fn recount(&mut self) {
        self.missing = None;
    }

    /// Once the robot's position is out and the tick's counts are known
    /// (in either order), it waits for everyone they announce in its
    /// watched cells.
    fn begin(&mut self, k: u64, look: &Look<'_>) -> Go {
        if self.counts.begin(k) {
            self.missing = None;
        }
        self.gathering = Gathering::Counts;
        self.counts(k, look)
    }

    fn position(&mut self, _: u64, look: &Look<'_>) -> Go {
        match self.gathering {
            Gathering::Completing => self.try_complete(look),
            _ => Go::Stay,
        }
    }

    fn fetched_position(&mut self, k: u64, look: &Look<'_>) -> Go {
        self.position(k, look)
    }

    fn counts(&mut self, k: u64, look: &Look<'_>) -> Go {
        if self.counts.of() != Some(k) {
            return Go::Stay;
        }
        match self.gathering {
            Gathering::Counts => {
                self.waiting_since = look.now;
                self.gathering = Gathering::Completing;
                self.try_complete(look)
            }
            Gathering::Completing => self.try_complete(look),
            Gathering::Widening { .. } => Go::Stay,
        }
    }

    /// A look again while positions are missing: query the cells still
    /// short (unless the answers are on their way).
    fn due(&mut self, _: u64, look: &Look<'_>) -> Go {
        if look.fetching {
            return Go::Stay;
        }
        self.short_or(look, Go::Fetch)
    }

    fn fetched(&mut self, _: u64, look: &Look<'_>) -> Go {
        let recheck = look.now + self.recheck;
        self.short_or(look, |_| Go::WaitUntil(recheck))
    }

    /// Fetches the farther cells for this tick and tries again, by at
    /// least a quarter per round.
    fn short(
        &mut self,
        _: u64,
        radius: f64,
        asks: f64,
        _: f64,
        site: Vec2,
        look: &Look<'_>,
    ) -> Short {
        let need = asks.max(radius * self.growth);
        let cells = look.hood.watch.cells_beyond([site.x, site.y], need);
        if cells.is_empty() {
            return Short::Retry(need);
        }
        self.gathering = Gathering::Widening {
            need,
            cells: cells.clone(),
        };
        Short::Widen(cells)
    }

    fn certified(&mut self, _: u64) {}

    fn exchange(&mut self, now: Time) -> Time {
        self.waiting_since = now;
        now + self.recheck
    }

    fn exchange_ends_when_heard(&self) -> bool {
        true
    }

    fn exchange_due(&self, now: Time, all_in: bool) -> Option<Time> {
        (!self.timed_out(now) && !all_in).then(|| now + self.recheck)
    }
}

#[cfg(test)]
mod tests {
    use coverage_geometry::Rect;
    use coverage_wire::{NeighbourGrid, PositionMsg};

    use super::*;
    use crate::robot::watch::Watch;

    /// Robot 1's neighbourhood on a 3 m × 1 m arena of three 1 m cells,
    /// watching all three from the middle one.
    fn hood() -> Neighbourhood {
        let grid = NeighbourGrid::for_arena([0.0, 3.0], [0.0, 1.0], 3);
        let arena = Rect::new([0.0, 3.0], [0.0, 1.0]).unwrap();
        let mut h = Neighbourhood::new(arena, Watch::new(grid, 2.0, 4));
        h.watch.update(1, [1.5, 0.5], 2.0, &mut Vec::new());
        h
    }

    fn look(ms: u64, hood: &Neighbourhood, timer_set: bool) -> Look<'_> {
        Look {
            now: Time::ZERO + std::time::Duration::from_millis(ms),
            hood,
            arrived: Some(Time::ZERO),
            fetching: false,
            timer_set,
        }
    }

    fn hear(l: &mut Lockstep, h: &mut Neighbourhood, id: u32, x: f64) {
        let m = PositionMsg::new(id, 0, [x, 0.5]);
        let counted = h.take_position(&m, Some(0), Some(0), 3).unwrap().unwrap();
        l.heard(counted, h);
    }

    fn counts(l: &mut Lockstep) {
        let c = ClockMsg::new(0, 0.0, 0, Phase::Poses, true).with_occupancy(vec![1, 1, 1]);
        assert_eq!(l.clock(&c, true), (true, None));
    }

    #[test]
    fn a_later_ticks_clock_waits_for_its_pose_and_conflicting_counts_keep_the_least() {
        let t = Tuning::default();
        let mut l = Lockstep::new(t);
        let h = hood();
        let clock = |tick, phase, counts: Vec<u16>| {
            ClockMsg::new(tick, 0.0, 0, phase, true).with_occupancy(counts)
        };
        let conflict = Some(Rejection::ConflictingClock);
        assert_eq!(
            l.clock(&clock(0, Phase::Poses, vec![1, 1, 1]), true),
            (true, None)
        );
        l.begin(0, &look(0, &h, false));
        // A clock of tick 1 with 200 robots a cell (forged, or early):
        // kept for tick 1, the counts of tick 0 stand.
        let flood = clock(1, Phase::Poses, vec![200, 200, 200]);
        assert_eq!(l.clock(&flood, true), (false, None));
        assert_eq!(
            (l.counts.of(), l.counts.in_force().to_vec()),
            (Some(0), vec![1, 1, 1])
        );
        // The world's own clock of tick 1 comes later: the smaller count
        // of each cell stands, and the conflict is counted.
        assert_eq!(
            l.clock(&clock(1, Phase::Poses, vec![1, 2, 1]), true),
            (false, conflict)
        );
        l.begin(1, &look(1, &h, false));
        assert_eq!(
            (l.counts.of(), l.counts.in_force().to_vec()),
            (Some(1), vec![1, 2, 1])
        );
        // In force, the same: a flood changes nothing, a recount that
        // raises a count is counted, one that lowers is taken.
        assert_eq!(l.clock(&flood, true), (false, conflict));
        assert_eq!(
            l.clock(&clock(1, Phase::Recount, vec![2, 2, 1]), true),
            (false, conflict)
        );
        assert_eq!(
            l.clock(&clock(1, Phase::Recount, vec![1, 1, 1]), true),
            (true, None)
        );
        assert_eq!(l.counts.in_force(), [1, 1, 1]);
    }

    #[test]
    fn it_computes_once_everyone_the_counts_announce_is_heard() {
        let t = Tuning::default();
        let mut l = Lockstep::new(t);
        let mut h = hood();
        counts(&mut l);
        let recheck = Time::ZERO + t.recheck;
        assert_eq!(l.begin(0, &look(0, &h, false)), Go::WaitUntil(recheck));
        hear(&mut l, &mut h, 0, 0.5);
        assert_eq!(
            l.position(0, &look(1, &h, true)),
            Go::Stay,
            "robot 2 missing"
        );
        hear(&mut l, &mut h, 2, 2.5);
        assert_eq!(l.position(0, &look(2, &h, true)), Go::COMPUTE);
        assert!(l.complete());
    }

    #[test]
    fn the_counts_may_come_after_the_pose_and_a_late_wait_goes_on_short() {
        let t = Tuning::default();
        let mut l = Lockstep::new(t);
        let mut h = hood();
        assert_eq!(l.begin(0, &look(0, &h, false)), Go::Stay, "no counts yet");
        hear(&mut l, &mut h, 0, 0.5);
        counts(&mut l);
        assert_eq!(
            l.counts(0, &look(1, &h, false)),
            Go::WaitUntil(Time::ZERO + std::time::Duration::from_millis(1) + t.recheck)
        );
        // Robot 2's cell is short: fetched, then given up on.
        assert_eq!(
            l.due(0, &look(30, &h, true)),
            Go::Fetch(vec![CellKey { x: 2, y: 0 }])
        );
        let late = t.complete_timeout.as_millis() as u64 + 1;
        assert_eq!(
            l.due(0, &look(late, &h, false)),
            Go::Compute {
                radius: None,
                short: 1
            }
        );
        assert!(!l.complete());
    }

    #[test]
    fn a_short_cell_widens_to_farther_cells_by_at_least_its_growth() {
        let t = Tuning::default();
        let mut l = Lockstep::new(t);
        let h = hood();
        let site = Vec2::new(1.5, 0.5);
        // Everything is watched already: compute again with the growth.
        assert_eq!(
            l.short(0, 1.0, 1.1, 0.0, site, &look(0, &h, false)),
            Short::Retry(1.0 * t.lockstep_growth)
        );
        // A watch of the middle cell alone: the others are fetched first.
        let mut narrow = hood();
        narrow.watch.update(1, [1.5, 0.5], 0.1, &mut Vec::new());
        for _ in 0..4 {
            narrow.watch.update(1, [1.5, 0.5], 0.1, &mut Vec::new());
        }
        match l.short(0, 0.1, 1.5, 0.0, site, &look(0, &narrow, false)) {
            Short::Widen(cells) => assert!(!cells.is_empty()),
            other => panic!("{other:?}"),
        }
        assert_eq!(
            l.position(0, &look(1, &narrow, false)),
            Go::Stay,
            "widening"
        );
    }
}
