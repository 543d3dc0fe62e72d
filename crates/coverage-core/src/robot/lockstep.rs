//! Lockstep: whether every robot the tick's counts announce in the watched
//! cells has been heard, and fetching those still missing.

use coverage_wire::{CellKey, Pattern};

use super::run::{Pending, Robot, Stage};
use super::timing::{expected, Timing};
use super::tuning::{COMPLETE_TIMEOUT, QUERY_TIMEOUT, RECHECK};
use super::{Ctx, RobotNotice};
use crate::io::Net;

impl Robot {
    /// Cells of `cells` that hold fewer robots heard at `tick` than the
    /// tick's counts say.
    pub(super) fn shortfall(&self, tick: u64, cells: &[CellKey]) -> Vec<CellKey> {
        let short = self.short_cell(tick);
        cells.iter().copied().filter(|c| short(*c)).collect()
    }

    /// How many robots the counts announce in `cell` besides this one
    /// (lockstep; 0 in real time).
    pub(super) fn announced(&self, cell: CellKey) -> u16 {
        let Timing::Lockstep(ls) = &self.timing else {
            return 0;
        };
        // The robot's own cell is where its key is: the cell of its site.
        let own = self.watch.own_cell() == Some(cell);
        expected(&ls.occupancy, self.watch.grid.index(cell), own)
    }

    /// How many robots announced in the watched cells at `tick` are still
    /// unheard: counted once, then kept as positions arrive (each arrival
    /// is then O(1), not a pass over the watched cells).
    fn missing(&mut self, tick: u64) -> u32 {
        if self.tick() != Some(tick) {
            return u32::MAX;
        }
        if let Some(m) = self.block_missing {
            return m;
        }
        let grid = self.watch.grid;
        let m = self
            .watch
            .block()
            .iter()
            .map(|c| {
                let heard = self.heard_in.get(grid.index(*c));
                u32::from(self.announced(*c).saturating_sub(heard))
            })
            .sum();
        self.block_missing = Some(m);
        m
    }

    /// Whether a cell holds fewer robots heard at `tick` than the counts
    /// say.
    fn short_cell(&self, tick: u64) -> impl Fn(CellKey) -> bool + '_ {
        // Counts of another tick say nothing: every cell is short.
        let current = self.tick() == Some(tick);
        move |c| {
            if !self.timing.is_lockstep() {
                return false;
            }
            if !current {
                return true;
            }
            let i = self.watch.grid.index(c);
            self.heard_in.get(i) < self.announced(c)
        }
    }

    /// Once the robot's position of tick `k` is out and the tick's counts
    /// are known (in either order), it waits for everyone they announce in
    /// its watched cells.
    pub(super) fn start_completing(&mut self, cx: &mut Ctx<'_>, k: u64) {
        let Timing::Lockstep(ls) = &mut self.timing else {
            return;
        };
        if ls.counts_tick != Some(k) {
            return;
        }
        match self.stage {
            Stage::Gathering(t) if t == k => {
                ls.waiting_since = cx.now;
                self.stage = Stage::Completing(k);
                self.try_complete(cx, k);
            }
            Stage::Completing(t) if t == k => self.try_complete(cx, k),
            _ => {}
        }
    }

    /// Computes once every robot of the watched cells has been heard (or
    /// the wait timed out); else looks again after [`RECHECK`].
    pub(super) fn try_complete(&mut self, cx: &mut Ctx<'_>, k: u64) {
        if self.missing(k) == 0 {
            self.complete(cx, k, 0);
        } else if self.timed_out(cx.now) {
            let short = self.shortfall(k, self.watch.block()).len();
            self.complete(cx, k, short);
        } else if self.stage_wake.is_none() && !self.fetching(k) {
            self.stage_wake = Some(cx.now + RECHECK);
        }
    }

    /// The wait is over: compute with what was heard.
    fn complete(&mut self, cx: &mut Ctx<'_>, k: u64, short: usize) {
        if let Timing::Lockstep(ls) = &mut self.timing {
            ls.complete = short == 0;
            if short > 0 {
                cx.notice(RobotNotice::StillMissing {
                    tick: k,
                    cells: short,
                    after: COMPLETE_TIMEOUT,
                });
            }
        }
        self.stage_wake = None;
        self.compute(cx, k, self.watch.radius);
    }

    /// A re-check while positions are missing: query the cells still short.
    pub(super) fn recheck(&mut self, cx: &mut Ctx<'_>, k: u64) {
        if self.fetching(k) {
            return; // the answers are on their way
        }
        let short = self.shortfall(k, self.watch.block());
        if short.is_empty() || self.timed_out(cx.now) {
            self.complete(cx, k, short.len());
        } else {
            self.fetch(cx, k, &short);
        }
    }

    /// Widening: the farther cells are queried until they hold as many
    /// robots as the counts say (or the time runs out).
    pub(super) fn widen(&mut self, cx: &mut Ctx<'_>, tick: u64, need: f64, cells: Vec<CellKey>) {
        self.fetch(cx, tick, &cells);
        self.stage = Stage::Widening { tick, need, cells };
    }

    /// Widening, after a pause: query again what is still short.
    pub(super) fn rewiden(&mut self, cx: &mut Ctx<'_>, tick: u64, need: f64, cells: &[CellKey]) {
        if self.fetching(tick) {
            return;
        }
        let short = self.shortfall(tick, cells);
        if short.is_empty() || self.timed_out(cx.now) {
            self.compute(cx, tick, need);
        } else {
            self.fetch(cx, tick, &short);
        }
    }

    /// Every query of cells for the tick under way is answered.
    pub(super) fn fetched(&mut self, cx: &mut Ctx<'_>) {
        match self.stage.clone() {
            Stage::Completing(k) => {
                let short = self.shortfall(k, self.watch.block());
                if short.is_empty() || self.timed_out(cx.now) {
                    self.complete(cx, k, short.len());
                } else {
                    self.stage_wake = Some(cx.now + RECHECK);
                }
            }
            Stage::Widening { tick, need, cells } => {
                let short = self.shortfall(tick, &cells);
                if short.is_empty() || self.timed_out(cx.now) {
                    self.compute(cx, tick, need);
                } else {
                    self.stage_wake = Some(cx.now + RECHECK);
                }
            }
            _ => {}
        }
    }

    /// Asks every robot in `cells` for its latest position.
    fn fetch(&mut self, cx: &mut Ctx<'_>, tick: u64, cells: &[CellKey]) {
        for c in cells {
            let query = cx.query_id();
            self.queries.insert(query, Pending::Cells(tick));
            cx.net(Net::Query {
                query,
                target: Pattern::Cell(*c),
                timeout: QUERY_TIMEOUT,
            });
        }
    }

    /// Whether queries of cells for `tick` are still out.
    pub(super) fn fetching(&self, tick: u64) -> bool {
        self.queries
            .values()
            .any(|q| matches!(q, Pending::Cells(t) if *t == tick))
    }
}
