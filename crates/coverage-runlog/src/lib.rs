//! The record of a run, made outside the cores from what the world
//! reports: the swarm observed from outside at every tick ([`Observer`]:
//! every cell and its integrals, J and H, from the poses the world sent),
//! and [`RunLog`]: the metrics and time series, trails and snapshots,
//! poses, the robots' counters and the timing of the ticks. The in-process
//! run, `sim-world` and the report all use it, so that every driver
//! observes a run the same way and writes the same files.
//!
//! Pure: it takes the world's outputs as arguments and writes no file.

mod frame;
mod log;
mod metrics;
mod network;
mod observer;
mod snapshot;
mod status;
mod watch;

pub use frame::view_frame;
pub use log::{
    LogOptions, RunLog, LATE_TICKS_LISTED, RECOVERY_MARGIN, SNAPSHOT_FRACTIONS, TRAIL_TICKS,
};
pub use metrics::{LawMetrics, Metrics, TickRow, SAFETY_CHANGE};
pub use network::{NetFile, NetRobot};
pub use observer::{min_pairwise_distance, Observer, PARALLEL_THRESHOLD};
pub use snapshot::{Snapshot, SnapshotRobot};
pub use status::StatusCounts;
pub use watch::{Observation, WorldObserver};
