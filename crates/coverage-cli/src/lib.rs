//! What every process of the swarm shares, and nothing that talks to the
//! network: the ranges of the numeric flags ([`flags`]), Zenoh's usual
//! flags as a struct ([`ZenohArgs`]; `coverage-zenoh` turns them into a
//! session), the scenario file ([`read_scenario`]), why a process stops
//! and the one exit-code scheme ([`ProcessError`]), the watch on the
//! launcher ([`launcher_gone`]) and the one `main` helper ([`run_main`]).
//!
//! The offline commands (`swarm snapshot`, `compare`, `faultsim`,
//! `replay`) use this crate and never link a Zenoh type through it.

mod args;
mod clock;
mod error;
pub mod flags;
mod launcher;
mod main_helper;
mod scenario_file;
mod zenoh_args;

pub use args::ArgList;
pub use clock::Clock;
pub use error::{
    failed, ProcessError, EXIT_BAD_INPUT, EXIT_FAILURE, INTERRUPTED_STATUS, TERMINATED_STATUS,
};
pub use launcher::{launcher_gone, launcher_pid, LAUNCHER_GRACE, LAUNCHER_PID_ENV};
pub use main_helper::{exit_status, run_main};
pub use scenario_file::{parse_scenario, read_scenario, MAX_SCENARIO_BYTES};
pub use zenoh_args::{Transport, ZenohArgs, LOOPBACK_ROUTER};
