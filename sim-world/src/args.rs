use std::path::PathBuf;

use coverage_zenoh::ZenohArgs;

/// How the world keeps time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Mode {
    /// Tick k+1 starts once every live robot answered tick k: deterministic.
    Lockstep,
    /// A fixed-rate wall-clock loop at dt.
    Realtime,
}

/// `sim-world --scenario FILE [--clock lockstep|realtime] [--out DIR] [zenoh flags]`
#[derive(Debug, Clone, clap::Parser)]
#[command(
    name = "sim-world",
    version,
    about = "The coverage world over Zenoh: physics, clock, observer"
)]
pub struct WorldArgs {
    /// The scenario (TOML).
    #[arg(long)]
    pub scenario: PathBuf,
    /// Override a scenario value (as `swarm --set`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Lockstep (deterministic) or real time. (`--mode` is Zenoh's, as in
    /// every Zenoh program; `swarm run --mode` maps to this.)
    #[arg(long, value_enum, default_value = "lockstep")]
    pub clock: Mode,
    /// Key prefix of the run (all processes of one run share it).
    #[arg(long, default_value = "coverage")]
    pub prefix: String,
    /// Output folder (metrics.json, timeseries.csv, network.json, plots).
    #[arg(long, default_value = "runs/world")]
    pub out: PathBuf,
    /// Robots to wait for before tick 0 (default: the scenario's).
    #[arg(long)]
    pub expect: Option<usize>,
    /// Seconds to wait for them; then the run starts with those present.
    #[arg(long, default_value_t = 60.0)]
    pub start_timeout: f64,
    /// Lockstep: seconds to wait for a robot's answer before treating it as
    /// stopped for that tick.
    #[arg(long, default_value_t = 2.0)]
    pub tick_timeout: f64,
    /// Real time: ticks a late robot's last command is reused before zero.
    #[arg(long, default_value_t = 3)]
    pub hold_ticks: u64,
    /// Draw the PNG/SVG figures at the end.
    #[arg(long)]
    pub plots: bool,
    /// Also write every pose at every tick to poses.csv.
    #[arg(long)]
    pub poses: bool,
    /// Print `progress K_DONE K_TOTAL` lines on stdout (for launchers).
    #[arg(long)]
    pub progress: bool,
    /// Zenoh settings.
    #[command(flatten)]
    pub zenoh: ZenohArgs,
}
