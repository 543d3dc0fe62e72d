//! The world as one process: physics, the clock, and the outside view.
//!
//! It publishes to each robot only that robot's pose, and the clock to all;
//! it collects the commands, enforces the actuator limits whatever a robot
//! asks ([`coverage_dynamics::apply`]), integrates one step, and observes
//! the swarm from outside (J, H, effort, timing, network counters) to write
//! the same outputs as `swarm compare`, plus `network.json`.
//!
//! Two modes: **lockstep** (tick k+1 starts once every live robot's command
//! for tick k has arrived; the per-cell counts sent with the poses make a
//! run deterministic) and
//! **real time** (a fixed-rate wall-clock loop; late commands are reused for
//! a bounded time, then zero).

mod args;
mod outputs;
mod view;
mod world;

pub use args::{Mode, WorldArgs};

use clap::Parser;

/// Runs the command line `args`; returns the exit status (2 for bad input).
pub fn main_with_args<I, T>(args: I) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let args = match WorldArgs::try_parse_from(args) {
        Ok(a) => a,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    let setup = match world::Setup::new(&args) {
        Ok(s) => s,
        Err(msg) => {
            eprintln!("sim-world: error: {msg}");
            return 2;
        }
    };
    coverage_zenoh::exit_status(
        "sim-world",
        coverage_zenoh::block_on(world::run(setup)),
        |_| false,
    )
}
