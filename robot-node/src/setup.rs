//! What a robot checks before it touches the network.

use coverage_scenario::Scenario;
use coverage_wire::Keys;

use coverage_cli::ProcessError;

use crate::{RobotArgs, RobotId};

/// Everything checked before the network is touched.
#[derive(Debug)]
pub(crate) struct Setup {
    /// The id from `--id`, or `None` to claim one from the world.
    pub(crate) id: Option<u32>,
    pub(crate) scenario: Scenario,
    pub(crate) keys: Keys,
    pub(crate) config: coverage_zenoh::zenoh::Config,
    /// The presence session's, with `--transport udp`
    /// ([`coverage_zenoh::presence_config`]).
    pub(crate) presence: Option<coverage_zenoh::zenoh::Config>,
    /// `--pose`, if given.
    pub(crate) pose: Option<[f64; 3]>,
    pub(crate) realtime_wait: f64,
    pub(crate) position_every: u64,
    /// A law from outside the workspace, if the process has one.
    pub(crate) law: Option<std::sync::Arc<dyn coverage_robot::ExternalLaw>>,
}

impl Setup {
    pub(crate) fn new(args: &RobotArgs) -> Result<Self, ProcessError> {
        let scenario = coverage_cli::read_scenario(&args.scenario, &args.set, true)?;
        let pose = match &args.pose {
            Some(s) => {
                let v: Vec<f64> = s
                    .split(',')
                    .map(|p| p.trim().parse::<f64>())
                    .collect::<Result<_, _>>()
                    .map_err(|_| {
                        ProcessError::input(format!("--pose {s}: expected three numbers x,y,θ"))
                    })?;
                if v.len() != 3 || v.iter().any(|x| !x.is_finite()) {
                    return Err(ProcessError::input(format!(
                        "--pose {s}: expected three finite numbers x,y,θ"
                    )));
                }
                Some([v[0], v[1], v[2]])
            }
            None => None,
        };
        let config =
            coverage_zenoh::zenoh_config(&args.zenoh, "client").map_err(ProcessError::BadInput)?;
        let presence =
            coverage_zenoh::presence_config(&args.zenoh).map_err(ProcessError::BadInput)?;
        Ok(Self {
            id: match args.id {
                RobotId::Fixed(id) => Some(id),
                RobotId::Auto => None,
            },
            keys: Keys::new(&args.prefix),
            scenario,
            config,
            presence,
            pose,
            realtime_wait: args.timing.realtime_wait,
            position_every: args.timing.position_every,
            law: None,
        })
    }
}
