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
    /// Who may use the live view, if it is served.
    pub access: coverage_view::Access,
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
        let access = if args.view.is_some() {
            view_access(args)?
        } else {
            coverage_view::Access::default()
        };
        Ok(Self {
            scenario,
            args: args.clone(),
            config,
            access,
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
                Mode::Realtime => Clocking::Realtime(
                    RealtimeClock::new(self.args.hold_ticks)
                        .with_first_tick_wait(
                            Duration::try_from_secs_f64(self.args.first_tick_wait)
                                .unwrap_or(Duration::ZERO),
                        )
                        .with_start_ticks(self.args.start_ticks),
                ),
            },
            memo: None,
        }
    }
}

/// The view's access: the token from `--view-token`, else the environment,
/// else a fresh one; and the extra origins.
fn view_access(args: &WorldArgs) -> Result<coverage_view::Access, String> {
    let env = coverage_view::TOKEN_ENV;
    let token = match (&args.view_token, std::env::var(env)) {
        (Some(t), _) => t.clone(),
        (None, Ok(t)) if !t.is_empty() => {
            coverage_view::check_token(&t).map_err(|e| format!("{env}: {e}"))?;
            t
        }
        _ => coverage_view::generate_token()?,
    };
    Ok(coverage_view::Access {
        token: Some(token),
        origins: args.view_origins.clone(),
    })
}
