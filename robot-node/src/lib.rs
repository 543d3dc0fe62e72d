//! One robot as one process.
//!
//! The robot hears only its own pose from the world, publishes its position
//! on the neighbourhood key of the grid cell it is in, subscribes to the
//! cells around it (Zenoh routes it nothing else), computes its cell once it
//! can certify it (fetching farther cells by query when it cannot), runs its
//! law with [`coverage_robot::RobotBrain`] — the code the in-process
//! simulation runs — and publishes its command. See PROTOCOL.md.

mod args;
mod neighbourhood;
mod node;
mod setup;

pub use args::{RobotArgs, RobotId};
pub use setup::check_realtime_wait;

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
    // A refused id is bad input, like a bad flag.
    coverage_zenoh::exit_status(
        &format!("robot-node {}", args.id),
        coverage_zenoh::block_on(node::run(setup)),
        |msg| msg.contains(setup::DUPLICATE_ID),
    )
}
