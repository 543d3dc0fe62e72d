//! The decentralized logic of the swarm as I/O-free state machines, in the
//! "sans-IO" shape of quinn-proto, rustls or str0m.
//!
//! * [`RobotNode`]: one robot. [`RobotNode::handle`] takes an [`Input`]
//!   (a decoded message and the [`coverage_wire::Topic`] it came on, a query
//!   reply, a timer that fired) and the time, and appends [`RobotOutput`]s:
//!   network actions ([`Net`]: puts, subscriptions to cells, key
//!   declarations, queries, replies), "wake me at t", notices and
//!   "finished".
//! * [`WorldCore`]: the world, the same way: the clock, physics, joins and
//!   failures, id claims, density updates, and a report of each tick it
//!   began and stepped for whoever records the run (who observes the swarm
//!   from it, outside the core: `coverage-runlog`).
//!
//! Time is an argument ([`Time`]); nothing here reads a clock, owns a
//! channel, holds a lock, runs a thread or knows Zenoh. Lockstep and real
//! time are two policies, each owning its state (the robot's pacing in
//! `robot::lockstep` and `robot::realtime`, the world's clock: [`Clocking`]).
//! Each core is built of parts that own their data. The Zenoh drivers
//! (`robot-node`, `sim-world`), the in-process simulation and the fault
//! simulator (`coverage-sim`) all run these same cores.

mod io;
pub mod robot;
#[cfg(test)]
mod testing;
mod time;
pub mod world;

pub use io::{Input, Net, Payload, QueryId, Rejection};
pub use robot::{RobotConfig, RobotError, RobotNode, RobotNotice, RobotOutput, Tuning};
pub use time::Time;
pub use world::{
    Applied, Clocking, Failure, LockstepClock, RealtimeClock, RobotRecord, TickState, TickStep,
    WorldConfig, WorldCore, WorldEnd, WorldNotice, WorldOutput, FINISHED_GAP, FINISHED_REPEATS,
    FIRST_TICK_WAIT, START_TICKS,
};
