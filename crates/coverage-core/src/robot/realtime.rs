//! Real time: the robot computes at a deadline after its pose, or as soon
//! as everyone it heard on the ticks before has sent what its schedule puts
//! on this one, with positions up to a few ticks old; with a position every
//! K ticks, each robot publishes on the ticks its id puts it on.

use std::time::Duration;

use coverage_geometry::Vec2;
use coverage_wire::{ClockMsg, PositionMsg};

use super::neighbourhood::{Counted, Neighbourhood};
use super::pace::{Go, Look, Pace, PaceConfig, Short};
use crate::time::Time;

/// The last tick up to `k` on which robot `id`, publishing every `every`
/// ticks in real time, is due to publish: the ticks `t` with `(t + id)`
/// a multiple of `every` (`every` 0 counts as 1).
pub fn last_due(id: u32, k: u64, every: u64) -> u64 {
    let every = every.max(1);
    let phase = (k % every + u64::from(id) % every) % every;
    k.saturating_sub(phase)
}

/// The real-time policy and what only it keeps.
#[derive(Debug, Clone)]
pub(crate) struct Realtime {
    /// How long after its pose the robot waits for its neighbours.
    wait: Duration,
    /// Its position every this many ticks.
    every: u64,
    stale: u64,
    grow_after: u32,
    first_cell_patience: Duration,
    /// A planted bug: a neighbour's position never goes stale.
    never_forget: bool,
    /// Consecutive ticks whose cell came out uncertified.
    short_ticks: u32,
    /// The robots heard for the ticks before the current one (by the time
    /// the current pose came), waited for before the deadline.
    heard_last: Vec<u32>,
    /// The first tick computed in real time (since the world was last
    /// lost).
    first_tick: Option<u64>,
    /// Until when that tick waits for a certified cell, while it does.
    first_cell_until: Option<Time>,
}

impl Realtime {
    pub fn new(c: PaceConfig) -> Self {
        Self {
            wait: c.wait,
            every: c.every,
            stale: c.tuning.stale_ticks,
            grow_after: c.tuning.grow_after,
            first_cell_patience: c.tuning.first_cell_patience,
            never_forget: c.never_forget,
            short_ticks: 0,
            heard_last: Vec::new(),
            first_tick: None,
            first_cell_until: None,
        }
    }

    /// Whether everyone heard on the ticks before has sent what its
    /// schedule puts on tick `k` or before (every tick's position, with a
    /// position every tick).
    fn heard_all_again(&self, k: u64, hood: &Neighbourhood) -> bool {
        !self.heard_last.is_empty()
            && self.heard_last.iter().all(|&j| {
                hood.position(j)
                    .is_some_and(|m| m.tick >= last_due(j, k, self.every))
            })
    }

    /// Whether tick `k` is the first one, still waiting at `now` for the
    /// positions that certify its cell (each new position may bring it).
    fn awaits_first_cell(&self, k: u64, now: Time) -> bool {
        self.first_tick == Some(k) && self.first_cell_until.is_some_and(|u| now < u)
    }

    /// Until when tick `k` may wait for a certified cell: only the first
    /// tick computed in real time does, up to the patience after its pose
    /// `arrived`.
    fn first_cell_wait(&mut self, k: u64, arrived: Option<Time>) -> Option<Time> {
        if *self.first_tick.get_or_insert(k) != k {
            return None;
        }
        let patience = self.first_cell_patience;
        self.first_cell_until
            .or_else(|| arrived.map(|at| at + patience))
    }
}

impl Pace for Realtime {
    fn name(&self) -> &'static str {
        "realtime"
    }

    fn fits(&self, c: &ClockMsg) -> bool {
        !c.lockstep
    }

    /// Up to the tuning's stale ticks old.
    fn fresh(&self, sent: u64, tick: u64) -> bool {
        self.never_forget || sent.saturating_add(self.stale) >= tick
    }

    /// Up to its first tick computed in real time (its neighbours' first
    /// cells wait for everyone's, and a robot that joins is heard at once),
    /// then on the ticks of its [`last_due`] schedule and no others. Its
    /// neighbours wait for its positions of those ticks only, so that an
    /// extra one would reach some of them in time and others not, and their
    /// cells would be built around different positions of it.
    fn publishes(&self, id: u32, k: u64) -> bool {
        let starting = self.first_tick.is_none_or(|first| k <= first);
        starting || last_due(id, k, self.every) == k
    }

    /// With a position every K > 1 ticks, the robot's own cell is built
    /// around the position it last put on the network, which is the one its
    /// neighbours build their cells with, so that the cells still tile the
    /// arena; it is at most K - 1 ticks old (where it stands, should that
    /// position be stale).
    fn agreed_site(&self, published: Option<&PositionMsg>, tick: u64) -> Option<Vec2> {
        published
            .filter(|m| self.every > 1 && m.tick.saturating_add(self.stale) >= tick)
            .map(|m| Vec2::new(m.point[0], m.point[1]))
    }

    /// A real robot must not act on a stale pose: the watchdog runs from
    /// the pose on.
    fn holds_watchdog(&self, _: bool) -> bool {
        false
    }

    fn complete(&self) -> bool {
        true
    }

    /// The world steps at its own pace: a later pose means it moved on.
    fn waits_for_command(&self, _: u64) -> bool {
        false
    }

    /// With no neighbour left, its next tick is a first one.
    fn world_lost(&mut self) {
        self.first_tick = None;
        self.first_cell_until = None;
    }

    /// A pose taken before the first clock waited as lockstep does, for
    /// counts that no real-time clock brings: from now on it waits as real
    /// time does, from the pose's arrival.
    fn took_over(&mut self, arrived: Option<Time>) -> Option<Time> {
        arrived.map(|at| at + self.wait)
    }

    fn clock(&mut self, _: &ClockMsg, _: bool) -> (bool, Option<crate::io::Rejection>) {
        (false, None)
    }

    fn heard(&mut self, _: Counted, _: &Neighbourhood) {}

    fn recount(&mut self) {}

    /// Waits for everyone heard for the ticks before (as many as a position
    /// may be apart), even after this robot computed them: a neighbour back
    /// from an outage, whose first positions come late, is waited for from
    /// then on. Everyone may have sent already: on a tick none of them is
    /// due, or ahead of the pose.
    fn begin(&mut self, k: u64, look: &Look<'_>) -> Go {
        let previous = k.saturating_sub(self.every);
        self.heard_last.clear();
        self.heard_last.extend(look.hood.heard_since(previous));
        if self.heard_all_again(k, look.hood) {
            Go::COMPUTE
        } else {
            Go::WaitUntil(look.now + self.wait)
        }
    }

    fn position(&mut self, k: u64, look: &Look<'_>) -> Go {
        if self.heard_all_again(k, look.hood) || self.awaits_first_cell(k, look.now) {
            Go::COMPUTE
        } else {
            Go::Stay
        }
    }

    fn fetched_position(&mut self, _: u64, _: &Look<'_>) -> Go {
        Go::Stay
    }

    fn counts(&mut self, _: u64, _: &Look<'_>) -> Go {
        Go::Stay
    }

    /// The deadline.
    fn due(&mut self, _: u64, _: &Look<'_>) -> Go {
        Go::COMPUTE
    }

    fn fetched(&mut self, _: u64, _: &Look<'_>) -> Go {
        Go::Stay
    }

    /// The watch widens only once cells have come out short for a few ticks
    /// in a row ([`super::Tuning::grow_after`]), from the next tick on,
    /// since a cell here is short mostly of positions still in flight; a
    /// watch short of the safety barriers' reach grows at once. The first
    /// tick waits on for a certified cell, up to the patience after its
    /// pose, and grows the watch then if it is still short.
    fn short(
        &mut self,
        k: u64,
        radius: f64,
        asks: f64,
        floor: f64,
        _: Vec2,
        look: &Look<'_>,
    ) -> Short {
        if let (Some(until), true) = (self.first_cell_wait(k, look.arrived), radius >= floor) {
            if look.now < until {
                self.first_cell_until = Some(until);
                return Short::WaitUntil(until);
            }
            // It waited long enough for what was in flight: the cell is
            // short of robots beyond the watch, so the watch grows now,
            // while the world waits, rather than after grow_after ticks at
            // the rate.
            self.first_cell_until = None;
            return Short::Accept(asks);
        }
        if radius >= floor {
            self.short_ticks += 1;
            if self.short_ticks < self.grow_after {
                return Short::Accept(radius);
            }
        }
        // From the next tick on: this tick's cell is only as good as what
        // the robot heard within the old radius.
        Short::Accept(asks)
    }

    fn certified(&mut self, k: u64) {
        self.short_ticks = 0;
        self.first_tick.get_or_insert(k);
        self.first_cell_until = None;
    }

    fn exchange(&mut self, now: Time) -> Time {
        now + self.wait / 2
    }

    fn exchange_ends_when_heard(&self) -> bool {
        false
    }

    fn exchange_due(&self, _: Time, _: bool) -> Option<Time> {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_robot_is_due_every_k_ticks_on_a_phase_its_id_sets() {
        assert_eq!(last_due(0, 10, 1), 10);
        assert_eq!(last_due(0, 10, 2), 10);
        assert_eq!(last_due(1, 10, 2), 9);
        assert_eq!(last_due(1, 11, 2), 11);
        assert_eq!(last_due(2, 10, 3), 10);
        assert_eq!(last_due(1, 0, 3), 0, "saturates at the first tick");
        assert_eq!(last_due(5, 7, 0), 7, "0 counts as 1");
    }
}

#[cfg(test)]
mod policy_tests {
    use coverage_geometry::Rect;
    use coverage_wire::NeighbourGrid;

    use super::*;
    use crate::robot::watch::Watch;
    use crate::robot::Tuning;

    fn policy(every: u64) -> Realtime {
        Realtime::new(PaceConfig {
            tuning: Tuning::default(),
            wait: Duration::from_millis(10),
            every,
            never_forget: false,
        })
    }

    fn hood() -> Neighbourhood {
        let grid = NeighbourGrid::for_arena([0.0, 3.0], [0.0, 1.0], 3);
        let arena = Rect::new([0.0, 3.0], [0.0, 1.0]).unwrap();
        Neighbourhood::new(arena, Watch::new(grid, 2.0, 4))
    }

    fn at(ms: u64) -> Time {
        Time::ZERO + Duration::from_millis(ms)
    }

    fn look(ms: u64, hood: &Neighbourhood) -> Look<'_> {
        Look {
            now: at(ms),
            hood,
            arrived: Some(at(0)),
            fetching: false,
            timer_set: false,
        }
    }

    #[test]
    fn it_waits_for_everyone_heard_before_or_its_deadline() {
        let mut r = policy(1);
        let mut h = hood();
        assert_eq!(
            r.begin(0, &look(0, &h)),
            Go::WaitUntil(at(10)),
            "nobody heard yet"
        );
        assert_eq!(r.due(0, &look(10, &h)), Go::COMPUTE);
        h.take_position(&PositionMsg::new(0, 0, [0.5, 0.5]), Some(0), Some(0), 3)
            .unwrap();
        assert_eq!(r.begin(1, &look(33, &h)), Go::WaitUntil(at(43)));
        assert_eq!(r.position(1, &look(34, &h)), Go::Stay);
        h.take_position(&PositionMsg::new(0, 1, [0.5, 0.5]), Some(1), Some(1), 3)
            .unwrap();
        assert_eq!(
            r.position(1, &look(35, &h)),
            Go::COMPUTE,
            "robot 0 sent again"
        );
    }

    #[test]
    fn the_first_tick_waits_for_a_certified_cell_then_the_watch_grows_late() {
        let t = Tuning::default();
        let mut r = policy(1);
        let h = hood();
        let site = Vec2::new(1.5, 0.5);
        let patience = at(0) + t.first_cell_patience;
        assert_eq!(
            r.short(0, 1.0, 2.0, 0.0, site, &look(5, &h)),
            Short::WaitUntil(patience)
        );
        assert_eq!(
            r.position(0, &look(6, &h)),
            Go::COMPUTE,
            "each position may certify it"
        );
        let late = t.first_cell_patience.as_millis() as u64;
        assert_eq!(
            r.short(0, 1.0, 2.0, 0.0, site, &look(late, &h)),
            Short::Accept(2.0)
        );
        // After the first tick, only a spell of short cells grows the watch.
        for k in 1..u64::from(t.grow_after) {
            assert_eq!(
                r.short(k, 1.0, 2.0, 0.0, site, &look(0, &h)),
                Short::Accept(1.0)
            );
        }
        let k = u64::from(t.grow_after);
        assert_eq!(
            r.short(k, 1.0, 2.0, 0.0, site, &look(0, &h)),
            Short::Accept(2.0)
        );
        r.certified(k + 1);
        assert_eq!(
            r.short(k + 2, 1.0, 2.0, 0.0, site, &look(0, &h)),
            Short::Accept(1.0)
        );
    }

    #[test]
    fn after_its_first_tick_a_robot_publishes_on_its_due_ticks_only() {
        let mut r = policy(2);
        assert!(
            r.publishes(1, 0) && r.publishes(1, 1),
            "starting: every tick"
        );
        r.certified(1);
        assert!(!r.publishes(1, 2));
        assert!(r.publishes(1, 3));
        let mine = PositionMsg::new(1, 3, [1.0, 0.5]);
        assert_eq!(r.agreed_site(Some(&mine), 4), Some(Vec2::new(1.0, 0.5)));
        assert_eq!(
            r.agreed_site(Some(&mine), 7),
            None,
            "stale: where it stands"
        );
        r.world_lost();
        assert!(r.publishes(1, 8), "a first tick again");
    }
}
