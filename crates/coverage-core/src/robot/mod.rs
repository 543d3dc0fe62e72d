//! One robot as a state machine: [`RobotNode::handle`] takes an input and
//! the time, and says what to send, what to listen to, and when to be
//! woken. The same core runs in a `robot-node` process (driven by Zenoh),
//! in the in-process simulation and in the fault simulator.
//!
//! A robot's life: [`Input::Start`] → (with `--id auto`, claim an id from
//! the world) → subscribe and check that no running robot holds its id →
//! hello and liveliness token → each tick: pose → position to its
//! neighbourhood → its cell once it can certify it (lockstep: once it has
//! heard every robot the tick's counts announce) → integrals → (Lee–Neumann:
//! `w` exchange) → command. See PROTOCOL.md.
//!
//! The robot is built of parts that own their data, each with its own
//! tests: the link to the world ([`world_link`]), the neighbourhood
//! ([`neighbourhood`]: positions, the watch, the members, who was heard),
//! the density ([`density`]), the timers ([`timers`]), the queries in
//! flight ([`queries`]) and the pacing policy ([`pace`]: [`lockstep`] or
//! [`realtime`], which answers the questions whose answers differ). The
//! robot itself only routes between them ([`robot`], [`gather`], [`pose`],
//! [`step`]).

mod config;
mod density;
mod gather;
mod lockstep;
mod neighbourhood;
mod output;
mod pace;
mod physics;
pub mod plausible;
mod pose;
mod queries;
mod realtime;
#[allow(clippy::module_inception)]
mod robot;
mod step;
mod tick_counts;
mod timers;
mod watch;
mod world_link;

#[cfg(test)]
mod tests;

use std::collections::BTreeMap;

use coverage_dynamics::Pose;
use coverage_wire::{Message, Pattern, Topic};

pub use config::{Range, RobotConfig, Tuning, MAX_POSITION_EVERY, POSITION_EVERY, REALTIME_WAIT};
pub use output::{RobotError, RobotNotice, RobotOutput};
pub use realtime::last_due;
pub use step::{status_code, STATUS_MISSING_DENSITY};

use crate::io::{Input, Net, QueryId, Rejection};
use crate::time::Time;
use robot::Robot;

/// A deliberate bug, for the fault simulator's test that shows it catches
/// bugs (feature `planted-bugs` only).
#[cfg(feature = "planted-bugs")]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum PlantedBug {
    /// Real time: a neighbour's position never goes stale, so a dead robot
    /// is never dropped.
    NeverForget,
    /// The robot computes with the density one tick ahead, so it applies an
    /// update one tick early.
    EarlyDensity,
}

/// The robot's life cycle.
#[derive(Debug)]
enum State {
    /// Not started.
    New,
    /// `--id auto`: asking the world for an id.
    Claiming {
        deadline: Time,
        query: Option<QueryId>,
        retry: Option<Time>,
    },
    /// Asking whether another robot holds the id.
    Checking { robot: Box<Robot>, query: QueryId },
    /// Announced: taking part.
    Running(Box<Robot>),
    /// Over.
    Done,
}

/// What one `handle` call has to work with: the time, the outputs so far,
/// and the robot's counters.
pub(crate) struct Ctx<'a> {
    pub now: Time,
    out: &'a mut Vec<RobotOutput>,
    next_query: &'a mut u64,
    rejected: &'a mut BTreeMap<Rejection, u64>,
}

impl Ctx<'_> {
    pub fn net(&mut self, n: Net) {
        self.out.push(RobotOutput::Net(n));
    }

    /// Where a batch of network actions goes.
    pub fn nets(&mut self) -> Nets<'_> {
        Nets(self.out)
    }

    pub fn notice(&mut self, n: RobotNotice) {
        self.out.push(RobotOutput::Notice(n));
    }

    pub fn query_id(&mut self) -> QueryId {
        *self.next_query += 1;
        QueryId(*self.next_query)
    }

    pub fn reject(&mut self, why: Rejection) {
        *self.rejected.entry(why).or_default() += 1;
    }

    pub fn rejected_total(&self) -> u64 {
        self.rejected.values().sum()
    }

    pub fn rejections(&self) -> coverage_wire::Rejections {
        Rejection::tally(self.rejected)
    }
}

/// The robot's outputs, taking network actions.
pub(crate) struct Nets<'a>(&'a mut Vec<RobotOutput>);

impl Extend<Net> for Nets<'_> {
    fn extend<I: IntoIterator<Item = Net>>(&mut self, nets: I) {
        self.0.extend(nets.into_iter().map(RobotOutput::Net));
    }
}

/// One robot's protocol logic, without I/O.
#[derive(Debug)]
pub struct RobotNode {
    config: RobotConfig,
    #[cfg(feature = "planted-bugs")]
    bug: Option<PlantedBug>,
    state: State,
    next_query: u64,
    rejected: BTreeMap<Rejection, u64>,
    /// The wake-up last asked for.
    wake: Option<Time>,
}

impl RobotNode {
    /// A robot that has not started yet.
    pub fn new(config: RobotConfig) -> Self {
        Self {
            config,
            #[cfg(feature = "planted-bugs")]
            bug: None,
            state: State::New,
            next_query: 0,
            rejected: BTreeMap::new(),
            wake: None,
        }
    }

    /// Handles one input at time `now`, appending what to do to `out`.
    pub fn handle(&mut self, now: Time, input: Input, out: &mut Vec<RobotOutput>) {
        if matches!(input, Input::Wake) {
            self.wake = None; // the driver's timer is spent
        }
        let mut cx = Ctx {
            now,
            out,
            next_query: &mut self.next_query,
            rejected: &mut self.rejected,
        };
        // The common case, a running robot, in place.
        if let State::Running(robot) = &mut self.state {
            if robot.handle(&mut cx, input).is_some() {
                cx.out.push(RobotOutput::Finished(Ok(())));
                self.state = State::Done;
            }
        } else {
            let state = std::mem::replace(&mut self.state, State::Done);
            self.state = step_state(&self.config, state, &mut cx, input);
        }
        #[cfg(feature = "planted-bugs")]
        if let State::Checking { robot, .. } | State::Running(robot) = &mut self.state {
            robot.bug = self.bug;
        }
        let wake = match &self.state {
            State::Claiming {
                deadline, retry, ..
            } => retry.or(Some(*deadline)),
            State::Running(r) | State::Checking { robot: r, .. } => r.next_wake(),
            State::New | State::Done => None,
        };
        if wake != self.wake {
            out.push(RobotOutput::WakeAt(wake.unwrap_or(Time::NEVER)));
        }
        self.wake = wake;
    }

    /// Plants a deliberate bug (before [`Input::Start`]).
    #[cfg(feature = "planted-bugs")]
    pub fn plant(&mut self, bug: PlantedBug) {
        self.bug = Some(bug);
    }

    /// [`RobotNode::handle`], returning the outputs (for tests and simple
    /// drivers).
    pub fn handle_vec(&mut self, now: Time, input: Input) -> Vec<RobotOutput> {
        let mut out = Vec::new();
        self.handle(now, input, &mut out);
        out
    }

    /// The robot's id, once it has one.
    pub fn id(&self) -> Option<u32> {
        match &self.state {
            State::Checking { robot, .. } | State::Running(robot) => Some(robot.id),
            _ => self.config.id,
        }
    }

    /// Whether the robot is done.
    pub fn is_finished(&self) -> bool {
        matches!(self.state, State::Done)
    }

    /// The tick of the pose it holds (none before the first pose, or after
    /// losing the world).
    pub fn tick(&self) -> Option<u64> {
        self.robot().and_then(Robot::tick)
    }

    /// The pose it holds.
    pub fn pose(&self) -> Option<Pose> {
        self.robot()
            .and_then(|r| r.pose)
            .map(|(p, _)| Pose::from_array(p.pose))
    }

    /// The tuning it runs with.
    pub fn tuning(&self) -> &Tuning {
        &self.config.tuning
    }

    /// Its own cell as last computed, if it has computed one.
    pub fn cell(&self) -> Option<&coverage_geometry::Cell> {
        self.robot().map(|r| r.brain.cell())
    }

    /// The newest density version it holds.
    pub fn density_version(&self) -> u32 {
        self.robot()
            .map_or(self.config.scenario.density.latest_version(), |r| {
                r.density.version()
            })
    }

    /// The density it holds.
    pub fn density(&self) -> &coverage_density::Density {
        self.robot()
            .map_or(&self.config.scenario.density, |r| r.density.held())
    }

    /// The radius it watches.
    pub fn watch_radius(&self) -> Option<f64> {
        self.robot().map(|r| r.hood.watch.radius)
    }

    /// The ids of the robots whose positions it holds.
    pub fn heard(&self) -> Vec<u32> {
        self.robot()
            .map(|r| r.hood.ids().collect())
            .unwrap_or_default()
    }

    /// The ids the world's latest clock named as members (`None` before
    /// the first clock, or after losing the world): the only senders whose
    /// neighbours' messages it takes, and so the only ones worth a
    /// transport's attention.
    pub fn members(&self) -> Option<&[u32]> {
        self.robot().and_then(|r| r.hood.members())
    }

    /// The pacing it follows, as the world's clock names it: `lockstep`
    /// (also before the first clock: the cautious one, which waits for
    /// everyone) or `realtime`.
    pub fn pacing(&self) -> &'static str {
        self.robot().map_or("lockstep", |r| r.pace.name())
    }

    /// Messages it dropped after decoding, by reason.
    pub fn rejected(&self) -> &BTreeMap<Rejection, u64> {
        &self.rejected
    }

    fn robot(&self) -> Option<&Robot> {
        match &self.state {
            State::Checking { robot, .. } | State::Running(robot) => Some(robot),
            _ => None,
        }
    }
}

fn step_state(config: &RobotConfig, state: State, cx: &mut Ctx<'_>, input: Input) -> State {
    match state {
        State::New => match input {
            Input::Start => {
                cx.net(Net::Subscribe(Pattern::Exact(Topic::Clock)));
                cx.net(Net::Subscribe(Pattern::Exact(Topic::Density)));
                let deadline = cx.now + config.tuning.claim_timeout;
                match config.id {
                    Some(id) => check(config, id, cx),
                    None => claim(config, cx, deadline),
                }
            }
            _ => State::New,
        },
        State::Claiming {
            deadline,
            query,
            retry,
        } => match input {
            Input::Reply { query: q, message } if Some(q) == query => match &*message.message() {
                Message::Claim(c) => {
                    cx.notice(RobotNotice::Granted(c.id));
                    check(config, c.id, cx)
                }
                _ => {
                    cx.reject(Rejection::WrongKey);
                    State::Claiming {
                        deadline,
                        query,
                        retry,
                    }
                }
            },
            Input::QueryDone { query: q } if Some(q) == query => {
                if cx.now >= deadline {
                    cx.out.push(RobotOutput::Finished(Err(RobotError::NoWorld {
                        waited: config.tuning.claim_timeout,
                    })));
                    State::Done
                } else {
                    State::Claiming {
                        deadline,
                        query: None,
                        retry: Some(cx.now + config.tuning.claim_retry),
                    }
                }
            }
            Input::Wake if retry.is_some_and(|t| t <= cx.now) => claim(config, cx, deadline),
            _ => State::Claiming {
                deadline,
                query,
                retry,
            },
        },
        State::Checking { mut robot, query } => match input {
            Input::TokenFound { query: q } if q == query => {
                cx.out
                    .push(RobotOutput::Finished(Err(RobotError::DuplicateId(
                        robot.id,
                    ))));
                State::Done
            }
            Input::QueryDone { query: q } if q == query => {
                // Nobody holds the id: announce.
                robot.hello(cx);
                cx.net(Net::DeclareToken(Topic::Alive(robot.id)));
                State::Running(robot)
            }
            other => {
                if robot.handle(cx, other).is_some() {
                    cx.out.push(RobotOutput::Finished(Ok(())));
                    return State::Done;
                }
                State::Checking { robot, query }
            }
        },
        State::Running(mut robot) => {
            if robot.handle(cx, input).is_some() {
                cx.out.push(RobotOutput::Finished(Ok(())));
                return State::Done;
            }
            State::Running(robot)
        }
        State::Done => State::Done,
    }
}

/// Asks the world for an id.
fn claim(config: &RobotConfig, cx: &mut Ctx<'_>, deadline: Time) -> State {
    let query = cx.query_id();
    cx.net(Net::Query {
        query,
        target: Pattern::Exact(Topic::Claim),
        timeout: config.tuning.claim_query_timeout,
    });
    State::Claiming {
        deadline,
        query: Some(query),
        retry: None,
    }
}

/// Subscribes around the robot's start and asks whether its id is taken.
fn check(config: &RobotConfig, id: u32, cx: &mut Ctx<'_>) -> State {
    let mut robot = Box::new(Robot::new(id, config));
    robot.heard_world(cx.now);
    robot.declare(cx);
    let query = cx.query_id();
    cx.net(Net::QueryToken {
        query,
        topic: Topic::Alive(id),
        timeout: config.tuning.query_timeout,
    });
    State::Checking { robot, query }
}
