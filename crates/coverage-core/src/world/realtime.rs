//! The world in real time: a fixed-rate clock at `dt` after the start
//! ticks (each of which waits for every member's command, at most the
//! first-tick wait), the commands of a tick applied as the next begins,
//! a late robot's last command reused for the hold ticks, then zero.

use std::collections::BTreeMap;
use std::time::Duration;

use coverage_wire::{ClockMsg, Phase};

use super::clocking::{after, Answered, Ends, RealtimeClock, StepRule, WorldClock};
use crate::time::Time;

/// The real-time clock and what only it keeps.
#[derive(Debug, Clone)]
pub(crate) struct RealtimePolicy {
    config: RealtimeClock,
    dt: f64,
    /// When tick 0 began.
    started: Time,
    /// The tick the fixed rate counts from, and when it began (`None`:
    /// tick 0, when the run started).
    origin: Option<(u64, Time)>,
    /// When each tick's poses went out.
    published: BTreeMap<u64, Time>,
    /// When each tick's last command arrived.
    arrivals: BTreeMap<u64, Time>,
}

impl RealtimePolicy {
    pub fn new(config: RealtimeClock, dt: f64) -> Self {
        Self {
            config,
            dt,
            started: Time::ZERO,
            origin: None,
            published: BTreeMap::new(),
            arrivals: BTreeMap::new(),
        }
    }

    /// Whether tick `k` waits for every member's command.
    fn waits_at(&self, k: u64) -> bool {
        k < self.config.start_ticks && self.config.first_tick_wait > Duration::ZERO
    }

    /// When tick `k` begins at the fixed rate.
    fn begin_of(&self, k: u64) -> Time {
        match self.origin {
            Some((k0, t0)) => after(t0, k.saturating_sub(k0) as f64 * self.dt),
            None => after(self.started, k as f64 * self.dt),
        }
    }
}

impl WorldClock for RealtimePolicy {
    fn name(&self) -> &'static str {
        "realtime"
    }

    fn message(
        &self,
        k: u64,
        t: f64,
        version: u32,
        phase: Phase,
        _: &dyn Fn() -> Vec<u16>,
    ) -> ClockMsg {
        ClockMsg::new(k, t, version, phase, false).with_occupancy(Vec::new())
    }

    fn start(&mut self, now: Time) {
        self.started = now;
    }

    fn steps_as_next_begins(&self) -> bool {
        true
    }

    /// A start tick waits for every member's command; after them, the next
    /// tick begins at the fixed rate.
    fn begun(&mut self, k: u64, now: Time) -> Ends {
        self.published.insert(k, now);
        if self.waits_at(k) {
            Ends::Answered(now + self.config.first_tick_wait)
        } else {
            Ends::At(self.begin_of(k + 1))
        }
    }

    /// Kept only for a tick not stepped yet (its poses' time is still
    /// held): a late command for a tick already stepped adds nothing.
    fn command(&mut self, tick: u64, now: Time) {
        if self.published.contains_key(&tick) {
            self.arrivals.insert(tick, now);
        }
    }

    /// A start tick is over: tick `k + 1` begins now or `dt` after tick
    /// `k`, whichever is later (a tick is never shorter than `dt`, so the
    /// neighbours' positions have the time they have at every tick), and
    /// the fixed rate counts from it.
    fn answered(&mut self, k: u64, now: Time) -> Answered {
        let at = self.begin_of(k + 1).max(now);
        self.origin = Some((k + 1, at));
        Answered::NextAt(at)
    }

    fn next_at(&self, k: u64, _: Time) -> Time {
        self.begin_of(k)
    }

    fn step_rule(&self) -> StepRule {
        StepRule {
            hold_ticks: self.config.hold_ticks,
            say_missing: false,
        }
    }

    /// From the poses going out to the last command in, when every member
    /// answered.
    fn latency(&mut self, tick: u64, _: Time, _: Time, late: usize) -> Option<Duration> {
        let sent = self.published.remove(&tick);
        let last = self.arrivals.remove(&tick);
        match (sent, last, late) {
            (Some(sent), Some(last), 0) => Some(last.since(sent)),
            _ => None,
        }
    }

    fn recounts_on_loss(&self) -> bool {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fixed_rate_counts_from_the_last_start_tick() {
        let at = |ms: u64| Time::ZERO + Duration::from_millis(ms);
        let mut c = RealtimePolicy::new(RealtimeClock::new(3).with_start_ticks(1), 0.1);
        c.start(at(0));
        assert_eq!(c.begun(0, at(0)), Ends::Answered(at(500)));
        c.command(0, at(40));
        assert_eq!(
            c.answered(0, at(40)),
            Answered::NextAt(at(100)),
            "never shorter than dt"
        );
        assert_eq!(c.begun(1, at(100)), Ends::At(at(200)));
        assert_eq!(
            c.latency(0, at(100), at(0), 0),
            Some(Duration::from_millis(40))
        );
        assert_eq!(c.latency(0, at(100), at(0), 0), None, "taken once");
        c.command(1, at(150));
        assert_eq!(c.latency(1, at(200), at(100), 1), None, "a member was late");
        let m = c.message(1, 0.1, 0, Phase::Poses, &|| vec![1]);
        assert!(!m.lockstep && m.occupancy.is_empty());
    }
}
