//! The robot's neighbourhood: the cells it watches, its neighbours'
//! positions and `w`s, the members the world's clock named, who was heard
//! this tick, and its own position as it last made and put it.

use std::collections::btree_map::Entry;
use std::collections::BTreeMap;

use coverage_geometry::{Rect, Vec2};
use coverage_laws::Heard;
use coverage_wire::{CellKey, PositionMsg};

use super::physics::Reach;
use super::plausible::{self, Members, SharedClock, AHEAD_TICKS, MAX_HEARD};
use super::watch::Watch;
use crate::io::Rejection;

/// Counts per grid cell (row-major index) of the positions heard this
/// tick: a handful of cells, so a short list beats a map, and clearing it
/// keeps its memory.
#[derive(Debug, Clone, Default)]
pub(crate) struct CellCounts(Vec<(usize, u16)>);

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

/// A position of the tick under way, counted in its grid cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Counted {
    /// The grid cell its (projected) point is in.
    pub cell: CellKey,
    /// How many of the tick's positions that cell now holds.
    pub heard: u16,
}

/// What the robot holds of the robots near it.
#[derive(Debug, Clone)]
pub(crate) struct Neighbourhood {
    /// The arena (positions are projected onto it, as the cells are made).
    domain: Rect,
    /// Where a neighbour can be, from where it was.
    reach: Reach,
    /// The cells the robot publishes in and listens to.
    pub watch: Watch,
    /// Each neighbour's latest position.
    positions: BTreeMap<u32, PositionMsg>,
    /// Each neighbour's position of the tick before its latest one taken:
    /// what its next position is judged by when two copies of the latest
    /// disagreed (one is forged, and which one cannot be told).
    anchors: BTreeMap<u32, PositionMsg>,
    /// Neighbours whose latest tick came in two different copies, with the
    /// copy refused.
    contested: BTreeMap<u32, PositionMsg>,
    /// What each neighbour sent in its last second exchange, and its tick.
    ws: BTreeMap<u32, (u64, Heard)>,
    /// Who the world's latest clock named: neighbours' messages from
    /// anyone else are refused.
    members: Members,
    /// Position messages of the tick under way heard.
    heard_count: u32,
    /// The tick's positions heard per grid cell (row-major index), kept as
    /// they arrive so that lockstep's completion check is a look-up.
    heard_in: CellCounts,
    /// The Delaunay neighbours of the last cell.
    neighbours: Vec<u32>,
    /// Of the tick's positions, those of Delaunay neighbours.
    from_delaunay: u32,
    /// The robot's position as it last made it: what queries of its key get.
    latest: Option<PositionMsg>,
    /// The robot's position as it last put it on the network.
    published: Option<PositionMsg>,
    /// Scratch for the positions that count.
    known: Vec<(u32, Vec2)>,
    /// Ticks between a neighbour's positions (`--position-every`).
    period: u64,
    /// Neighbours' positions missed: [`Self::missed_positions`].
    missed: u32,
}

/// A gap of more ticks than this between two messages of one sender is an
/// outage (a pause, a stretch out of earshot), not lost messages.
pub(crate) const MAX_COUNTED_GAP: u64 = 64;

impl Neighbourhood {
    /// An empty neighbourhood on `domain`, watched by `watch`.
    pub fn new(domain: Rect, watch: Watch) -> Self {
        Self {
            reach: Reach::new(&domain),
            domain,
            watch,
            positions: BTreeMap::new(),
            anchors: BTreeMap::new(),
            contested: BTreeMap::new(),
            ws: BTreeMap::new(),
            members: Members::default(),
            heard_count: 0,
            heard_in: CellCounts::default(),
            neighbours: Vec::new(),
            from_delaunay: 0,
            latest: None,
            published: None,
            known: Vec::new(),
            period: 1,
            missed: 0,
        }
    }

    /// The same, with neighbours that put a position every `period` ticks.
    pub fn with_period(mut self, period: u64) -> Self {
        self.period = period.max(1);
        self
    }

    /// Neighbours' positions missed so far: each time a neighbour's next
    /// position came more than one period after the one before (at most
    /// [`MAX_COUNTED_GAP`] ticks later), the periods between.
    pub fn missed_positions(&self) -> u32 {
        self.missed
    }

    /// The same, refusing a position farther from the sender's last one
    /// than `max_step` (m) per tick.
    pub fn with_max_step(mut self, max_step: f64) -> Self {
        self.reach = self.reach.with_max_step(max_step);
        self
    }

    /// Keeps a neighbour's position if its tick is plausible at the robot's
    /// `own` tick (`None`: no pose), its sender a member, and it is not
    /// older than the one held; a new sender only while there is room. One
    /// of the tick under way (`current`) heard for the first time is
    /// counted, and returned.
    ///
    /// # Errors
    /// Why it was refused (to be counted).
    pub fn take_position(
        &mut self,
        m: &PositionMsg,
        own: Option<u64>,
        current: Option<u64>,
        stale: u64,
    ) -> Result<Option<Counted>, Rejection> {
        plausible::neighbour_tick(own, m.tick, stale)?;
        self.members.admits(m.id, m.tick)?;
        let held = self.positions.get(&m.id);
        if held.is_some_and(|o| m.tick < o.tick) {
            return Ok(None); // older than the one held
        }
        if held.is_some_and(|o| o.tick == m.tick && o.point != m.point) {
            // Two copies of one tick: one is forged, and which cannot be
            // told. The first stands for this tick; the next is judged by
            // either copy or the tick before, so a forged copy costs no
            // more than this tick.
            // The rival is kept only if it passes what a first copy would.
            let anchor = self.anchors.get(&m.id);
            if !self.contested.contains_key(&m.id)
                && self.near_its_cell(m)
                && (anchor.is_none() || self.reach.allows(m, anchor, stale))
            {
                self.contested.insert(m.id, *m);
            }
            return Err(Rejection::ImplausiblePosition);
        }
        if !self.near_its_cell(m) {
            return Err(Rejection::ImplausiblePosition);
        }
        let plausible = match self.contested.get(&m.id) {
            Some(rival) => [Some(rival), held, self.anchors.get(&m.id)]
                .into_iter()
                .flatten()
                .any(|o| self.reach.allows(m, Some(o), stale)),
            None => self.reach.allows(m, held, stale),
        };
        if !plausible {
            return Err(Rejection::ImplausiblePosition);
        }
        let full = self.positions.len() >= MAX_HEARD;
        let old = match self.positions.entry(m.id) {
            Entry::Occupied(mut e) => {
                let old = *e.get();
                if m.tick < old.tick {
                    return Ok(None);
                }
                e.insert(*m);
                if m.tick > old.tick && self.contested.remove(&m.id).is_none() {
                    self.anchors.insert(m.id, old);
                }
                let gap = m.tick - old.tick;
                if gap <= MAX_COUNTED_GAP {
                    let lost = (gap / self.period).saturating_sub(1);
                    self.missed = self.missed.saturating_add(lost as u32);
                }
                Some(old.tick)
            }
            Entry::Vacant(_) if full => return Err(Rejection::TooMany),
            Entry::Vacant(e) => {
                e.insert(*m);
                None
            }
        };
        Ok((Some(m.tick) == current && old != current).then(|| self.count(m)))
    }

    /// Keeps a neighbour's `w` (or its term for this robot) of `tick`, if
    /// plausible at `own`, from a member, with room, and not older.
    ///
    /// # Errors
    /// Why it was refused (to be counted).
    pub fn take_w(
        &mut self,
        tick: u64,
        h: Heard,
        own: Option<u64>,
        stale: u64,
    ) -> Result<(), Rejection> {
        self.members.admits(h.id, tick)?;
        if self.ws.len() >= MAX_HEARD && !self.ws.contains_key(&h.id) {
            return Err(Rejection::TooMany);
        }
        plausible::neighbour_tick(own, tick, stale)?;
        if self.ws.get(&h.id).is_none_or(|old| tick >= old.0) {
            self.ws.insert(h.id, (tick, h));
        }
        Ok(())
    }

    /// A clock named the members of tick `named`: unless `keep` (a planted
    /// bug), what was taken from anyone else goes. Returns whether anything
    /// went (the tick's positions are then to be counted again).
    ///
    /// Each clock replaces the last one's members, as its counts do, and
    /// never only a later one: a robot without a pose takes a clock of any
    /// tick, and a forged clock of a far tick that naming nobody would
    /// otherwise keep every neighbour out for good.
    ///
    /// A clock that gives the members' cells replaces those held, and what
    /// was taken far from its sender's cell goes too (taken before any
    /// clock, when there was nothing to judge it by).
    pub fn new_members(&mut self, clock: SharedClock, keep: bool) -> bool {
        let Some(c) = clock.get() else {
            return false;
        };
        self.members.tick = Some(c.tick);
        let gives_cells = !c.member_cells.is_empty() && c.member_cells.len() == c.members.len();
        if gives_cells {
            self.members.cells = Some(clock.clone());
        }
        self.members.named = Some(clock);
        if keep {
            return false;
        }
        let before = (self.positions.len(), self.ws.len());
        let far: Vec<u32> = self
            .positions
            .values()
            .filter(|m| !self.near_its_cell(m))
            .map(|m| m.id)
            .collect();
        for id in far {
            self.positions.remove(&id);
        }
        let members = &self.members;
        self.positions.retain(|id, m| members.keeps(*id, m.tick));
        self.ws.retain(|id, (tick, _)| members.keeps(*id, *tick));
        self.tidy();
        (self.positions.len(), self.ws.len()) != before
    }

    /// A pose of `tick` was taken: nothing older than `stale` ticks can
    /// count again, nor anything beyond what a genuine neighbour sends
    /// (taken before the robot had a tick to judge them by).
    pub fn prune(&mut self, tick: u64, stale: u64) {
        let oldest = tick.saturating_sub(stale);
        let newest = tick.saturating_add(AHEAD_TICKS);
        let near = |t: u64| (oldest..=newest).contains(&t);
        self.positions.retain(|_, m| near(m.tick));
        self.ws.retain(|_, m| near(m.0));
        self.tidy();
    }

    /// Whether `m` lies near the cell the latest clock that gave cells put
    /// its sender in (no such clock, or the sender not in it: yes).
    fn near_its_cell(&self, m: &PositionMsg) -> bool {
        self.members.cell(m.id).is_none_or(|(cell, named)| {
            self.reach
                .near_cell(m, &self.watch.grid, cell, m.tick.abs_diff(named))
        })
    }

    /// Forgets the anchors of neighbours no longer held.
    fn tidy(&mut self) {
        let held = &self.positions;
        self.anchors.retain(|id, _| held.contains_key(id));
        self.contested.retain(|id, _| held.contains_key(id));
    }

    /// Counts the positions held of `tick` afresh (the tick's pose came, or
    /// a clock's members pruned what was held).
    pub fn recount(&mut self, tick: u64) {
        self.heard_in.clear();
        self.heard_count = 0;
        let positions = std::mem::take(&mut self.positions);
        for m in positions.values().filter(|m| m.tick == tick) {
            self.count(m);
        }
        self.positions = positions;
    }

    /// Counts a position of the tick under way in its grid cell.
    fn count(&mut self, m: &PositionMsg) -> Counted {
        self.heard_count += 1;
        let grid = self.watch.grid;
        let p = project(&self.domain, Vec2::new(m.point[0], m.point[1]));
        let cell = grid.cell_of([p.x, p.y]);
        let heard = self.heard_in.bump(grid.index(cell));
        Counted { cell, heard }
    }

    /// How many of the tick's positions grid cell `cell` holds.
    pub fn heard_in(&self, cell: CellKey) -> u16 {
        self.heard_in.get(self.watch.grid.index(cell))
    }

    /// The robot lost the world: it forgets its neighbours and its own
    /// position.
    pub fn forget(&mut self) {
        self.positions.clear();
        self.anchors.clear();
        self.contested.clear();
        self.ws.clear();
        self.members = Members::default();
        self.latest = None;
        self.published = None;
    }

    /// The positions for which `fresh(tick)` holds, with their ids.
    pub fn known(&mut self, fresh: impl Fn(u64) -> bool) -> &[(u32, Vec2)] {
        self.known.clear();
        for m in self.positions.values().filter(|m| fresh(m.tick)) {
            self.known.push((m.id, Vec2::new(m.point[0], m.point[1])));
        }
        &self.known
    }

    /// How far the watch must reach from `site` to keep hearing the last
    /// cell's Delaunay neighbours (`keep` times the farthest, by its last
    /// position heard).
    pub fn reach(&self, site: Vec2, keep: f64) -> f64 {
        self.neighbours
            .iter()
            .filter_map(|j| self.positions.get(j))
            .map(|m| (Vec2::new(m.point[0], m.point[1]) - site).norm())
            .fold(0.0, f64::max)
            * keep
    }

    /// The last cell's Delaunay neighbours are `neighbours`; counts how many
    /// of the positions of `tick` came from them.
    pub fn set_neighbours(&mut self, tick: u64, neighbours: Vec<u32>) {
        let from = self
            .positions
            .values()
            .filter(|m| m.tick == tick && neighbours.binary_search(&m.id).is_ok())
            .count();
        self.from_delaunay = u32::try_from(from).unwrap_or(u32::MAX);
        self.neighbours = neighbours;
    }

    /// The last cell's Delaunay neighbours.
    pub fn neighbours(&self) -> &[u32] {
        &self.neighbours
    }

    /// Of the tick's positions, those of Delaunay neighbours.
    pub fn delaunay_heard(&self) -> u32 {
        self.from_delaunay
    }

    /// Position messages of the tick under way heard.
    pub fn heard_count(&self) -> u32 {
        self.heard_count
    }

    /// Neighbour `id`'s latest position.
    pub fn position(&self, id: u32) -> Option<&PositionMsg> {
        self.positions.get(&id)
    }

    /// The ids of the neighbours whose positions are held.
    pub fn ids(&self) -> impl Iterator<Item = u32> + '_ {
        self.positions.keys().copied()
    }

    /// The neighbours heard at `since` or later.
    pub fn heard_since(&self, since: u64) -> impl Iterator<Item = u32> + '_ {
        self.positions
            .values()
            .filter(move |m| m.tick >= since)
            .map(|m| m.id)
    }

    /// Neighbour `id`'s last `w`, with its tick.
    pub fn w(&self, id: u32) -> Option<&(u64, Heard)> {
        self.ws.get(&id)
    }

    /// The members the latest clock named, if one came.
    pub fn members(&self) -> Option<&[u32]> {
        self.members.tick.map(|_| self.members.ids())
    }

    /// The robot made its position `m`; returns whether it is new (one
    /// made while it fetched the density is not made again).
    pub fn make_position(&mut self, m: PositionMsg) -> bool {
        if self.latest == Some(m) {
            return false;
        }
        self.latest = Some(m);
        true
    }

    /// The robot put `m` on the network.
    pub fn put_position(&mut self, m: PositionMsg) {
        self.published = Some(m);
    }

    /// The robot's position as it last made it.
    pub fn latest(&self) -> Option<PositionMsg> {
        self.latest
    }

    /// The robot's position as it last put it.
    pub fn published(&self) -> Option<&PositionMsg> {
        self.published.as_ref()
    }
}

/// The projection of a point onto the arena (a point that is not finite
/// stays as it is, for the cell computation to refuse).
fn project(domain: &Rect, p: Vec2) -> Vec2 {
    if p.x.is_finite() && p.y.is_finite() {
        domain.project(p)
    } else {
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use coverage_wire::NeighbourGrid;

    /// A clock of `tick` naming `ids`, in `cells` (empty: none given).
    fn named(tick: u64, ids: &[u32], cells: &[u32]) -> SharedClock {
        let c = coverage_wire::ClockMsg::new(tick, 0.0, 0, coverage_wire::Phase::Poses, false);
        let c = if cells.is_empty() {
            c.with_members(ids.iter().copied())
        } else {
            c.with_members_in(ids.iter().copied().zip(cells.iter().copied()))
        };
        SharedClock::new(std::sync::Arc::new(coverage_wire::Message::Clock(c))).unwrap()
    }

    fn hood() -> Neighbourhood {
        let grid = NeighbourGrid::for_arena([0.0, 3.0], [0.0, 1.0], 3);
        let domain = Rect::new([0.0, 3.0], [0.0, 1.0]).unwrap();
        Neighbourhood::new(domain, Watch::new(grid, 2.0, 4))
    }

    #[test]
    fn a_position_off_the_arena_or_beyond_the_speed_limit_is_refused() {
        let mut h = hood().with_max_step(0.01);
        let at = |tick, x: f64, y: f64| PositionMsg::new(2, tick, [x, y]);
        let refused = Err(Rejection::ImplausiblePosition);
        assert_eq!(
            h.take_position(&at(5, 1e300, -1e300), Some(5), Some(5), 3),
            refused
        );
        assert_eq!(
            h.take_position(&at(5, 3.01, 0.5), Some(5), Some(5), 3),
            refused
        );
        assert!(h
            .take_position(&at(5, 2.5, 0.5), Some(5), Some(5), 3)
            .is_ok());
        assert_eq!(
            h.take_position(&at(5, 2.4, 0.5), Some(5), None, 3),
            refused,
            "same tick, elsewhere"
        );
        assert_eq!(
            h.take_position(&at(6, 2.48, 0.5), Some(6), None, 3),
            refused,
            "2 cm in a tick"
        );
        assert!(
            h.take_position(&at(7, 2.481, 0.5), Some(7), None, 3)
                .is_ok(),
            "1.9 cm in two"
        );
        assert!(
            h.take_position(&at(12, 1.0, 0.5), Some(12), None, 3)
                .is_ok(),
            "too long ago to judge"
        );
    }

    #[test]
    fn a_position_far_from_the_cell_the_clock_gives_is_refused() {
        // The grid of `hood()`: 3 × 1 cells of 1 m.
        let mut h = hood().with_max_step(0.01);
        h.new_members(named(5, &[2, 4], &[0, 2]), false);
        let at = |id, tick, x: f64| PositionMsg::new(id, tick, [x, 0.5]);
        // Robot 2 is in cell 0: never heard, it cannot be put in cell 2 ...
        assert_eq!(
            h.take_position(&at(2, 5, 2.5), Some(5), Some(5), 3),
            Err(Rejection::ImplausiblePosition)
        );
        // ... but next to it, or in it, it can.
        assert!(h.take_position(&at(4, 5, 1.5), Some(5), Some(5), 3).is_ok());
        assert!(h.take_position(&at(2, 5, 0.5), Some(5), Some(5), 3).is_ok());
        // A clock without cells (a forged one, say) leaves them as they
        // were; one not named in them is not checked.
        h.new_members(named(6, &[2, 7], &[]), false);
        assert_eq!(
            h.take_position(&at(2, 6, 2.5), Some(6), Some(6), 3),
            Err(Rejection::ImplausiblePosition)
        );
        assert!(h.take_position(&at(7, 6, 2.5), Some(6), Some(6), 3).is_ok());
    }

    #[test]
    fn what_was_taken_before_any_clock_far_from_its_cell_goes_with_the_first() {
        let mut h = hood().with_max_step(0.01);
        let at = |id, x: f64| PositionMsg::new(id, 0, [x, 0.5]);
        assert!(h.take_position(&at(2, 2.5), None, None, 3).is_ok());
        assert!(h.take_position(&at(4, 0.5), None, None, 3).is_ok());
        assert!(
            h.new_members(named(0, &[2, 4], &[0, 0]), false),
            "robot 2 went"
        );
        assert!(h.position(2).is_none() && h.position(4).is_some());
    }

    #[test]
    fn a_forged_copy_first_with_nothing_before_it_costs_one_tick() {
        let mut h = hood().with_max_step(0.01);
        let at = |tick, x: f64| PositionMsg::new(2, tick, [x, 0.5]);
        assert!(
            h.take_position(&at(0, 2.0), None, None, 3).is_ok(),
            "forged"
        );
        assert!(
            h.take_position(&at(0, 2.5), None, None, 3).is_err(),
            "genuine"
        );
        assert!(
            h.take_position(&at(2, 2.51), Some(2), Some(2), 3).is_ok(),
            "judged by the copy refused as well"
        );
    }

    #[test]
    fn a_forged_first_copy_of_a_tick_costs_no_more_than_that_tick() {
        let mut h = hood().with_max_step(0.01);
        let at = |tick, x: f64| PositionMsg::new(2, tick, [x, 0.5]);
        assert!(h.take_position(&at(4, 2.5), Some(4), Some(4), 3).is_ok());
        // A forged copy of tick 5 comes first, within reach; the genuine
        // one is refused for this tick ...
        assert!(h.take_position(&at(5, 2.509), Some(5), Some(5), 3).is_ok());
        assert_eq!(
            h.take_position(&at(5, 2.491), Some(5), Some(5), 3),
            Err(Rejection::ImplausiblePosition)
        );
        assert_eq!(h.position(2).map(|m| m.point[0]), Some(2.509));
        // ... and the genuine next one, 1.8 cm from the forged point but
        // within two ticks' reach of tick 4, is taken.
        assert!(h.take_position(&at(6, 2.49), Some(6), Some(6), 3).is_ok());
        assert!(
            h.take_position(&at(7, 2.481), Some(7), Some(7), 3).is_ok(),
            "judged by tick 6 again"
        );
        assert_eq!(
            h.take_position(&at(8, 2.5), Some(8), Some(8), 3),
            Err(Rejection::ImplausiblePosition),
            "1.9 cm in one tick"
        );
    }

    #[test]
    fn a_position_of_the_tick_is_counted_once_in_its_cell() {
        let mut h = hood();
        let m = PositionMsg::new(2, 5, [2.5, 0.5]);
        let c = h.take_position(&m, Some(5), Some(5), 3).unwrap().unwrap();
        assert_eq!((c.cell, c.heard), (CellKey { x: 2, y: 0 }, 1));
        assert_eq!(h.take_position(&m, Some(5), Some(5), 3), Ok(None));
        assert_eq!(h.heard_count(), 1);
        let older = PositionMsg::new(2, 4, [2.4, 0.5]);
        assert_eq!(h.take_position(&older, Some(5), Some(5), 3), Ok(None));
        assert_eq!(h.position(2).map(|m| m.tick), Some(5), "older is kept out");
        h.recount(5);
        assert_eq!(h.heard_in(CellKey { x: 2, y: 0 }), 1);
        h.recount(6);
        assert_eq!(h.heard_count(), 0);
    }

    #[test]
    fn only_members_and_plausible_ticks_are_taken() {
        let mut h = hood();
        assert!(!h.new_members(named(5, &[0, 1], &[]), false));
        let stranger = PositionMsg::new(7, 5, [0.5, 0.5]);
        assert_eq!(
            h.take_position(&stranger, Some(5), Some(5), 3),
            Err(Rejection::NotMember)
        );
        let far = PositionMsg::new(1, 9, [0.5, 0.5]);
        assert_eq!(
            h.take_position(&far, Some(5), Some(5), 3),
            Err(Rejection::FutureTick)
        );
        assert!(h
            .take_w(5, Heard::new(1, Vec2::zeros()), Some(5), 3)
            .is_ok());
        assert!(h.w(1).is_some());
        // A later clock that names nobody prunes what robot 1 sent.
        assert!(h.new_members(named(6, &[], &[]), false));
        assert!(h.w(1).is_none());
    }

    #[test]
    fn a_pose_prunes_what_cannot_count_again() {
        let mut h = hood();
        for (id, tick) in [(0, 1), (1, 5), (2, 9)] {
            h.take_position(&PositionMsg::new(id, tick, [0.5, 0.5]), None, None, 3)
                .unwrap();
        }
        h.prune(5, 3);
        assert_eq!(h.ids().collect::<Vec<_>>(), vec![1]);
        h.forget();
        assert_eq!(h.ids().count(), 0);
        assert!(h.members().is_none());
    }
}
