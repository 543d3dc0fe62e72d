use std::path::PathBuf;

use coverage_zenoh::{flags, ZenohArgs};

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
    /// Robots to wait for before tick 0 (default: the scenario's; at most
    /// 10 000).
    #[arg(long, value_parser = flags::robot_count)]
    pub expect: Option<usize>,
    /// Seconds to wait for them; then the run starts with those present
    /// (0.001 to 86400).
    #[arg(long, default_value_t = 60.0, value_parser = flags::timeout_secs)]
    pub start_timeout: f64,
    /// Lockstep: seconds to wait for a robot's answer before treating it as
    /// stopped for that tick (0.001 to 86400).
    #[arg(long, default_value_t = 2.0, value_parser = flags::timeout_secs)]
    pub tick_timeout: f64,
    /// Real time: ticks a late robot's last command is reused before zero
    /// (0 to 10 000).
    #[arg(long, default_value_t = 3, value_parser = flags::hold_ticks)]
    pub hold_ticks: u64,
    /// Real time: seconds each start tick may wait for every robot's
    /// command before the next tick (0 to 0.9; 0: no wait, the fixed-rate
    /// clock starts with tick 0's poses whatever came).
    #[arg(long, default_value_t = coverage_core::FIRST_TICK_WAIT.as_secs_f64(), value_parser = flags::first_tick_wait)]
    pub first_tick_wait: f64,
    /// Real time: how many ticks, from tick 0, wait for every robot's
    /// command (at most --first-tick-wait each) before the fixed-rate
    /// clock starts (0 to 1000; 0: none).
    #[arg(long, default_value_t = coverage_core::START_TICKS, value_parser = flags::start_ticks)]
    pub start_ticks: u64,
    /// Draw the PNG/SVG figures at the end.
    #[arg(long)]
    pub plots: bool,
    /// Also write every pose at every tick to poses.csv.
    #[arg(long)]
    pub poses: bool,
    /// Serve the live view in a browser at this address (e.g.
    /// `127.0.0.1:8080`; port 0 picks a free one). The URL is printed as
    /// `view: http://...` on stdout.
    #[arg(long, value_name = "HOST:PORT", value_parser = flags::host_port)]
    pub view: Option<String>,
    /// The operator's token: only a page opened with it may edit the
    /// density (16 to 256 letters, digits or `-_.~`). Default: the
    /// environment's `COVERAGE_VIEW_TOKEN`, else a fresh random one per
    /// run. The printed URL carries it (`...?token=...`); the environment
    /// keeps it out of the process list.
    #[arg(long, value_name = "TOKEN", value_parser = coverage_view::access::parse_token)]
    pub view_token: Option<String>,
    /// An origin besides the view's own whose pages may use it
    /// (`http://host:port`, e.g. a proxy's; repeatable).
    #[arg(long = "view-origin", value_name = "ORIGIN", value_parser = coverage_view::access::parse_origin)]
    pub view_origins: Vec<String>,
    /// Record the run to this MCAP file (default: `run.mcap` in `--out`).
    #[arg(long, value_name = "FILE.mcap", conflicts_with = "no_record")]
    pub record: Option<PathBuf>,
    /// Do not record the run.
    #[arg(long)]
    pub no_record: bool,
    /// Lockstep: run no faster than this many times real time (1: one tick
    /// per dt of wall time, to watch it; 0: as fast as possible, the
    /// default; otherwise 0.001 to 1000). Results do not depend on it.
    #[arg(long, value_name = "X", value_parser = flags::pace)]
    pub pace: Option<f64>,
    /// Seconds the view keeps serving after the run ends (so a page can
    /// show the last frame; 0 to 86400).
    #[arg(long, default_value_t = 0.0, value_parser = flags::wait_secs)]
    pub view_linger: f64,
    /// Print `progress K_DONE K_TOTAL` lines on stdout (for launchers).
    #[arg(long)]
    pub progress: bool,
    /// Zenoh settings.
    #[command(flatten)]
    pub zenoh: ZenohArgs,
}
