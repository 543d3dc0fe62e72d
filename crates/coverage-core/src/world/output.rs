//! What the world core reports besides network actions: the tick it began
//! (the poses it sent), the commands it applied, notices, and the end of
//! the run.

use std::time::Duration;

use coverage_density::{Density, DensityUpdate};
use coverage_dynamics::Pose;
use coverage_wire::CommandMsg;

use crate::io::Net;
use crate::time::Time;

/// One output of [`crate::WorldCore::handle`].
#[derive(Debug, Clone)]
#[non_exhaustive]
pub enum WorldOutput {
    /// A network action.
    Net(Net),
    /// Call `handle(Input::Wake)` at this time: replaces the previous
    /// request, emitted only when it changes; [`Time::NEVER`] cancels it.
    WakeAt(Time),
    /// Something worth a line in the world's log.
    Notice(WorldNotice),
    /// A tick began: the members and the poses they were sent (after the
    /// poses' puts). Whoever records the run observes the swarm from it.
    Began(Box<TickState>),
    /// The commands of a tick, as applied.
    Stepped(Box<TickStep>),
    /// A density update was scheduled (an operator's edit), at run time
    /// `t`.
    Scheduled {
        /// The run time of the tick it was scheduled at (s).
        t: f64,
        /// The update.
        update: DensityUpdate,
    },
    /// The run is over: what the world knows at its end. The last clock
    /// still goes out twice more, 20 ms apart ([`crate::WorldCore::is_done`]).
    Finished(Box<WorldEnd>),
}

/// The swarm at the start of tick `k`, as its poses went out.
#[derive(Debug, Clone, PartialEq)]
pub struct TickState {
    /// Tick.
    pub k: u64,
    /// Ticks in the run (the last state is tick `steps`).
    pub steps: u64,
    /// `t_k = k · dt`.
    pub t: f64,
    /// The members, ascending.
    pub ids: Vec<u32>,
    /// Their poses.
    pub poses: Vec<Pose>,
    /// The density version in force at `t`.
    pub density_version: u32,
    /// `Σ dt ‖u‖²` of the commands applied so far.
    pub effort_total: f64,
    /// Each member's last command's status and density version (0, 0
    /// before its first command).
    pub last: Vec<(u8, u32)>,
}

/// One member's command for a tick, as the world applied it.
#[derive(Debug, Clone, PartialEq)]
pub struct Applied {
    /// The robot.
    pub id: u32,
    /// The command applied: the tick's own, or (real time) the last one
    /// within `--hold-ticks`; `None`: no motion.
    pub command: Option<CommandMsg>,
    /// Whether it is the tick's own command.
    pub on_time: bool,
}

/// The commands of tick `k`, applied.
#[derive(Debug, Clone, PartialEq)]
pub struct TickStep {
    /// Tick.
    pub k: u64,
    /// `t_k`.
    pub t: f64,
    /// Every member's, ascending by id.
    pub applied: Vec<Applied>,
    /// `Σ_i ‖u_i‖²` asked for.
    pub effort: f64,
    /// `Σ_i ‖ṗ_i‖²` of the controlled points after the limits.
    pub effort_applied: f64,
    /// From the poses going out to the last command in (when every member
    /// answered).
    pub latency: Option<Duration>,
    /// Members without the tick's own command.
    pub late: usize,
    /// The members as the step ended.
    pub members: usize,
    /// Whether a lost robot was still listed by a survivor.
    pub failures_pending: bool,
}

impl TickStep {
    /// How far the cells the members computed themselves for the tick are
    /// from tiling an arena of `area` (the relative gap between the sum of
    /// their areas and the arena's), once every failure is detected and if
    /// every member answered the tick; `None` otherwise.
    pub fn partition_gap(&self, area: f64) -> Option<f64> {
        if self.failures_pending {
            return None;
        }
        let areas: Vec<f64> = self
            .applied
            .iter()
            .filter(|a| a.on_time)
            .filter_map(|a| a.command.as_ref())
            .filter(|c| c.tick == self.k)
            .map(|c| c.cell_area)
            .collect();
        if areas.len() == self.members && !areas.is_empty() {
            let total: f64 = areas.iter().sum();
            Some((total - area).abs() / area)
        } else {
            None
        }
    }
}

/// A robot lost during the run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Failure {
    /// The robot.
    pub id: u32,
    /// Run time at which the world saw its liveliness go (s): the time of
    /// the tick last begun.
    pub killed_at: f64,
    /// When the last surviving neighbour stopped listing it, or it rejoined
    /// (s).
    pub detected_at: Option<f64>,
}

/// A member at the end of the run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RobotRecord {
    /// The robot.
    pub id: u32,
    /// The tick it joined at (0 for the start).
    pub joined_at: u64,
}

/// What the world knows once the run is over.
#[derive(Debug, Clone)]
pub struct WorldEnd {
    /// The members at the end.
    pub members: Vec<RobotRecord>,
    /// The robots lost.
    pub failures: Vec<Failure>,
    /// The density as it ended, operator edits included.
    pub density: Density,
    /// From tick 0's poses to the end.
    pub tick_wall: Duration,
    /// Messages dropped after decoding, by reason (see [`Rejection`]).
    ///
    /// [`Rejection`]: crate::Rejection
    pub rejected: std::collections::BTreeMap<crate::Rejection, u64>,
}

/// Things worth a line in the world's log.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum WorldNotice {
    /// An id was granted to a robot started with `--id auto`.
    Granted(u32),
    /// Fewer robots than expected came in time.
    StartedShort {
        /// Robots present.
        present: usize,
        /// Robots expected.
        expected: usize,
        /// The start timeout.
        waited: Duration,
    },
    /// A robot joined a running swarm.
    Joined {
        /// The robot.
        id: u32,
        /// At tick.
        tick: u64,
    },
    /// A robot's liveliness token went.
    Gone(u32),
    /// A member that answered no tick for the member timeout was dropped
    /// (its token may live on: it says hello to take part again).
    Dropped {
        /// The robot.
        id: u32,
        /// The tick it was dropped at.
        tick: u64,
    },
    /// Lockstep: a robot did not answer in time.
    NoAnswer {
        /// The robot.
        id: u32,
        /// The tick.
        tick: u64,
    },
    /// A newer edit replaces one not yet scheduled.
    EditReplaced,
    /// An operator's edit did not validate.
    EditRefused(String),
    /// An edit became a density update.
    Scheduled {
        /// Its version.
        version: u32,
        /// How many bumps.
        bumps: usize,
        /// When it starts (s).
        start: f64,
        /// Its transition (s).
        duration: f64,
    },
}

impl std::fmt::Display for WorldNotice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            WorldNotice::Granted(id) => {
                write!(f, "granted id {id} to a robot started with --id auto")
            }
            WorldNotice::StartedShort {
                present,
                expected,
                waited,
            } => write!(
                f,
                "only {present} of {expected} robots came within {:.0} s; starting with them",
                waited.as_secs_f64()
            ),
            WorldNotice::Joined { id, tick } => write!(f, "robot {id} joins at tick {tick}"),
            WorldNotice::Gone(id) => write!(
                f,
                "robot {id} is gone (liveliness lost); it no longer takes part"
            ),
            WorldNotice::NoAnswer { id, tick } => write!(
                f,
                "robot {id} did not answer tick {tick} in time; treated as stopped, \
                 and not waited for until it answers"
            ),
            WorldNotice::Dropped { id, tick } => write!(
                f,
                "robot {id} dropped at tick {tick}: no command for {} s and {} ticks \
                 (it says hello to take part again)",
                super::MEMBER_TIMEOUT.as_secs_f64(),
                super::MEMBER_TIMEOUT_TICKS
            ),
            WorldNotice::EditReplaced => {
                write!(f, "a newer edit replaces the one not yet scheduled")
            }
            WorldNotice::EditRefused(e) => write!(f, "operator edit refused: {e}"),
            WorldNotice::Scheduled {
                version,
                bumps,
                start,
                duration,
            } => write!(
                f,
                "density version {version}: {bumps} bumps from t = {start:.3} s over {duration:.2} s"
            ),
        }
    }
}
