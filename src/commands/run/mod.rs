//! `swarm run`: sim-world and one robot-node process per robot on loopback
//! Zenoh, with a progress bar; every process it started is stopped at the
//! end, on Ctrl-C or SIGTERM, or when one of them dies.

use std::io::{BufRead, BufReader, Write};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use coverage_cli::{flags, ZenohArgs};
use coverage_scenario::Scenario;
use robot_node::{RobotArgs, RobotId, RobotTiming};
use sim_world::{RecordFlags, ViewFlags, WorldArgs, WorldTiming};

use crate::{input, outdir, ProcessError};

mod processes;
mod router;

pub use processes::sibling;
use processes::{Logs, Processes};
pub use router::{free_port, free_port_pair, Transport};
use router::{router_endpoint, RemoveOnDrop};

/// The scenario `swarm run` uses when none is given.
pub const EMBEDDED_DEFAULT: &str = include_str!("../../../configs/paper.toml");

/// `swarm run [--scenario FILE] [--law L] [--clock lockstep|realtime] [--out DIR]`
#[derive(Debug, clap::Args)]
#[command(mut_arg("clock", |a| a.visible_alias("mode")))]
pub struct Args {
    /// The scenario (TOML); default: the paper's (configs/paper.toml, built in).
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// The law every robot runs (default: the scenario's). Not lee_centralized.
    #[arg(long)]
    pub law: Option<String>,
    /// How the world keeps time (passed to `sim-world`; `--mode` is an
    /// alias of `--clock` here).
    #[command(flatten)]
    pub timing: WorldTiming,
    /// How each robot paces itself in real time (passed to every
    /// `robot-node`).
    #[command(flatten)]
    pub robots: RobotTiming,
    /// Output folder (default: a fresh folder under `runs/`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Override a scenario value (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Skip the PNG/SVG figures.
    #[arg(long)]
    pub no_plots: bool,
    /// Also write every pose at every tick to poses.csv.
    #[arg(long)]
    pub poses: bool,
    /// Kill robot processes at run times, to reproduce faults: `ID@TIME,...`
    /// (seconds of simulated time, e.g. `--kill 3@20,7@20`).
    #[arg(long, value_name = "ID@TIME,...")]
    pub kill: Option<String>,
    /// Where the live view is served (the URL is printed). Default
    /// 127.0.0.1:8080, or a free port if that one is taken.
    #[arg(
        long,
        value_name = "HOST:PORT",
        conflicts_with = "no_view",
        value_parser = flags::host_port
    )]
    pub view: Option<String>,
    /// Serve no live view.
    #[arg(long)]
    pub no_view: bool,
    /// Who may use the live view.
    #[command(flatten)]
    pub view_access: ViewFlags,
    /// The recording.
    #[command(flatten)]
    pub record: RecordFlags,
    /// How the run's processes reach the world's router on this host: a
    /// Unix socket (`unix`, the default: less work per message than TCP on
    /// loopback; BENCHMARKS.md, "Unix socket and TCP"), TCP on loopback
    /// (`tcp`), or TCP with UDP beside it for a real-time run's per-tick
    /// messages (`udp`: what a lossy network needs; BENCHMARKS.md, "Lossy
    /// networks").
    #[arg(long, value_enum, default_value_t = Transport::Unix)]
    pub transport: Transport,
}

/// The view's address: `--view`, else the documented default if it is
/// free, else a free port on loopback; `None` with `--no-view`.
fn view_addr(args: &Args) -> Option<String> {
    if args.no_view {
        return None;
    }
    if let Some(a) = &args.view {
        return Some(a.clone());
    }
    let default = coverage_view::DEFAULT_ADDR;
    Some(if std::net::TcpListener::bind(default).is_ok() {
        default.to_owned()
    } else {
        "127.0.0.1:0".to_owned()
    })
}

/// Parses `--kill ID@TIME,...` for a run of `robots` robots.
///
/// # Errors
/// [`ProcessError`] (bad input) naming the entry and what was expected.
pub fn parse_kills(list: &str, robots: usize) -> Result<Vec<(u32, f64)>, ProcessError> {
    let mut out = Vec::new();
    for item in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let bad = |why: &str| ProcessError::input(format!("--kill {item}: {why}"));
        let (id, t) = item
            .split_once('@')
            .ok_or_else(|| bad("expected ID@TIME"))?;
        let id: u32 = id
            .trim()
            .parse()
            .map_err(|_| bad("the id is not a non-negative integer"))?;
        let t: f64 = t
            .trim()
            .parse()
            .map_err(|_| bad("the time is not a number of seconds"))?;
        if id as usize >= robots {
            return Err(bad(&format!(
                "there are only {robots} robots (ids 0 to {})",
                robots.saturating_sub(1)
            )));
        }
        if !(t.is_finite() && t >= 0.0) {
            return Err(bad("the time must be a non-negative number of seconds"));
        }
        out.push((id, t));
    }
    Ok(out)
}

fn load(args: &Args) -> Result<Scenario, ProcessError> {
    let mut set = args.set.clone();
    if let Some(law) = &args.law {
        let kind = input::laws(law)?;
        if kind.len() != 1 {
            return Err(ProcessError::input(format!(
                "--law {law}: expected exactly one law"
            )));
        }
        set.push(format!("law.kind=\"{}\"", kind[0].name()));
    }
    let embedded = (EMBEDDED_DEFAULT, "configs/paper.toml (built in)");
    input::distributable(args.scenario.as_deref(), embedded, &set)
}

/// Runs the subcommand.
///
/// # Errors
/// [`ProcessError`] for bad input (status 2), a process that dies, or Ctrl-C.
pub fn run(args: &Args) -> Result<(), ProcessError> {
    let scenario = load(args)?;
    let mut kills = match &args.kill {
        Some(list) => parse_kills(list, scenario.robot_count())?,
        None => Vec::new(),
    };
    let mut killed: Vec<u32> = Vec::new();
    let dir = outdir::prepare(args.out.as_deref(), "run", &scenario.name)?;
    let scenario_path = dir.join("scenario.toml");
    std::fs::write(&scenario_path, scenario.to_toml())
        .map_err(|e| ProcessError::failure(format!("{}: {e}", scenario_path.display())))?;
    let logs = Logs::new(dir.join("logs"))?;
    let world_bin = sibling("sim-world")?;
    let robot_bin = sibling("robot-node")?;
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos())
        .unwrap_or(0);
    let tag = format!("run-{}-{nanos}", std::process::id());
    let prefix = format!("coverage/{tag}");
    let (endpoint, socket) = router_endpoint(args.transport, &dir, &tag)?;
    let _socket = socket.map(RemoveOnDrop);

    let interrupted = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupted.clone();
        // If a handler is already installed (a second run in one process), keep it.
        let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
    }

    // The world's standard output is read for its progress and the view's
    // address; every other line of it goes to its log.
    let (world_err, mut world_out) = logs.open("sim-world")?;
    let view = view_addr(args);
    let mut timing = args.timing.clone();
    if timing.pace.is_none() && view.is_some() {
        timing.pace = Some(1.0); // to be watched
    }
    let world_args = WorldArgs {
        timing,
        plots: !args.no_plots,
        poses: args.poses,
        view: view.clone(),
        view_access: ViewFlags {
            // By the environment below: a token on a command line is in `ps`.
            view_token: None,
            ..args.view_access.clone()
        },
        record: args.record.clone(),
        progress: true,
        zenoh: ZenohArgs {
            transport: args.transport.zenoh(),
            ..ZenohArgs::listening(&endpoint)
        },
        ..WorldArgs::new(&scenario_path, &prefix, &dir)
    };
    let mut world = Command::new(&world_bin);
    world
        .args(world_args.to_args())
        .env(
            coverage_cli::LAUNCHER_PID_ENV,
            std::process::id().to_string(),
        )
        .stdout(Stdio::piped())
        .stderr(world_err);
    if let (Some(_), Some(t)) = (&view, &args.view_access.view_token) {
        world.env(coverage_view::TOKEN_ENV, t);
    }
    let world = world
        .spawn()
        .map_err(|e| ProcessError::failure(format!("cannot start {}: {e}", world_bin.display())))?;
    let mut procs = Processes {
        world,
        robots: Vec::new(),
    };
    for id in 0..scenario.robot_count() as u32 {
        let robot = RobotArgs {
            timing: args.robots.clone(),
            zenoh: ZenohArgs {
                transport: args.transport.zenoh(),
                ..ZenohArgs::connecting(&endpoint)
            },
            ..RobotArgs::new(RobotId::Fixed(id), &scenario_path, &prefix)
        };
        let (err, out) = logs.open(&format!("robot-{id}"))?;
        let child = Command::new(&robot_bin)
            .args(robot.to_args())
            .env(
                coverage_cli::LAUNCHER_PID_ENV,
                std::process::id().to_string(),
            )
            .stdout(out)
            .stderr(err)
            .spawn()
            .map_err(|e| {
                ProcessError::failure(format!("cannot start {}: {e}", robot_bin.display()))
            })?;
        procs.robots.push((id, child));
    }

    let steps = scenario.steps() as u64;
    let bar = indicatif::ProgressBar::new(steps);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg} [{bar:40}] tick {pos}/{len} ({eta})")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_message(format!(
        "{} {} × {}",
        args.timing.clock,
        scenario.robot_count(),
        scenario.law.kind
    ));
    if let Some(out) = procs.world.stdout.take() {
        let b = bar.clone();
        std::thread::spawn(move || {
            for line in BufReader::new(out).lines().map_while(Result::ok) {
                if let Some(k) = line
                    .strip_prefix("progress ")
                    .and_then(|r| r.split(' ').next())
                    .and_then(|k| k.parse().ok())
                {
                    b.set_position(k);
                } else if line.starts_with("view: ") {
                    if b.is_hidden() {
                        crate::say_line!("{line}");
                    } else {
                        b.println(&line);
                    }
                } else {
                    let _ = writeln!(world_out, "{line}");
                }
            }
        });
    }
    let started = Instant::now();
    let status = loop {
        if interrupted.load(Ordering::SeqCst) {
            bar.abandon();
            return Err(ProcessError::Interrupted);
        }
        if let Ok(Some(s)) = procs.world.try_wait() {
            break s;
        }
        let now = bar.position() as f64 * scenario.time.dt;
        for (id, _) in kills.iter().filter(|(_, t)| *t <= now) {
            if let Some((_, child)) = procs.robots.iter_mut().find(|(rid, _)| rid == id) {
                let _ = child.kill();
                let _ = child.wait();
                killed.push(*id);
            }
        }
        kills.retain(|(_, t)| *t > now);
        for (id, r) in procs
            .robots
            .iter_mut()
            .filter(|(id, _)| !killed.contains(id))
        {
            // A robot stops by itself (status 0) once the world says the run
            // is over, possibly while the world still writes its outputs.
            if let Ok(Some(s)) = r.try_wait().map(|s| s.filter(|s| !s.success())) {
                bar.abandon();
                return Err(ProcessError::failure(format!(
                    "robot-node {id} exited early ({s}); see {}; every process of the run was stopped",
                    logs.path(&format!("robot-{id}")).display()
                )));
            }
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    bar.finish_and_clear();
    if !status.success() {
        return Err(ProcessError::failure(format!(
            "sim-world failed ({status}); see {}",
            logs.path("sim-world").display()
        )));
    }
    // Robots stop on the world's Finished clock; give them a moment.
    let grace = Instant::now() + Duration::from_secs(3);
    for (_, r) in &mut procs.robots {
        while Instant::now() < grace && matches!(r.try_wait(), Ok(None)) {
            std::thread::sleep(Duration::from_millis(10));
        }
    }
    drop(procs);
    let summary = std::fs::read_to_string(dir.join("metrics.json")).unwrap_or_default();
    let v: serde_json::Value = serde_json::from_str(&summary).unwrap_or_default();
    let m = &v["laws"][scenario.law.kind.name()];
    crate::say_line!(
        "{} run of {} robots, {} ticks in {:.1} s: ∫J dt = {:.4}, ∫‖u‖² = {:.4}, J(T) = {:.3e}",
        args.timing.clock,
        scenario.robot_count(),
        steps,
        started.elapsed().as_secs_f64(),
        m["integral_J"].as_f64().unwrap_or(f64::NAN),
        m["integral_effort"].as_f64().unwrap_or(f64::NAN),
        m["final_J"].as_f64().unwrap_or(f64::NAN),
    );
    crate::say_line!("outputs in {}", dir.display());
    Ok(())
}
