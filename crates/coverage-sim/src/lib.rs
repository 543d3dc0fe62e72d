//! The closed loop in one process.
//!
//! * [`simulate`] runs one law on a scenario: the world's core and every
//!   robot's core ([`coverage_core`], the very code of `sim-world` and
//!   `robot-node`) on an in-memory [`bus`] that routes like the Zenoh
//!   router, in lockstep, recorded by a [`coverage_runlog::RunLog`] as
//!   `sim-world` records its run. Large rounds run in parallel (rayon)
//!   without changing a bit of the result.
//! * [`faultsim`] runs the cores in real time on the bus with seeded faults
//!   and checks invariants at every tick.

pub mod bus;
pub mod faultsim;
mod known;
mod memo;
mod simulate;
mod starts;

pub use bus::PARALLEL_NODES as PARALLEL_THRESHOLD;
pub use known::gather_certified;
pub use memo::{IntegralsMemo, PARALLEL_RECORD};
pub use simulate::{simulate, SimOptions, SimRun};
pub use starts::{free_start, SplitMix64, StartSpacing};
