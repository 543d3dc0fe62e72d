//! Lockstep and real time: the two ways the world keeps time.

use std::collections::BTreeMap;
use std::time::Duration;

use crate::time::Time;

/// Tick `k + 1` starts once every member answered tick `k` (or
/// `tick_timeout` passed): deterministic.
#[derive(Debug, Clone, PartialEq)]
pub struct LockstepClock {
    /// How long to wait for a robot's answer before treating it as stopped
    /// for the tick.
    pub tick_timeout: Duration,
    /// Run no faster than this many times real time (`None`: as fast as
    /// the robots answer). Results do not depend on it.
    pub pace: Option<f64>,
}

/// A fixed-rate clock at `dt`; late commands are reused for
/// `hold_ticks` ticks, then zero.
///
/// The clock starts after the swarm's start: each of the first
/// `start_ticks` ticks waits until every member has sent its command for
/// it (at most `first_tick_wait`, and never less than `dt`), and the fixed
/// rate counts from the last start tick's last answer. A robot's first
/// ticks are its slowest by far (its first neighbours, routes, key
/// declarations and subscriptions settle, all robots at once), and a fixed
/// rate from the poses' first moment on would count that start-up against
/// the run.
#[derive(Debug, Clone, PartialEq)]
pub struct RealtimeClock {
    /// Ticks a late robot's last command is reused before zero.
    pub hold_ticks: u64,
    /// How long each start tick may wait for every member's command
    /// ([`FIRST_TICK_WAIT`] unless set; zero: not at all, tick 1 begins
    /// `dt` after tick 0 whatever came).
    pub first_tick_wait: Duration,
    /// How many ticks, from tick 0, wait for every member's command
    /// ([`START_TICKS`] unless set; zero: none).
    pub start_ticks: u64,
    /// The tick the fixed rate counts from, and when it began (`None`:
    /// tick 0, when the run started).
    pub(crate) origin: Option<(u64, Time)>,
    /// When each tick's poses went out.
    pub(crate) published: BTreeMap<u64, Time>,
    /// When each tick's last command arrived.
    pub(crate) arrivals: BTreeMap<u64, Time>,
}

impl RealtimeClock {
    /// Real time, reusing a late command for `hold_ticks` ticks.
    pub fn new(hold_ticks: u64) -> Self {
        Self {
            hold_ticks,
            first_tick_wait: FIRST_TICK_WAIT,
            start_ticks: START_TICKS,
            origin: None,
            published: BTreeMap::new(),
            arrivals: BTreeMap::new(),
        }
    }

    /// The same, with each start tick waiting at most `wait` for every
    /// member's command (zero: not at all).
    pub fn with_first_tick_wait(mut self, wait: Duration) -> Self {
        self.first_tick_wait = wait;
        self
    }

    /// The same, with `n` start ticks (zero: the fixed rate from tick 0).
    pub fn with_start_ticks(mut self, n: u64) -> Self {
        self.start_ticks = n;
        self
    }

    /// Whether tick `k` waits for every member's command.
    pub(crate) fn waits_at(&self, k: u64) -> bool {
        k < self.start_ticks && self.first_tick_wait > Duration::ZERO
    }
}

/// How long a real-time world's start tick waits, at most, for every
/// member's command. Under a robot's silence timeout (one second), so that
/// no robot gives the world up for lost meanwhile, and about ten times the
/// slowest first command measured at N = 75 on two cores (54 ms after the
/// clock, in eight traced runs; BENCHMARKS.md, 2026-12-22).
pub const FIRST_TICK_WAIT: Duration = Duration::from_millis(500);

/// How many ticks of a real-time run wait for every member's command
/// before the fixed rate: ticks 0, 1 and 2. With tick 0 alone waiting,
/// ticks 1 and 2 were late in every run at N = 75 and N = 100 on two cores
/// (the robots' first key declarations and narrowed watches, and their
/// first positions through the router; BENCHMARKS.md, 2026-12-22).
pub const START_TICKS: u64 = 3;

/// How the world keeps time.
#[derive(Debug, Clone, PartialEq)]
pub enum Clocking {
    /// See [`LockstepClock`].
    Lockstep(LockstepClock),
    /// See [`RealtimeClock`].
    Realtime(RealtimeClock),
}

impl Clocking {
    /// When tick `k` begins, for a run whose tick 0 began at `started`, with
    /// step `dt` (s); `now` if the tick may begin at once.
    pub fn begin_of(&self, k: u64, started: Time, dt: f64, now: Time) -> Time {
        let at = |secs: f64| started + Duration::try_from_secs_f64(secs).unwrap_or(Duration::MAX);
        match self {
            Clocking::Realtime(RealtimeClock {
                origin: Some((k0, t0)),
                ..
            }) => {
                *t0 + Duration::try_from_secs_f64(k.saturating_sub(*k0) as f64 * dt)
                    .unwrap_or(Duration::MAX)
            }
            Clocking::Realtime(_) => at(k as f64 * dt),
            Clocking::Lockstep(LockstepClock { pace: Some(p), .. }) if *p > 0.0 => {
                at(k as f64 * dt / p).max(now)
            }
            Clocking::Lockstep(_) => now,
        }
    }
}
