use std::path::PathBuf;

use coverage_zenoh::{flags, ZenohArgs};

/// `robot-node --id K|auto --scenario FILE [--prefix P] [--pose x,y,θ] [zenoh flags]`
#[derive(Debug, Clone, clap::Parser)]
#[command(name = "robot-node", version, about = "One coverage robot over Zenoh")]
pub struct RobotArgs {
    /// The robot's id (its index in the scenario's `robots.initial`, or a new
    /// id to join a running swarm), or `auto`: ask the world for the lowest
    /// free id (what replicas of one container image do).
    #[arg(long, value_parser = parse_id)]
    pub id: RobotId,
    /// The scenario (TOML), the same file the world runs.
    #[arg(long)]
    pub scenario: PathBuf,
    /// Override a scenario value (as `swarm --set`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Key prefix of the run (all processes of one run share it).
    #[arg(long, default_value = "coverage")]
    pub prefix: String,
    /// Where a joining robot stands, `x,y,θ` (default: its scenario pose, or
    /// the world places it).
    #[arg(long, value_name = "X,Y,THETA")]
    pub pose: Option<String>,
    /// Real time: how long after its pose a robot waits for its neighbours'
    /// positions before computing, as a fraction of dt (between 0 and 1).
    #[arg(long, default_value_t = 0.35, value_parser = flags::open_fraction)]
    pub realtime_wait: f64,
    /// Real time: publish the robot's position every this many ticks (1 to
    /// 3; lockstep publishes every tick), on the ticks its id puts it on.
    /// More than 1 carries fewer messages per tick; each robot then builds
    /// its cell around the position it last published (up to K - 1 ticks
    /// old), so that the cells still tile the arena. All robots of a swarm
    /// should use the same.
    #[arg(long, value_name = "TICKS", default_value_t = coverage_core::robot::tuning::POSITION_EVERY, value_parser = flags::position_every)]
    pub position_every: u64,
    /// Zenoh settings.
    #[command(flatten)]
    pub zenoh: ZenohArgs,
}

/// Which id a robot runs under.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RobotId {
    /// The id given on the command line.
    Fixed(u32),
    /// An id granted by the world at start-up.
    Auto,
}

impl std::fmt::Display for RobotId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RobotId::Fixed(id) => write!(f, "{id}"),
            RobotId::Auto => f.write_str("auto"),
        }
    }
}

fn parse_id(s: &str) -> Result<RobotId, String> {
    if s == "auto" {
        return Ok(RobotId::Auto);
    }
    s.parse::<u32>()
        .map(RobotId::Fixed)
        .map_err(|_| format!("expected a robot id (0 to {}) or `auto`", u32::MAX))
}
