//! One robot's brain: from the positions it knows to the command it sends.
//!
//! The same [`RobotBrain`] runs inside the in-process simulation and inside
//! each `robot-node` process, so that a lockstep run over the network and an
//! in-process run compute bit-identical commands. A step has two phases:
//!
//! 1. [`RobotBrain::observe`]: project the known positions onto the arena,
//!    compute the cell (and say whether it is certified by what the robot
//!    knows), then its integrals at time `t`.
//! 2. [`RobotBrain::decide`]: run the law (with the neighbours' `w_j` for
//!    Lee–Neumann, exchanged between the two phases) and turn `u` into the
//!    command for the robot's dynamics (`(v, ω)` before limits for a
//!    unicycle; the world enforces the limits). A driver may inject an
//!    [`ExternalLaw`] (a law written in Python) that sees the robot's
//!    [`LocalView`] and gives the command instead.

mod brain;
mod external;
mod source;

pub use brain::{Decision, Observation, RobotBrain};
pub use external::{needs_derivatives, ExternalCommand, ExternalLaw, LocalView};
pub use source::IntegralsSource;
