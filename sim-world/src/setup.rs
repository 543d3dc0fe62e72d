//! Everything checked before the network is touched.

use std::time::Duration;

use coverage_core::{Clocking, LockstepClock, RealtimeClock, WorldConfig};
use coverage_scenario::Scenario;

use coverage_cli::{Clock, ProcessError};

use crate::WorldArgs;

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
    pub(crate) fn new(args: &WorldArgs) -> Result<Self, ProcessError> {
        // Every numeric flag's range is checked as it is parsed
        // (`coverage_cli::flags`).
        let scenario = coverage_cli::read_scenario(&args.scenario, &args.set, true)?;
        let config =
            coverage_zenoh::zenoh_config(&args.zenoh, "router").map_err(ProcessError::BadInput)?;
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
        let timing = &self.args.timing;
        WorldConfig {
            scenario: self.scenario.clone(),
            expect: self.args.expect,
            start_timeout: secs(self.args.start_timeout),
            clocking: match timing.clock {
                Clock::Lockstep => Clocking::Lockstep(LockstepClock {
                    tick_timeout: secs(timing.tick_timeout),
                    pace: timing.pace.filter(|p| *p > 0.0),
                }),
                Clock::Realtime => Clocking::Realtime(
                    RealtimeClock::new(timing.hold_ticks)
                        .with_first_tick_wait(
                            Duration::try_from_secs_f64(timing.first_tick_wait)
                                .unwrap_or(Duration::ZERO),
                        )
                        .with_start_ticks(timing.start_ticks),
                ),
            },
            edits_from_network: self.args.edits_from_network,
        }
    }
}

/// The view's access: the token from `--view-token`, else the environment,
/// else a fresh one; and the extra origins.
fn view_access(args: &WorldArgs) -> Result<coverage_view::Access, ProcessError> {
    let env = coverage_view::TOKEN_ENV;
    let token = match (&args.view_access.view_token, std::env::var(env)) {
        (Some(t), _) => t.clone(),
        (None, Ok(t)) if !t.is_empty() => {
            coverage_view::check_token(&t)
                .map_err(|e| ProcessError::input(format!("{env}: {e}")))?;
            t
        }
        _ => coverage_view::generate_token().map_err(ProcessError::Failed)?,
    };
    Ok(coverage_view::Access {
        token: Some(token),
        origins: args.view_access.view_origins.clone(),
    })
}
