//! sim-world's flags: parsed by the binary, and written by launchers
//! (`swarm run`) that start a world, from the same struct.

use std::ffi::OsString;
use std::path::PathBuf;

use coverage_cli::{flags, ArgList, Clock, ZenohArgs};

/// The default of `--tick-timeout` (s): a lockstep robot waits up to 2 s
/// for missing positions before it computes with what it heard, so the
/// world waits longer than that before it counts a robot as stopped.
pub const TICK_TIMEOUT: f64 = 5.0;
/// The default of `--hold-ticks`.
pub const HOLD_TICKS: u64 = 3;
/// The default of `--start-timeout` (s).
pub const START_TIMEOUT: f64 = 60.0;

/// `sim-world --scenario FILE [--clock lockstep|realtime] [--out DIR] [zenoh flags]`
#[derive(Debug, Clone, PartialEq, clap::Parser)]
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
    /// Key prefix of the run (all processes of one run share it).
    #[arg(long, default_value = "coverage", value_parser = flags::key_prefix)]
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
    #[arg(long, default_value_t = START_TIMEOUT, value_parser = flags::timeout_secs)]
    pub start_timeout: f64,
    /// How the world keeps time.
    #[command(flatten)]
    pub timing: WorldTiming,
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
    /// Who may use the live view, and for how long it stays.
    #[command(flatten)]
    pub view_access: ViewFlags,
    /// The recording.
    #[command(flatten)]
    pub record: RecordFlags,
    /// Take operators' edits put on the network's `<prefix>/operator/edit`
    /// key (a script, or a view run elsewhere). Off by default: anybody who
    /// can reach the router can put there, so turn it on where DEPLOY.md's
    /// access rules say who may. The view this world hosts edits without it.
    #[arg(long)]
    pub edits_from_network: bool,
    /// Print `progress K_DONE K_TOTAL` lines on stdout (for launchers).
    #[arg(long)]
    pub progress: bool,
    /// Zenoh settings.
    #[command(flatten)]
    pub zenoh: ZenohArgs,
}

/// How the world keeps time: shared by `sim-world` and `swarm run` (which
/// passes them on to its world).
#[derive(Debug, Clone, PartialEq, clap::Args)]
pub struct WorldTiming {
    /// Lockstep (deterministic) or real time.
    #[arg(long, value_enum, default_value_t = Clock::Lockstep)]
    pub clock: Clock,
    /// Lockstep: seconds to wait for a robot's answer before treating it as
    /// stopped for that tick (0.001 to 86400).
    #[arg(long, default_value_t = TICK_TIMEOUT, value_parser = flags::timeout_secs)]
    pub tick_timeout: f64,
    /// Real time: ticks a late robot's last command is reused before zero
    /// (0 to 10 000).
    #[arg(long, default_value_t = HOLD_TICKS, value_parser = flags::hold_ticks)]
    pub hold_ticks: u64,
    /// Real time: seconds each start tick may wait for every robot's
    /// command before the next tick (0 to 0.9; 0: no wait, the fixed-rate
    /// clock starts with tick 0's poses whatever came).
    #[arg(long, value_name = "SECONDS", default_value_t = coverage_core::FIRST_TICK_WAIT.as_secs_f64(), value_parser = flags::first_tick_wait)]
    pub first_tick_wait: f64,
    /// Real time: how many ticks, from tick 0, wait for every robot's
    /// command (at most --first-tick-wait each) before the fixed-rate
    /// clock starts (0 to 1000; 0: none).
    #[arg(long, value_name = "TICKS", default_value_t = coverage_core::START_TICKS, value_parser = flags::start_ticks)]
    pub start_ticks: u64,
    /// Lockstep: run no faster than this many times real time (1: one tick
    /// per dt of wall time, to watch it; 0: as fast as possible; otherwise
    /// 0.001 to 1000). Results do not depend on it. Default: as fast as
    /// possible (`swarm run`: 1 while the view is served).
    #[arg(long, value_name = "X", value_parser = flags::pace)]
    pub pace: Option<f64>,
}

impl Default for WorldTiming {
    fn default() -> Self {
        Self {
            clock: Clock::Lockstep,
            tick_timeout: TICK_TIMEOUT,
            hold_ticks: HOLD_TICKS,
            first_tick_wait: coverage_core::FIRST_TICK_WAIT.as_secs_f64(),
            start_ticks: coverage_core::START_TICKS,
            pace: None,
        }
    }
}

impl WorldTiming {
    /// The flags that parse back into these values.
    pub fn to_args(&self) -> Vec<OsString> {
        let mut a = ArgList::default();
        a.pair("--clock", self.clock.name());
        a.num("--tick-timeout", self.tick_timeout);
        a.num("--hold-ticks", self.hold_ticks);
        a.num("--first-tick-wait", self.first_tick_wait);
        a.num("--start-ticks", self.start_ticks);
        if let Some(p) = self.pace {
            a.num("--pace", p);
        }
        a.into_vec()
    }
}

/// Who may use the live view: shared by `sim-world` and `swarm run`.
#[derive(Debug, Clone, Default, PartialEq, clap::Args)]
pub struct ViewFlags {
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
    /// Seconds the view keeps serving after the run ends (so a page can
    /// show the last frame; 0 to 86400).
    #[arg(long, value_name = "SECONDS", default_value_t = 0.0, value_parser = flags::wait_secs)]
    pub view_linger: f64,
}

impl ViewFlags {
    /// The flags that parse back into these values, but the token, which a
    /// launcher passes in the environment ([`coverage_view::TOKEN_ENV`]),
    /// out of the process list.
    pub fn to_args(&self) -> Vec<OsString> {
        let mut a = ArgList::default();
        a.each("--view-origin", &self.view_origins);
        a.num("--view-linger", self.view_linger);
        a.into_vec()
    }
}

/// The run's recording: shared by `sim-world` and `swarm run`.
#[derive(Debug, Clone, Default, PartialEq, clap::Args)]
pub struct RecordFlags {
    /// Record the run to this MCAP file (default: `run.mcap` in the output
    /// folder).
    #[arg(long, value_name = "FILE.mcap", conflicts_with = "no_record")]
    pub record: Option<PathBuf>,
    /// Do not record the run.
    #[arg(long)]
    pub no_record: bool,
}

impl RecordFlags {
    /// The flags that parse back into these values.
    pub fn to_args(&self) -> Vec<OsString> {
        let mut a = ArgList::default();
        a.opt("--record", self.record.as_ref());
        a.flag("--no-record", self.no_record);
        a.into_vec()
    }
}

impl WorldArgs {
    /// The world of the scenario file `scenario`, on the run `prefix`,
    /// writing to `out`, with every other flag at its default.
    pub fn new(scenario: impl Into<PathBuf>, prefix: &str, out: impl Into<PathBuf>) -> Self {
        Self {
            scenario: scenario.into(),
            set: Vec::new(),
            prefix: prefix.to_owned(),
            out: out.into(),
            expect: None,
            start_timeout: START_TIMEOUT,
            timing: WorldTiming::default(),
            plots: false,
            poses: false,
            view: None,
            view_access: ViewFlags::default(),
            record: RecordFlags::default(),
            edits_from_network: false,
            progress: false,
            zenoh: ZenohArgs::default(),
        }
    }

    /// The command line (after the program's name) that parses back into
    /// these flags (but the view's token: see [`ViewFlags::to_args`]).
    pub fn to_args(&self) -> Vec<OsString> {
        let mut a = ArgList::default();
        a.pair("--scenario", &self.scenario);
        a.each("--set", &self.set);
        a.pair("--prefix", &self.prefix);
        a.pair("--out", &self.out);
        a.opt("--expect", self.expect.map(|n| n.to_string()).as_ref());
        a.num("--start-timeout", self.start_timeout);
        a.extend(self.timing.to_args());
        a.flag("--plots", self.plots);
        a.flag("--poses", self.poses);
        a.opt("--view", self.view.as_ref());
        a.extend(self.view_access.to_args());
        a.extend(self.record.to_args());
        a.flag("--edits-from-network", self.edits_from_network);
        a.flag("--progress", self.progress);
        a.extend(self.zenoh.to_args());
        a.into_vec()
    }
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::*;

    fn parsed(a: &WorldArgs) -> WorldArgs {
        let mut line = vec![OsString::from("sim-world")];
        line.extend(a.to_args());
        WorldArgs::try_parse_from(line).unwrap()
    }

    #[test]
    fn a_launchers_command_line_parses_back_into_the_same_flags() {
        let plain = WorldArgs::new("s.toml", "coverage/run-1", "runs/a");
        assert_eq!(parsed(&plain), plain);
        let mut a = plain.clone();
        a.set = vec!["time.duration=2".into()];
        a.expect = Some(12);
        a.start_timeout = 0.25;
        a.timing = WorldTiming {
            clock: Clock::Realtime,
            tick_timeout: 0.1 + 0.2,
            hold_ticks: 7,
            first_tick_wait: 0.0,
            start_ticks: 0,
            pace: Some(1.5),
        };
        a.plots = true;
        a.poses = true;
        a.view = Some("127.0.0.1:0".into());
        a.view_access.view_origins = vec!["http://proxy:80".into()];
        a.view_access.view_linger = 2.5;
        a.record.no_record = true;
        a.progress = true;
        a.zenoh = ZenohArgs::listening("unixsock-stream//tmp/r.sock");
        assert_eq!(parsed(&a), a);
        a.record = RecordFlags {
            record: Some("x.mcap".into()),
            no_record: false,
        };
        assert_eq!(parsed(&a), a);
    }
}
