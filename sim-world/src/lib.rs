//! The world as one process: the Zenoh driver of [`coverage_core::WorldCore`].
//!
//! The world's logic (the clock in lockstep or real time, who takes part,
//! id claims, failures and joins, physics within the actuator limits,
//! density updates from operators' edits, the observation of each tick) is
//! the core's, the same code the in-process simulation runs. This crate
//! parses the command line, opens the Zenoh session (in router mode, so the
//! robots connect to it), carries the core's inputs and outputs, and feeds
//! its observers: the run's log (the same files as `swarm compare`, plus
//! `network.json`), the recording and the live view.

mod args;
mod driver;
mod observers;
mod setup;
mod view;

pub use args::{
    RecordFlags, ViewFlags, WorldArgs, WorldTiming, HOLD_TICKS, START_TIMEOUT, TICK_TIMEOUT,
};

/// Runs the command line `args`; returns the exit status (2 for bad input).
pub fn main_with_args<I, T>(args: I) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    coverage_cli::run_main(
        args,
        |_: &WorldArgs| "sim-world".to_owned(),
        |a| {
            let setup = setup::Setup::new(&a)?;
            coverage_zenoh::block_on(driver::run(setup))
        },
    )
}
