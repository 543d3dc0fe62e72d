//! The in-process closed loop and the metrics of a run.
//!
//! [`simulate`] runs one law on a scenario: each tick every robot's
//! [`coverage_robot::RobotBrain`] (the very code a `robot-node` runs)
//! computes its cell from the robots it needs to know, runs the law, and the
//! world's dynamics ([`coverage_dynamics::apply`]) integrate the commands.
//! Robots are independent within a tick, so the per-robot work runs in
//! parallel (rayon) without changing a bit of the result.
//!
//! [`Metrics`] is the observer's bookkeeping (J, H, effort, safety
//! counters), shared with `sim-world` so that both write the same numbers.

mod known;
mod metrics;
mod observer;
mod simulate;
mod snapshot;

pub use known::gather_certified;
pub use metrics::{LawMetrics, Metrics, TickRow};
pub use observer::{min_pairwise_distance, Observer};
pub use simulate::{simulate, SimOptions, SimRun, StatusCounts, PARALLEL_THRESHOLD};
pub use snapshot::{Snapshot, SnapshotRobot};
