//! How the world keeps time: the configuration ([`Clocking`]) and the
//! questions the world asks of its clock ("is the tick over?", "when does
//! the next one begin?", "how are late commands applied?"), which the two
//! policies answer, each owning its state: [`super::lockstep`] and
//! [`super::realtime`]. The rest of the world never asks which one runs.

use std::time::Duration;

use coverage_wire::{ClockMsg, Phase};

use super::lockstep::LockstepPolicy;
use super::realtime::RealtimePolicy;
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
}

impl RealtimeClock {
    /// Real time, reusing a late command for `hold_ticks` ticks.
    pub fn new(hold_ticks: u64) -> Self {
        Self {
            hold_ticks,
            first_tick_wait: FIRST_TICK_WAIT,
            start_ticks: START_TICKS,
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
}

/// How long a real-time world's start tick waits, at most, for every
/// member's command. Under a robot's silence timeout (one second), so that
/// no robot gives the world up for lost meanwhile, and about ten times the
/// slowest first command measured at N = 75 on two cores (54 ms after the
/// clock, in eight traced runs; docs/bench-log.md, "The real-time start").
pub const FIRST_TICK_WAIT: Duration = Duration::from_millis(500);

/// How many ticks of a real-time run wait for every member's command
/// before the fixed rate: ticks 0, 1 and 2. With tick 0 alone waiting,
/// ticks 1 and 2 were late in every run at N = 75 and N = 100 on two cores
/// (the robots' first key declarations and narrowed watches, and their
/// first positions through the router; docs/bench-log.md, "The real-time
/// start").
pub const START_TICKS: u64 = 3;

/// How the world keeps time.
#[derive(Debug, Clone, PartialEq)]
pub enum Clocking {
    /// See [`LockstepClock`].
    Lockstep(LockstepClock),
    /// See [`RealtimeClock`].
    Realtime(RealtimeClock),
}

/// How a tick that began ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Ends {
    /// When every member has answered, or at this deadline.
    Answered(Time),
    /// At this time the next tick begins, whatever came.
    At(Time),
}

/// What follows once every member answered the tick (or its time is up).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Answered {
    /// The tick's commands are applied now; the next tick begins at
    /// [`WorldClock::next_at`].
    Step,
    /// The next tick begins at this time, and applies them then.
    NextAt(Time),
}

/// How the commands of a tick are applied.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct StepRule {
    /// A late robot's last command is reused for this many ticks.
    pub hold_ticks: u64,
    /// Whether a member without the tick's command is said.
    pub say_missing: bool,
}

/// The questions the world asks of its clock.
pub(crate) trait WorldClock: std::fmt::Debug + Send + Sync {
    /// The clock's name, as `metrics.json`'s `mode` says it: `lockstep` or
    /// `realtime`.
    fn name(&self) -> &'static str;

    /// The clock message of tick `k` at run time `t` in `phase`, naming
    /// density `version`; with the tick's occupancy counts (`counts`) where
    /// this clock carries them.
    fn message(
        &self,
        k: u64,
        t: f64,
        version: u32,
        phase: Phase,
        counts: &dyn Fn() -> Vec<u16>,
    ) -> ClockMsg;

    /// Tick 0 begins at `now`.
    fn start(&mut self, now: Time);

    /// Whether the commands of tick `k - 1` are applied as tick `k` begins.
    fn steps_as_next_begins(&self) -> bool;

    /// Tick `k`'s poses went out at `now`: how the tick ends.
    fn begun(&mut self, k: u64, now: Time) -> Ends;

    /// A member's command for tick `tick` arrived at `now`.
    fn command(&mut self, tick: u64, now: Time);

    /// Every member answered tick `k`, or its time is up, at `now`.
    fn answered(&mut self, k: u64, now: Time) -> Answered;

    /// When tick `k` begins, its tick before stepped at `now`.
    fn next_at(&self, k: u64, now: Time) -> Time;

    /// How the commands of a tick are applied.
    fn step_rule(&self) -> StepRule;

    /// The latency of tick `tick`, stepped at `now`, whose poses went out
    /// at `sent`, with `late` members without its command.
    fn latency(&mut self, tick: u64, now: Time, sent: Time, late: usize) -> Option<Duration>;

    /// Whether a member lost while the world awaits the tick's answers
    /// means the tick's counts go out again (its neighbours may be waiting
    /// for its position).
    fn recounts_on_loss(&self) -> bool;
}

/// The clock `clocking` asks for, for a run of step `dt` (s).
pub(crate) fn clock_for(clocking: &Clocking, dt: f64) -> Box<dyn WorldClock> {
    match clocking {
        Clocking::Lockstep(c) => Box::new(LockstepPolicy::new(c.clone(), dt)),
        Clocking::Realtime(c) => Box::new(RealtimePolicy::new(c.clone(), dt)),
    }
}

/// `secs` seconds after `from` (saturating).
pub(crate) fn after(from: Time, secs: f64) -> Time {
    from + Duration::try_from_secs_f64(secs).unwrap_or(Duration::MAX)
}
