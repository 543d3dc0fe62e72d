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
#[derive(Debug, Clone, PartialEq)]
pub struct RealtimeClock {
    /// Ticks a late robot's last command is reused before zero.
    pub hold_ticks: u64,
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
            published: BTreeMap::new(),
            arrivals: BTreeMap::new(),
        }
    }
}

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
            Clocking::Realtime(_) => at(k as f64 * dt),
            Clocking::Lockstep(LockstepClock { pace: Some(p), .. }) if *p > 0.0 => {
                at(k as f64 * dt / p).max(now)
            }
            Clocking::Lockstep(_) => now,
        }
    }
}
