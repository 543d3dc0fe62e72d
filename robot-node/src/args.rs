use std::path::PathBuf;

use coverage_zenoh::ZenohArgs;

/// `robot-node --id K --scenario FILE [--prefix P] [--pose x,y,θ] [zenoh flags]`
#[derive(Debug, Clone, clap::Parser)]
#[command(name = "robot-node", version, about = "One coverage robot over Zenoh")]
pub struct RobotArgs {
    /// The robot's id (its index in the scenario's `robots.initial`, or a new
    /// id to join a running swarm).
    #[arg(long)]
    pub id: u32,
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
    /// positions before computing, as a fraction of dt.
    #[arg(long, default_value_t = 0.35)]
    pub realtime_wait: f64,
    /// Zenoh settings.
    #[command(flatten)]
    pub zenoh: ZenohArgs,
}
