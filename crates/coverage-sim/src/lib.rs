//! The closed loop in one process, and the record of a run.
//!
//! * [`simulate`] runs one law on a scenario: the world's core and every
//!   robot's core ([`coverage_core`], the very code of `sim-world` and
//!   `robot-node`) on an in-memory [`bus`] that routes like the Zenoh
//!   router, in lockstep. Large rounds run in parallel (rayon) without
//!   changing a bit of the result.
//! * [`RunLog`] is the record of a run made from the world's observations:
//!   metrics and time series, trails and snapshots, poses, counters. The
//!   in-process run and `sim-world` both fill it, so they write the same
//!   files.
//! * [`faultsim`] runs the cores in real time on the bus with seeded faults
//!   and checks invariants at every tick.

pub mod bus;
pub mod faultsim;
mod known;
mod log;
mod metrics;
mod simulate;
mod snapshot;
mod starts;

pub use bus::PARALLEL_NODES as PARALLEL_THRESHOLD;
pub use coverage_core::world::{min_pairwise_distance, Observer};
pub use known::gather_certified;
pub use log::{LogOptions, NetFile, RunLog, RECOVERY_MARGIN, SNAPSHOT_FRACTIONS, TRAIL_TICKS};
pub use metrics::{LawMetrics, Metrics, TickRow};
pub use simulate::{simulate, SimOptions, SimRun, StatusCounts};
pub use snapshot::{Snapshot, SnapshotRobot};
pub use starts::{free_start, SplitMix64, StartSpacing};
