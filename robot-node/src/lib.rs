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

pub use args::{RobotArgs, RobotId, RobotTiming, REALTIME_WAIT};

/// Runs the command line `args`; returns the exit status (2 for bad input).
pub fn main_with_args<I, T>(args: I) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    main_with_law(args, None)
}

/// [`main_with_args`] with a law from outside the workspace (the Python
/// package's robot) that decides instead of the scenario's whenever it
/// answers; everything else is robot-node's.
pub fn main_with_law<I, T>(
    args: I,
    law: Option<std::sync::Arc<dyn coverage_robot::ExternalLaw>>,
) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    coverage_cli::run_main(
        args,
        |a: &RobotArgs| format!("robot-node {}", a.id),
        |a| {
            let mut setup = setup::Setup::new(&a)?;
            setup.law = law;
            coverage_zenoh::block_on(driver::run(setup))
        },
    )
}
