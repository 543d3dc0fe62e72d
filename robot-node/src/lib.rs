//! One robot as one process: the Zenoh driver of [`coverage_core::RobotNode`].
//!
//! The robot's logic (which cells it watches, when it has heard enough to
//! compute, its cell, its law, its command, what it does when the world
//! falls silent) is the core's, the same code the in-process simulation
//! runs. This crate parses the command line, reads the scenario, opens the
//! Zenoh session, and carries the core's inputs and outputs. See
//! PROTOCOL.md.

mod args;
mod driver;
mod setup;

pub use args::{RobotArgs, RobotId};
pub use coverage_core::check_realtime_wait;

use clap::Parser;

/// Runs the command line `args`; returns the exit status (2 for bad input).
pub fn main_with_args<I, T>(args: I) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let args = match RobotArgs::try_parse_from(args) {
        Ok(a) => a,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    let setup = match setup::Setup::new(&args) {
        Ok(s) => s,
        Err(msg) => {
            eprintln!("robot-node {}: error: {msg}", args.id);
            return 2;
        }
    };
    coverage_zenoh::exit_status(
        &format!("robot-node {}", args.id),
        coverage_zenoh::block_on(driver::run(setup)),
    )
}
