//! What a robot core asks of its driver besides network actions, and how
//! its run can end.

use std::time::Duration;

use crate::io::Net;
use crate::time::Time;

/// One output of [`crate::RobotNode::handle`].
// Nearly every output is a network action, most of them a command or a
// position: boxing the large variant would allocate once per message.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum RobotOutput {
    /// A network action.
    Net(Net),
    /// Call `handle(Input::Wake)` at this time: replaces the previous
    /// request, emitted only when it changes; [`Time::NEVER`] cancels it.
    WakeAt(Time),
    /// Something a person running the robot may want to read.
    Notice(RobotNotice),
    /// The robot is done: the world said the run is over (`Ok`), or it
    /// cannot go on.
    Finished(Result<(), RobotError>),
}

/// Things worth a line in the robot's log.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum RobotNotice {
    /// The world granted this id (`--id auto`).
    Granted(u32),
    /// Nothing from the world for `after`; the robot commands no motion.
    WorldLost {
        /// How long it was silent.
        after: Duration,
        /// The last tick heard.
        tick: u64,
    },
    /// Lockstep: some watched cells still lack robots the counts announced.
    StillMissing {
        /// The tick.
        tick: u64,
        /// How many cells are short.
        cells: usize,
        /// How long the robot waited.
        after: Duration,
    },
    /// A density update that did not validate.
    DensityRefused {
        /// Its version.
        version: u32,
        /// Why.
        reason: String,
    },
    /// The pose names a density version the robot could not get; it
    /// commands no motion for the tick.
    DensityBehind {
        /// The version the pose names.
        want: u32,
        /// The newest one held.
        have: u32,
    },
}

impl std::fmt::Display for RobotNotice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RobotNotice::Granted(id) => write!(f, "the world granted id {id}"),
            RobotNotice::WorldLost { after, tick } => write!(
                f,
                "no word from the world for {:.1} s after tick {tick}; commanding no motion until it returns",
                after.as_secs_f64()
            ),
            RobotNotice::StillMissing { tick, cells, after } => write!(
                f,
                "tick {tick}: still missing robots in {cells} cells after {after:?}; going on"
            ),
            RobotNotice::DensityRefused { version, reason } => {
                write!(f, "density update {version} refused: {reason}")
            }
            RobotNotice::DensityBehind { want, have } => write!(
                f,
                "the pose asks for density version {want}, the world gave up to {have}; commanding no motion this tick"
            ),
        }
    }
}

/// Why a robot cannot go on.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum RobotError {
    /// `--id auto` and no world granted an id in time.
    #[error("--id auto: no world granted an id for {} s; is sim-world running with the same --prefix and reachable?", .waited.as_secs())]
    NoWorld {
        /// How long the robot asked.
        waited: Duration,
    },
    /// Another running robot holds this id's liveliness token.
    #[error("id {0} is already taken by another running robot-node; refusing to start (choose another --id)")]
    DuplicateId(u32),
}

impl RobotError {
    /// Whether the error is the user's input (exit status 2), like a bad
    /// flag: a taken id is.
    pub fn is_bad_input(&self) -> bool {
        matches!(self, RobotError::DuplicateId(_))
    }
}
