//! Plausible or dropped: every tick that arrives is checked against the
//! robot's own before it changes anything.
//!
//! Over a network without credentials anybody can put on any key. A
//! message is only as good as its fields, and one field, a tick, once let a
//! single forged packet wedge a swarm: a position or pose of tick
//! `u64::MAX` made every later genuine one look old. So a tick is taken
//! only within a window around the robot's own (the tick of its pose):
//!
//! | message | taken when its tick is | else |
//! | --- | --- | --- |
//! | a neighbour's position or `w` | within [`super::Tuning::stale_ticks`] behind to [`AHEAD_TICKS`] ahead | dropped, counted |
//! | a pose | ahead by at most a pose jump ([`super::Tuning::pose_jump`] of time, in ticks) | dropped, counted (not ahead: a duplicate, dropped) |
//! | a clock's counts | the robot's own up to [`AHEAD_TICKS`] ahead | ignored |
//! | a `Finished` clock | the run's last, with the robot's own within a pose jump of it | held until the world's liveliness token goes |
//!
//! A robot without a pose (starting, or after losing the world) has no
//! tick to judge by and takes any; positions taken then that turn out to
//! lie ahead of its first pose are pruned with it. Only messages taken
//! keep the world's watchdog quiet, so a robot wedged by what it took
//! anyway gives that world up within [`super::Tuning::world_timeout`] and starts
//! afresh.
//!
//! The windows are a robot's tuning: `stale` below is
//! [`super::Tuning::stale_ticks`].

use std::sync::Arc;
use std::time::Duration;

use coverage_wire::{ClockMsg, Message};

use crate::io::Rejection;

/// A neighbour's message may be this many ticks ahead of the robot's own:
/// it got its pose of the next tick first.
pub const AHEAD_TICKS: u64 = 2;

/// The most neighbours' positions (and `w`s) a robot keeps: it hears a
/// few dozen; a flood of forged ids is refused past this, and what was
/// taken goes stale within [`super::Tuning::stale_ticks`].
pub const MAX_HEARD: usize = 1024;

/// A pose jump of `jump` ([`super::Tuning::pose_jump`]) in ticks of `dt` (at
/// least one).
pub fn pose_jump_ticks(jump: Duration, dt: f64) -> u64 {
    let ticks = (jump.as_secs_f64() / dt).ceil();
    if ticks.is_finite() && ticks >= 1.0 {
        // The float-to-int cast saturates.
        ticks as u64
    } else {
        1
    }
}

/// Whether a neighbour's message of tick `sent` may be taken by a robot at
/// tick `own` (`None`: no pose yet).
pub fn neighbour_tick(own: Option<u64>, sent: u64, stale: u64) -> Result<(), Rejection> {
    let Some(own) = own else {
        return Ok(());
    };
    if sent > own.saturating_add(AHEAD_TICKS) {
        Err(Rejection::FutureTick)
    } else if sent.saturating_add(stale) < own {
        Err(Rejection::StaleTick)
    } else {
        Ok(())
    }
}

/// A clock message as the robot got it: shared, so that in-process robots
/// hold one copy of a tick's members and cells between them, not one each.
#[derive(Debug, Clone)]
pub struct SharedClock(Arc<Message>);

impl SharedClock {
    /// `m`, if it is a clock.
    pub fn new(m: Arc<Message>) -> Option<Self> {
        matches!(*m, Message::Clock(_)).then_some(Self(m))
    }

    /// The clock.
    pub fn get(&self) -> Option<&ClockMsg> {
        match &*self.0 {
            Message::Clock(c) => Some(c),
            _ => None,
        }
    }
}

/// The members the world's latest clock named, and its tick.
#[derive(Debug, Clone, Default)]
pub struct Members {
    /// The clock's tick (`None`: no clock yet).
    pub tick: Option<u64>,
    /// The clock that named them (strictly ascending, as the decoder
    /// checks).
    pub named: Option<SharedClock>,
    /// The latest clock that gave the members' grid cells (a clock without
    /// them, a forged one say, leaves them as they were).
    pub cells: Option<SharedClock>,
}

impl Members {
    /// Whether a neighbour's message from `id` of tick `sent` may be taken:
    /// of the clock's tick or older, only from a member; newer than the
    /// clock (a new member's first position may come before its clock),
    /// taken for now and pruned by the next clock if it does not name it
    /// ([`Members::keeps`]). Before any clock, anything.
    pub fn admits(&self, id: u32, sent: u64) -> Result<(), Rejection> {
        match self.tick {
            Some(named) if sent <= named && !self.is_member(id) => Err(Rejection::NotMember),
            _ => Ok(()),
        }
    }

    /// Whether what was taken from `id` at tick `sent` may stay under this
    /// clock (see [`Members::admits`]).
    pub fn keeps(&self, id: u32, sent: u64) -> bool {
        self.admits(id, sent).is_ok()
    }

    /// The members named, ascending (empty before any clock).
    pub fn ids(&self) -> &[u32] {
        self.named
            .as_ref()
            .and_then(SharedClock::get)
            .map_or(&[], |c| c.members.as_slice())
    }

    /// Whether `id` is named.
    pub fn is_member(&self, id: u32) -> bool {
        self.ids().binary_search(&id).is_ok()
    }

    /// The grid cell a clock last put `id` in, and that clock's tick.
    pub fn cell(&self, id: u32) -> Option<(u32, u64)> {
        let c = self.cells.as_ref()?.get()?;
        Some((c.member_cell(id)?, c.tick))
    }
}

/// What a pose of tick `sent` is to a robot at tick `own`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PoseTick {
    /// The next pose to take.
    Next,
    /// Not ahead of the robot's own: a duplicate or one overtaken (the
    /// world is alive; nothing to do).
    Old,
    /// Too far behind or ahead to be this world's.
    Implausible(Rejection),
}

/// Judges a pose's tick; `max_jump` from [`pose_jump_ticks`].
pub fn pose_tick(own: Option<u64>, sent: u64, max_jump: u64, stale: u64) -> PoseTick {
    let Some(own) = own else {
        return PoseTick::Next;
    };
    if sent > own.saturating_add(max_jump) {
        PoseTick::Implausible(Rejection::FutureTick)
    } else if sent > own {
        PoseTick::Next
    } else if sent.saturating_add(stale) >= own {
        PoseTick::Old
    } else {
        PoseTick::Implausible(Rejection::StaleTick)
    }
}

/// Whether a clock of tick `sent` is this world's, seen from tick `own`.
pub fn clock_tick(own: Option<u64>, sent: u64, max_jump: u64, stale: u64) -> bool {
    own.is_none_or(|own| sent.saturating_add(stale) >= own && sent <= own.saturating_add(max_jump))
}

/// Whether a `Finished` clock of tick `sent` ends the run now: it names the
/// run's last tick and the robot is near it.
pub fn finish_now(own: Option<u64>, sent: u64, steps: u64, max_jump: u64) -> bool {
    sent == steps && own.is_some_and(|own| own <= steps && steps - own <= max_jump)
}

#[cfg(test)]
mod tests {
    use super::super::Tuning;
    use super::*;

    const STALE: u64 = 3;

    fn neighbour_tick3(own: Option<u64>, sent: u64) -> Result<(), Rejection> {
        neighbour_tick(own, sent, STALE)
    }

    #[test]
    fn neighbours_are_taken_only_near_the_robots_tick() {
        assert_eq!(neighbour_tick3(None, u64::MAX), Ok(()));
        assert_eq!(neighbour_tick3(Some(10), 10), Ok(()));
        assert_eq!(neighbour_tick3(Some(10), 12), Ok(()));
        assert_eq!(neighbour_tick3(Some(10), 7), Ok(()));
        assert_eq!(neighbour_tick3(Some(10), 13), Err(Rejection::FutureTick));
        assert_eq!(
            neighbour_tick3(Some(10), u64::MAX),
            Err(Rejection::FutureTick)
        );
        assert_eq!(
            neighbour_tick3(Some(10), u64::MAX - 3),
            Err(Rejection::FutureTick)
        );
        assert_eq!(neighbour_tick3(Some(10), 6), Err(Rejection::StaleTick));
        assert_eq!(neighbour_tick3(Some(u64::MAX), u64::MAX), Ok(()));
        assert_eq!(neighbour_tick3(Some(0), 0), Ok(()));
    }

    #[test]
    fn a_pose_moves_the_clock_forward_by_a_bounded_jump() {
        let jump = pose_jump_ticks(Tuning::default().pose_jump(), 0.033);
        assert_eq!(jump, 61);
        assert_eq!(pose_tick(None, u64::MAX, jump, STALE), PoseTick::Next);
        assert_eq!(pose_tick(Some(5), 6, jump, STALE), PoseTick::Next);
        assert_eq!(pose_tick(Some(5), 5 + jump, jump, STALE), PoseTick::Next);
        assert_eq!(
            pose_tick(Some(5), 6 + jump, jump, STALE),
            PoseTick::Implausible(Rejection::FutureTick)
        );
        assert_eq!(
            pose_tick(Some(5), u64::MAX, jump, STALE),
            PoseTick::Implausible(Rejection::FutureTick)
        );
        assert_eq!(pose_tick(Some(5), 5, jump, STALE), PoseTick::Old);
        assert_eq!(pose_tick(Some(5), 2, jump, STALE), PoseTick::Old);
        assert_eq!(
            pose_tick(Some(50), 0, jump, STALE),
            PoseTick::Implausible(Rejection::StaleTick)
        );
        assert_eq!(
            pose_tick(Some(u64::MAX), u64::MAX, jump, STALE),
            PoseTick::Old,
            "no overflow at the top"
        );
    }

    #[test]
    fn a_pose_jump_is_at_least_a_tick_whatever_dt() {
        let jump = Tuning::default().pose_jump();
        assert_eq!(pose_jump_ticks(jump, f64::INFINITY), 1);
        assert_eq!(pose_jump_ticks(jump, 100.0), 1);
        assert_eq!(pose_jump_ticks(jump, 1e-300), u64::MAX);
        assert_eq!(pose_jump_ticks(jump, 0.0), 1);
        assert_eq!(pose_jump_ticks(jump, f64::NAN), 1);
    }

    #[test]
    fn only_the_runs_last_tick_near_the_robots_ends_it() {
        let jump = 61;
        assert!(finish_now(Some(1817), 1818, 1818, jump));
        assert!(finish_now(Some(1818 - 61), 1818, 1818, jump));
        assert!(!finish_now(Some(1818 - 62), 1818, 1818, jump));
        assert!(!finish_now(Some(10), 1818, 1818, jump), "forged early");
        assert!(!finish_now(Some(1817), 1817, 1818, jump), "not the last");
        assert!(!finish_now(Some(1817), u64::MAX, 1818, jump));
        assert!(
            !finish_now(None, 1818, 1818, jump),
            "no pose: no tick to judge"
        );
        assert!(!finish_now(Some(u64::MAX), 1818, 1818, jump));
    }

    #[test]
    fn a_clock_is_this_worlds_only_near_the_robots_tick() {
        assert!(clock_tick(None, u64::MAX, 61, STALE));
        assert!(clock_tick(Some(10), 11, 61, STALE));
        assert!(clock_tick(Some(10), 7, 61, STALE));
        assert!(!clock_tick(Some(10), 6, 61, STALE));
        assert!(!clock_tick(Some(10), u64::MAX, 61, STALE));
    }
}
