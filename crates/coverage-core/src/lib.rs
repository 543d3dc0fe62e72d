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
//!   failures, id claims, density updates, and one observation per tick for
//!   whoever records the run.
//!
//! Time is an argument ([`Time`]); nothing here reads a clock, owns a
//! channel or knows Zenoh. Lockstep and real time are two policy types
//! ([`Timing`] for the robot, [`Clocking`] for the world). The Zenoh drivers
//! (`robot-node`, `sim-world`), the in-process simulation and the fault
//! simulator (`coverage-sim`) all run these same cores.

mod io;
pub mod robot;
#[cfg(test)]
mod testing;
mod time;
pub mod world;

pub use io::{Input, Net, QueryId, Rejection};
pub use robot::{
    check_position_every, check_realtime_wait, RobotConfig, RobotError, RobotNode, RobotNotice,
    RobotOutput, Timing,
};
pub use time::Time;
pub use world::{
    view_frame, Applied, Clocking, Failure, LockstepClock, Observer, RealtimeClock, RobotRecord,
    TickState, TickStep, WorldConfig, WorldCore, WorldEnd, WorldError, WorldNotice, WorldOutput,
    FIRST_TICK_WAIT, START_TICKS,
};
