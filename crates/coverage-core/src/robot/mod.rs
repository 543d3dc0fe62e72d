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

mod density;
mod lockstep;
mod output;
pub mod plausible;
mod pose;
mod run;
mod step;
mod timing;
pub mod tuning;
mod watch;

#[cfg(test)]
mod tests;

use std::collections::BTreeMap;
use std::time::Duration;

use coverage_dynamics::Pose;
use coverage_scenario::Scenario;
use coverage_wire::{Message, Pattern, Topic};

pub use output::{RobotError, RobotNotice, RobotOutput};
pub use step::{status_code, STATUS_MISSING_DENSITY};
pub use timing::{Lockstep, Realtime, Timing};

use crate::io::{Input, Net, QueryId, Rejection};
use crate::time::Time;
use run::Robot;

/// What a robot is started with.
#[derive(Debug, Clone)]
pub struct RobotConfig {
    /// Its id, or `None` to ask the world for one (`--id auto`).
    pub id: Option<u32>,
    /// The scenario (the world runs the same).
    pub scenario: Scenario,
    /// Where it stands if it joins a running swarm (`--pose`); else its
    /// scenario pose, else the world places it.
    pub pose: Option<[f64; 3]>,
    /// Real time: how long after its pose the robot waits for its
    /// neighbours' positions, as a fraction of dt (see [`check_realtime_wait`]).
    pub realtime_wait: f64,
    /// Real time: the robot publishes its position every this many ticks
    /// (see [`check_position_every`] and [`tuning::POSITION_EVERY`]).
    pub position_every: u64,
    /// In one process with the world's core: where the world's observer
    /// left this tick's integrals (`None` over a network; see
    /// [`coverage_robot::IntegralsMemo`]).
    pub memo: Option<std::sync::Arc<coverage_robot::IntegralsMemo>>,
}

impl RobotConfig {
    /// Where robot `id` starts: `--pose`, else its scenario pose.
    pub fn initial_pose(&self, id: u32) -> Option<[f64; 3]> {
        self.pose
            .or_else(|| self.scenario.robots.initial.get(id as usize).copied())
    }

    fn realtime_wait_duration(&self) -> Duration {
        let w = self.realtime_wait.clamp(0.0, 1.0) * self.scenario.time.dt;
        Duration::try_from_secs_f64(w).unwrap_or(Duration::ZERO)
    }
}

/// `--realtime-wait` must be a fraction of dt strictly between 0 and 1.
///
/// # Errors
/// A message naming the flag and what is expected.
pub fn check_realtime_wait(w: f64) -> Result<(), String> {
    if w.is_finite() && w > 0.0 && w < 1.0 {
        Ok(())
    } else {
        Err(format!(
            "--realtime-wait {w}: must be a fraction of dt between 0 and 1 (exclusive)"
        ))
    }
}

/// `--position-every` must be a whole number of ticks from 1 to
/// [`tuning::MAX_POSITION_EVERY`].
///
/// # Errors
/// A message naming the flag and what is expected.
pub fn check_position_every(every: u64) -> Result<(), String> {
    if (1..=tuning::MAX_POSITION_EVERY).contains(&every) {
        Ok(())
    } else {
        Err(format!(
            "--position-every {every}: must be a whole number of ticks from 1 to {} (neighbours count a position for that many ticks)",
            tuning::MAX_POSITION_EVERY
        ))
    }
}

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
    pub fn handle(&mut self, now: Time, input: Input<'_>, out: &mut Vec<RobotOutput>) {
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
        let done = match &mut self.state {
            State::Running(robot) => Some(robot.handle(&mut cx, input).is_some()),
            _ => None,
        };
        match done {
            Some(true) => {
                cx.out.push(RobotOutput::Finished(Ok(())));
                self.state = State::Done;
            }
            Some(false) => {}
            None => {
                let state = std::mem::replace(&mut self.state, State::Done);
                self.state = step_state(&self.config, state, &mut cx, input);
            }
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
    pub fn handle_vec(&mut self, now: Time, input: Input<'_>) -> Vec<RobotOutput> {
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

    /// Its own cell as last computed, if it has computed one.
    pub fn cell(&self) -> Option<&coverage_geometry::Cell> {
        self.robot().map(|r| r.brain.cell())
    }

    /// The newest density version it holds.
    pub fn density_version(&self) -> u32 {
        self.robot()
            .map_or(self.config.scenario.density.latest_version(), |r| {
                r.density.latest_version()
            })
    }

    /// The density it holds.
    pub fn density(&self) -> &coverage_density::Density {
        self.robot()
            .map_or(&self.config.scenario.density, |r| &r.density)
    }

    /// The radius it watches.
    pub fn watch_radius(&self) -> Option<f64> {
        self.robot().map(|r| r.watch.radius)
    }

    /// The ids of the robots whose positions it holds.
    pub fn heard(&self) -> Vec<u32> {
        self.robot()
            .map(|r| r.positions.keys().copied().collect())
            .unwrap_or_default()
    }

    /// The ids the world's latest clock named as members (`None` before
    /// the first clock, or after losing the world): the only senders whose
    /// neighbours' messages it takes, and so the only ones worth a
    /// transport's attention.
    pub fn members(&self) -> Option<&[u32]> {
        self.robot()
            .filter(|r| r.members.tick.is_some())
            .map(|r| r.members.ids.as_slice())
    }

    /// Whether it follows lockstep (else real time).
    pub fn is_lockstep(&self) -> bool {
        self.robot().is_none_or(|r| r.timing.is_lockstep())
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

fn step_state(config: &RobotConfig, state: State, cx: &mut Ctx<'_>, input: Input<'_>) -> State {
    match state {
        State::New => match input {
            Input::Start => {
                cx.net(Net::Subscribe(Pattern::Exact(Topic::Clock)));
                cx.net(Net::Subscribe(Pattern::Exact(Topic::Density)));
                let deadline = cx.now + tuning::CLAIM_TIMEOUT;
                match config.id {
                    Some(id) => check(config, id, cx),
                    None => claim(cx, deadline),
                }
            }
            _ => State::New,
        },
        State::Claiming {
            deadline,
            query,
            retry,
        } => match input {
            Input::Reply { query: q, message } if Some(q) == query => match message {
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
                        waited: tuning::CLAIM_TIMEOUT,
                    })));
                    State::Done
                } else {
                    State::Claiming {
                        deadline,
                        query: None,
                        retry: Some(cx.now + tuning::CLAIM_RETRY),
                    }
                }
            }
            Input::Wake if retry.is_some_and(|t| t <= cx.now) => claim(cx, deadline),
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
fn claim(cx: &mut Ctx<'_>, deadline: Time) -> State {
    let query = cx.query_id();
    cx.net(Net::Query {
        query,
        target: Pattern::Exact(Topic::Claim),
        timeout: tuning::CLAIM_QUERY_TIMEOUT,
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
    robot.last_world = cx.now;
    robot.declare(cx);
    let query = cx.query_id();
    cx.net(Net::QueryToken {
        query,
        topic: Topic::Alive(id),
        timeout: tuning::QUERY_TIMEOUT,
    });
    State::Checking { robot, query }
}
