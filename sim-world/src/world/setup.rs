//! Everything checked before the network is touched.

use coverage_scenario::Scenario;

use crate::WorldArgs;

/// Everything checked before the network is touched.
#[derive(Debug)]
pub(crate) struct Setup {
    pub scenario: Scenario,
    pub args: WorldArgs,
    pub config: coverage_zenoh::zenoh::Config,
}

impl Setup {
    pub(crate) fn new(args: &WorldArgs) -> Result<Self, String> {
        let text = std::fs::read_to_string(&args.scenario)
            .map_err(|e| format!("{}: cannot read the scenario: {e}", args.scenario.display()))?;
        let scenario =
            Scenario::from_toml_with(&text, &args.scenario.display().to_string(), &args.set)
                .map_err(|e| e.to_string())?;
        scenario
            .check_distributable(&args.scenario.display().to_string())
            .map_err(|e| e.to_string())?;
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
}
