//! robot-node's flags: parsed by the binary, and written by launchers
//! (`swarm run`) that start robots, from the same struct.

use std::ffi::OsString;
use std::path::PathBuf;

use coverage_cli::{flags, ArgList, ZenohArgs};

/// The default of `--realtime-wait` (a fraction of dt).
pub const REALTIME_WAIT: f64 = 0.35;

/// `robot-node --id K|auto --scenario FILE [--prefix P] [--pose x,y,θ] [zenoh flags]`
#[derive(Debug, Clone, PartialEq, clap::Parser)]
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
    #[arg(long, default_value = "coverage", value_parser = flags::key_prefix)]
    pub prefix: String,
    /// Where a joining robot stands, `x,y,θ` (default: its scenario pose, or
    /// the world places it).
    #[arg(long, value_name = "X,Y,THETA")]
    pub pose: Option<String>,
    /// How a robot paces itself in real time.
    #[command(flatten)]
    pub timing: RobotTiming,
    /// Zenoh settings.
    #[command(flatten)]
    pub zenoh: ZenohArgs,
}

/// The robot's real-time flags, shared by `robot-node` and `swarm run`
/// (which passes them on to every robot).
#[derive(Debug, Clone, PartialEq, clap::Args)]
pub struct RobotTiming {
    /// Real time: how long after its pose a robot waits for its neighbours'
    /// positions before computing, as a fraction of dt (between 0 and 1).
    #[arg(long, value_name = "FRACTION", default_value_t = REALTIME_WAIT, value_parser = flags::open_fraction)]
    pub realtime_wait: f64,
    /// Real time: publish the robot's position every this many ticks (1 to
    /// 3; lockstep publishes every tick), on the ticks its id puts it on.
    /// More than 1 carries fewer messages per tick; each robot then builds
    /// its cell around the position it last published (up to K - 1 ticks
    /// old), so that the cells still tile the arena. All robots of a swarm
    /// should use the same.
    #[arg(long, value_name = "TICKS", default_value_t = coverage_core::robot::POSITION_EVERY, value_parser = flags::position_every)]
    pub position_every: u64,
}

impl Default for RobotTiming {
    fn default() -> Self {
        Self {
            realtime_wait: REALTIME_WAIT,
            position_every: coverage_core::robot::POSITION_EVERY,
        }
    }
}

impl RobotTiming {
    /// The flags that parse back into these values.
    pub fn to_args(&self) -> Vec<OsString> {
        let mut a = ArgList::default();
        a.num("--realtime-wait", self.realtime_wait);
        a.num("--position-every", self.position_every);
        a.into_vec()
    }
}

impl RobotArgs {
    /// Robot `id` of the scenario file `scenario`, on the run `prefix`, with
    /// the default timing and Zenoh's defaults.
    pub fn new(id: RobotId, scenario: impl Into<PathBuf>, prefix: &str) -> Self {
        Self {
            id,
            scenario: scenario.into(),
            set: Vec::new(),
            prefix: prefix.to_owned(),
            pose: None,
            timing: RobotTiming::default(),
            zenoh: ZenohArgs::default(),
        }
    }

    /// The command line (after the program's name) that parses back into
    /// these flags: what a launcher starts a robot with.
    pub fn to_args(&self) -> Vec<OsString> {
        let mut a = ArgList::default();
        a.pair("--id", self.id.to_string());
        a.pair("--scenario", &self.scenario);
        a.each("--set", &self.set);
        a.pair("--prefix", &self.prefix);
        a.opt("--pose", self.pose.as_ref());
        a.extend(self.timing.to_args());
        a.extend(self.zenoh.to_args());
        a.into_vec()
    }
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

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::*;

    #[test]
    fn a_launchers_command_line_parses_back_into_the_same_flags() {
        let mut a = RobotArgs::new(RobotId::Fixed(7), "runs/x/scenario.toml", "coverage/run-1");
        a.set = vec!["law.kind=\"lloyd\"".into(), "time.duration=2".into()];
        a.pose = Some("0.5,-0.25,1.5".into());
        a.timing = RobotTiming {
            realtime_wait: 0.1 + 0.2,
            position_every: 3,
        };
        a.zenoh = ZenohArgs {
            config: Some("z.json5".into()),
            mode: Some("peer".into()),
            connect: vec!["tcp/127.0.0.1:1".into(), "unixsock-stream/a b".into()],
            listen: vec!["tcp/127.0.0.1:2".into()],
            multicast_scouting: false,
            no_multicast_scouting: true,
            transport: coverage_cli::Transport::Udp,
        };
        let mut line = vec![OsString::from("robot-node")];
        line.extend(a.to_args());
        assert_eq!(RobotArgs::try_parse_from(line).unwrap(), a);
        let auto = RobotArgs::new(RobotId::Auto, "s.toml", "p");
        let mut line = vec![OsString::from("robot-node")];
        line.extend(auto.to_args());
        assert_eq!(RobotArgs::try_parse_from(line).unwrap(), auto);
    }
}
