//! Everything checked before the network is touched.

use std::time::Duration;

use coverage_core::{Clocking, LockstepClock, RealtimeClock, WorldConfig};
use coverage_scenario::Scenario;

use crate::{Mode, WorldArgs};

/// Everything checked before the network is touched.
#[derive(Debug)]
pub(crate) struct Setup {
    pub scenario: Scenario,
    pub args: WorldArgs,
    pub config: coverage_zenoh::zenoh::Config,
}

impl Setup {
    pub(crate) fn new(args: &WorldArgs) -> Result<Self, String> {
        let scenario = coverage_zenoh::read_scenario(&args.scenario, &args.set, true)?;
        for (name, v) in [
            ("--start-timeout", args.start_timeout),
            ("--tick-timeout", args.tick_timeout),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name} {v}: expected a positive number of seconds"));
            }
        }
        if args.pace.is_some_and(|p| !(p.is_finite() && p >= 0.0)) {
            return Err(format!(
                "--pace {}: expected a non-negative multiple of real time (0: as fast as possible)",
                args.pace.unwrap_or(f64::NAN)
            ));
        }
        if !(args.view_linger.is_finite() && args.view_linger >= 0.0) {
            return Err(format!(
                "--view-linger {}: expected a non-negative number of seconds",
                args.view_linger
            ));
        }
        let config = args.zenoh.to_config("router")?;
        Ok(Self {
            scenario,
            args: args.clone(),
            config,
        })
    }

    /// What the world's core starts with.
    pub(crate) fn world_config(&self) -> WorldConfig {
        let secs = |s: f64| Duration::try_from_secs_f64(s).unwrap_or(Duration::MAX);
        WorldConfig {
            scenario: self.scenario.clone(),
            expect: self.args.expect,
            start_timeout: secs(self.args.start_timeout),
            clocking: match self.args.clock {
                Mode::Lockstep => Clocking::Lockstep(LockstepClock {
                    tick_timeout: secs(self.args.tick_timeout),
                    pace: self.args.pace.filter(|p| *p > 0.0),
                }),
                Mode::Realtime => Clocking::Realtime(RealtimeClock::new(self.args.hold_ticks)),
            },
            memo: None,
        }
    }
}
