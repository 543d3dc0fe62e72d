//! The closed loop in one process.
//!
//! * [`simulate`] runs one law on a scenario: the world's core and every
//!   robot's core ([`coverage_core`], the very code of `sim-world` and
//!   `robot-node`) on an in-memory [`bus`] that routes like the Zenoh
//!   router, in lockstep, recorded by a [`coverage_runlog::RunLog`] as
//!   `sim-world` records its run. Large rounds run in parallel (rayon)
//!   without changing a bit of the result.
//!   [`InProcess`] is the same run stepped a tick at a time by its caller.
//! * [`faultsim`] runs the cores in real time on the bus with seeded faults
//!   and checks invariants at every tick.

pub mod bus;
pub mod faultsim;
mod in_process;
mod known;
mod memo;
mod simulate;
mod starts;

pub use bus::PARALLEL_NODES as PARALLEL_THRESHOLD;
pub use in_process::InProcess;
pub use known::gather_certified;
pub use memo::{IntegralsMemo, PARALLEL_RECORD};
pub use simulate::{simulate, SimOptions, SimRun};
pub use starts::{free_start, SplitMix64, StartSpacing};
