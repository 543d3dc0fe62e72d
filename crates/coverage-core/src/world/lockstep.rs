//! The world in lockstep: each tick waits for every member's command (or
//! the tick timeout), its clock carries the tick's occupancy counts (so a
//! robot knows when it has heard everyone it watches), and the commands
//! are applied as soon as the last one is in. Deterministic.

use std::time::Duration;

use coverage_wire::{ClockMsg, Phase};

use super::clocking::{after, Answered, Ends, LockstepClock, StepRule, WorldClock};
use crate::time::Time;

/// The lockstep clock and what only it keeps.
#[derive(Debug, Clone)]
pub(crate) struct LockstepPolicy {
    config: LockstepClock,
    dt: f64,
    /// When tick 0 began.
    started: Time,
}

impl LockstepPolicy {
    pub fn new(config: LockstepClock, dt: f64) -> Self {
        Self {
            config,
            dt,
            started: Time::ZERO,
        }
    }
}

impl WorldClock for LockstepPolicy {
    fn name(&self) -> &'static str {
        "lockstep"
    }

    fn message(
        &self,
        k: u64,
        t: f64,
        version: u32,
        phase: Phase,
        counts: &dyn Fn() -> Vec<u16>,
    ) -> ClockMsg {
        let counts = match phase {
            Phase::Poses | Phase::Recount => counts(),
            _ => Vec::new(),
        };
        ClockMsg::new(k, t, version, phase, true).with_occupancy(counts)
    }

    fn start(&mut self, now: Time) {
        self.started = now;
    }

    fn steps_as_next_begins(&self) -> bool {
        false
    }

    fn begun(&mut self, _: u64, now: Time) -> Ends {
        Ends::Answered(now + self.config.tick_timeout)
    }

    fn command(&mut self, _: u64, _: Time) {}

    fn answered(&mut self, _: u64, _: Time) -> Answered {
        Answered::Step
    }

    /// At once, or no faster than the pace.
    fn next_at(&self, k: u64, now: Time) -> Time {
        match self.config.pace {
            Some(p) if p > 0.0 => after(self.started, k as f64 * self.dt / p).max(now),
            _ => now,
        }
    }

    /// Only the tick's own command moves a robot; one missing is said.
    fn step_rule(&self) -> StepRule {
        StepRule {
            hold_ticks: 0,
            say_missing: true,
        }
    }

    /// From the poses going out to the tick's step.
    fn latency(&mut self, _: u64, now: Time, sent: Time, _: usize) -> Option<Duration> {
        Some(now.since(sent))
    }

    fn recounts_on_loss(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_paced_lockstep_clock_runs_no_faster_than_its_pace() {
        let at = |ms: u64| Time::ZERO + Duration::from_millis(ms);
        let mut c = LockstepPolicy::new(
            LockstepClock {
                tick_timeout: Duration::from_secs(2),
                pace: Some(2.0),
            },
            0.1,
        );
        c.start(at(100));
        assert_eq!(c.next_at(4, at(110)), at(300), "4 ticks of 0.1 s at 2×");
        assert_eq!(c.next_at(4, at(400)), at(400), "late: at once");
        assert_eq!(c.begun(4, at(400)), Ends::Answered(at(2400)));
        let free = LockstepPolicy::new(
            LockstepClock {
                tick_timeout: Duration::from_secs(2),
                pace: None,
            },
            0.1,
        );
        assert_eq!(free.next_at(4, at(110)), at(110));
        let m = free.message(3, 0.3, 0, Phase::Finished, &|| vec![1, 2]);
        assert!(m.lockstep && m.occupancy.is_empty());
        let m = free.message(3, 0.3, 0, Phase::Recount, &|| vec![1, 2]);
        assert_eq!(m.occupancy, vec![1, 2]);
    }
}
