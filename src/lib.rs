//! The `swarm` command: `snapshot`, `compare`, `faultsim`, `sweep`, `run`, `router` and `replay`. Each subcommand lives in its own module under
//! [`commands`]; this file only parses arguments and hands over to
//! [`coverage_cli::run_main`], which maps errors to the one exit-code
//! scheme (2 for bad input, 1 for a failure while running).

/// `println!` that ignores a closed standard output.
#[macro_export]
macro_rules! say_line {
    ($($t:tt)*) => { $crate::say(&format!("{}\n", format!($($t)*))) };
}

/// `print!` that ignores a closed standard output.
#[macro_export]
macro_rules! say_fmt {
    ($($t:tt)*) => { $crate::say(&format!($($t)*)) };
}

pub mod commands;
pub mod input;
pub mod outdir;

use clap::{Parser, Subcommand};

pub use coverage_cli::{ProcessError, EXIT_BAD_INPUT, EXIT_FAILURE};

#[derive(Debug, Parser)]
#[command(
    name = "swarm",
    version,
    about = "Decentralized time-varying coverage control: inspect, compare, sweep and run swarms"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Print every robot's cell, integrals, derivatives and commands at one time, as JSON.
    Snapshot(commands::snapshot::Args),
    /// Run every law on a scenario in-process and write metrics, time series and plots.
    Compare(commands::compare::Args),
    /// Run the robot and world cores in real time on a simulated network under seeded faults, checking invariants at every tick.
    Faultsim(commands::faultsim::Args),
    /// Sweep the minimum-energy law's parameters and plot cost against effort.
    Sweep(commands::sweep::Args),
    /// Run a real swarm: sim-world and one robot-node process per robot over loopback Zenoh.
    Run(commands::run::Args),
    /// A Zenoh router (for compose and multi-host swarms): routes between robots, the world and other routers.
    Router(commands::router::Args),
    /// Serve the live view from a recording (run.mcap); write its poses and snapshot figures.
    Replay(commands::replay::Args),
}

/// Writes to standard output, ignoring a closed pipe (`swarm compare | head`).
pub fn say(text: &str) {
    use std::io::Write;
    let _ = std::io::stdout().write_all(text.as_bytes());
}

/// Runs the command line `args`; returns the process exit status.
pub fn main_with_args<I, T>(args: I) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    coverage_cli::run_main(
        args,
        |_: &Cli| String::new(),
        |cli| match cli.command {
            Command::Snapshot(a) => commands::snapshot::run(&a),
            Command::Compare(a) => commands::compare::run(&a),
            Command::Faultsim(a) => commands::faultsim::run(&a),
            Command::Sweep(a) => commands::sweep::run(&a),
            Command::Run(a) => commands::run::run(&a),
            Command::Router(a) => commands::router::run(&a),
            Command::Replay(a) => commands::replay::run(&a),
        },
    )
}
