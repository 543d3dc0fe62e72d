//! The world as a state machine: [`WorldCore::handle`] takes an input and
//! the time, and says what to publish, when to be woken, and what it
//! observed. The same core runs in the `sim-world` process (driven by
//! Zenoh) and in the in-process simulation and fault simulator.
//!
//! Each tick `k` it admits the robots that said hello, schedules a pending
//! operator edit, publishes the clock and every member's own pose, and
//! observes the swarm from outside ([`WorldOutput::Observed`]). Then, in
//! lockstep, it waits until every member has answered tick `k` (or
//! `tick_timeout`), applies the commands within the actuator limits and
//! integrates; in real time it applies, at tick `k + 1`, the commands that
//! arrived, reusing a late robot's last one for `hold_ticks` ticks.

mod clocking;
mod edits;
mod frame;
mod members;
mod observer;
mod output;
mod tick;

#[cfg(test)]
mod tests;

use std::collections::{BTreeMap, BTreeSet};
use std::time::Duration;

use coverage_dynamics::Pose;
use coverage_robot::IntegralsMemo;
use coverage_scenario::Scenario;
use coverage_wire::{CommandMsg, EditMsg, HelloMsg, NeighbourGrid, Pattern, Topic};
use std::sync::Arc;

pub use clocking::{Clocking, LockstepClock, RealtimeClock, FIRST_TICK_WAIT, START_TICKS};
pub use frame::view_frame;
pub use observer::{min_pairwise_distance, Observer, PARALLEL_THRESHOLD};
pub use output::{
    Applied, Failure, RobotRecord, TickState, TickStep, WorldEnd, WorldError, WorldNotice,
    WorldOutput,
};

use crate::io::{Input, Net, Rejection};
use crate::time::Time;

/// An edit takes effect at the earliest this many ticks after the tick at
/// which the world schedules it, so every robot has it before it starts.
pub const EDIT_LEAD_TICKS: f64 = 2.0;

/// What the world is started with.
#[derive(Debug, Clone)]
pub struct WorldConfig {
    /// The scenario.
    pub scenario: Scenario,
    /// Robots to wait for before tick 0 (default: the scenario's).
    pub expect: Option<usize>,
    /// How long to wait for them; then the run starts with those present.
    pub start_timeout: Duration,
    /// Lockstep or real time.
    pub clocking: Clocking,
    /// In one process with the robots' cores: the memo where the world's
    /// observer leaves each cell's integrals for the robot that owns it
    /// (`None` over a network).
    pub memo: Option<Arc<IntegralsMemo>>,
}

/// One robot taking part.
#[derive(Debug, Clone)]
struct Member {
    pose: Pose,
    joined_at: u64,
}

/// Where the world is.
#[derive(Debug, Clone, PartialEq)]
enum Phase {
    New,
    /// Waiting for the expected robots until the time given.
    Starting(Time),
    /// Tick `k` begins at the time given.
    Before {
        tick: u64,
        at: Time,
    },
    /// Tick `k`'s poses are out; waiting for the commands until the
    /// deadline (lockstep: every tick; real time: the start ticks, before
    /// the fixed rate).
    Awaiting {
        tick: u64,
        deadline: Time,
    },
    Done,
}

/// The world's protocol logic and physics, without I/O.
#[derive(Debug)]
pub struct WorldCore {
    scenario: Scenario,
    expect: usize,
    start_timeout: Duration,
    clocking: Clocking,
    grid: NeighbourGrid,
    members: BTreeMap<u32, Member>,
    hellos: BTreeMap<u32, HelloMsg>,
    alive: BTreeSet<u32>,
    /// Ids handed out to `--id auto` robots (each once).
    /// Ids granted to `--id auto` robots, with when: released when the
    /// robot's token goes, or after `members::CLAIM_TTL` if it never showed one.
    claimed: BTreeMap<u32, Time>,
    /// Each member's latest command.
    commands: BTreeMap<u32, CommandMsg>,
    /// The members of the tick under way, as it began.
    tick_ids: Vec<u32>,
    /// Lockstep: how many members have answered the tick under way.
    answers: usize,
    /// When the tick's poses went out.
    sent: Time,
    failures: Vec<Failure>,
    /// The run's time and J as last observed.
    run_time: f64,
    last_j: f64,
    /// The operator's latest edit not yet scheduled (edits arriving while
    /// one is pending replace it: only the newest wish matters).
    pending_edit: Option<EditMsg>,
    effort_total: f64,
    observer: Observer,
    phase: Phase,
    /// When tick 0 began.
    started: Time,
    rejected: BTreeMap<Rejection, u64>,
    wake: Option<Time>,
    /// Observe a tick after its poses went out (see
    /// [`WorldCore::observe_after_poses`]).
    observe_after_poses: bool,
    /// A tick whose poses are out and whose observation is still to make,
    /// with the poses it is of.
    unobserved: Option<(u64, Vec<Pose>)>,
}

impl WorldCore {
    /// A world that has not started.
    pub fn new(config: WorldConfig) -> Self {
        let s = &config.scenario;
        Self {
            expect: config.expect.unwrap_or(s.robot_count()),
            start_timeout: config.start_timeout,
            clocking: config.clocking,
            grid: NeighbourGrid::for_arena(s.arena.x, s.arena.y, s.robot_count()),
            // The world's figures need only the costs, unless robots of
            // this process take the integrals from it.
            observer: Observer::new(s.rect(), s.quadrature_settings())
                .with_free_space(s.free_space())
                .costs_only(true)
                .share_integrals(config.memo.clone()),
            scenario: config.scenario,
            members: BTreeMap::new(),
            hellos: BTreeMap::new(),
            alive: BTreeSet::new(),
            claimed: BTreeMap::new(),
            commands: BTreeMap::new(),
            tick_ids: Vec::new(),
            answers: 0,
            sent: Time::ZERO,
            failures: Vec::new(),
            run_time: 0.0,
            last_j: 0.0,
            pending_edit: None,
            effort_total: 0.0,
            phase: Phase::New,
            started: Time::ZERO,
            rejected: BTreeMap::new(),
            wake: None,
            observe_after_poses: false,
            unobserved: None,
        }
    }

    /// Computes the observation's cells on rayon's pool for large swarms
    /// (see [`Observer::parallel`]); results are the same bits.
    pub fn parallel_observer(mut self, on: bool) -> Self {
        self.observer = self.observer.parallel(on);
        self
    }

    /// Makes each tick's observation (every cell and its integrals, which
    /// takes time at large N) only after the tick's poses are handed over:
    /// the core asks to be woken at once, and a driver that sends the
    /// poses before waking it lets the robots work while the world
    /// observes. The observation is the same; it is made at the latest
    /// before the tick ends. (`sim-world` does this; in one process the
    /// robots take their integrals from the observation, so it comes
    /// first.)
    pub fn observe_after_poses(mut self, on: bool) -> Self {
        self.observe_after_poses = on;
        self
    }

    /// Handles one input at time `now`, appending what to do to `out`.
    pub fn handle(&mut self, now: Time, input: Input<'_>, out: &mut Vec<WorldOutput>) {
        if matches!(input, Input::Wake) {
            self.wake = None;
        }
        match input {
            Input::Start if self.phase == Phase::New => self.start(now, out),
            Input::Message { topic, message } => self.on_message(now, topic, message, out),
            Input::Token { topic, alive } => self.on_token(now, topic, alive, out),
            Input::Query { query, topic } => self.on_query(now, query, topic, out),
            Input::Wake if self.catch_up(out) => self.on_wake(now, out),
            _ => {}
        }
        let wake = match self.phase {
            Phase::Starting(t)
            | Phase::Before { at: t, .. }
            | Phase::Awaiting { deadline: t, .. } => Some(t),
            Phase::New | Phase::Done => None,
        };
        let wake = if self.unobserved.is_some() {
            Some(now)
        } else {
            wake
        };
        if wake != self.wake {
            out.push(WorldOutput::WakeAt(wake.unwrap_or(Time::NEVER)));
        }
        self.wake = wake;
    }

    /// [`WorldCore::handle`], returning the outputs.
    pub fn handle_vec(&mut self, now: Time, input: Input<'_>) -> Vec<WorldOutput> {
        let mut out = Vec::new();
        self.handle(now, input, &mut out);
        out
    }

    fn start(&mut self, now: Time, out: &mut Vec<WorldOutput>) {
        for n in [
            Net::DeclareToken(Topic::WorldAlive),
            Net::Subscribe(Pattern::AllCommands),
            Net::Subscribe(Pattern::AllHellos),
            Net::Subscribe(Pattern::Exact(Topic::Edit)),
            Net::WatchTokens(Pattern::AllAlive),
            Net::Serve(Topic::Claim),
            Net::Serve(Topic::Density),
        ] {
            out.push(WorldOutput::Net(n));
        }
        self.phase = Phase::Starting(now + self.start_timeout);
        self.try_start(now, out);
    }

    fn on_wake(&mut self, now: Time, out: &mut Vec<WorldOutput>) {
        match self.phase {
            Phase::Starting(until) if now >= until => {
                out.push(WorldOutput::Notice(WorldNotice::StartedShort {
                    present: self.ready().count(),
                    expected: self.expect,
                    waited: self.start_timeout,
                }));
                self.begin_run(now, out);
            }
            Phase::Before { tick, at } if now >= at => self.begin_tick(now, tick, out),
            Phase::Awaiting { tick, deadline } if now >= deadline => {
                self.tick_answered(now, tick, out);
            }
            _ => {}
        }
    }

    /// The last tick whose poses went out (`None` before the first): a
    /// command for a later tick is refused.
    pub fn published(&self) -> Option<u64> {
        match self.phase {
            Phase::Awaiting { tick, .. } => Some(tick),
            Phase::Before { tick, .. } => tick.checked_sub(1),
            // The run's last tick (`steps`) has no poses; the one before did.
            Phase::Done => (self.scenario.steps() as u64).checked_sub(1),
            Phase::New | Phase::Starting(_) => None,
        }
    }

    /// Robots alive that said hello and are not members yet.
    fn ready(&self) -> impl Iterator<Item = u32> + '_ {
        self.alive
            .iter()
            .copied()
            .filter(|id| self.hellos.contains_key(id) && !self.members.contains_key(id))
    }

    /// Starts the run once the expected robots are there.
    fn try_start(&mut self, now: Time, out: &mut Vec<WorldOutput>) {
        // The count walks every robot: only once enough said hello and hold
        // a token (otherwise starting a large swarm is quadratic).
        let enough = self.alive.len() >= self.expect && self.hellos.len() >= self.expect;
        if matches!(self.phase, Phase::Starting(_)) && enough && self.ready().count() >= self.expect
        {
            self.begin_run(now, out);
        }
    }

    fn begin_run(&mut self, now: Time, out: &mut Vec<WorldOutput>) {
        self.started = now;
        self.begin_tick(now, 0, out);
    }

    // -- What observers and the fault simulator may look at. --

    /// The cells and integrals of the last observation (valid until the
    /// next `handle`).
    pub fn observer(&self) -> &Observer {
        &self.observer
    }

    /// The members and their poses, ascending by id.
    pub fn members(&self) -> impl Iterator<Item = (u32, Pose)> + '_ {
        self.members.iter().map(|(id, m)| (*id, m.pose))
    }

    /// The members' latest commands.
    pub fn commands(&self) -> &BTreeMap<u32, CommandMsg> {
        &self.commands
    }

    /// The robots lost so far.
    pub fn failures(&self) -> &[Failure] {
        &self.failures
    }

    /// The density, with the updates scheduled so far.
    pub fn density(&self) -> &coverage_density::Density {
        &self.scenario.density
    }

    /// The scenario it runs.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// Whether the run is over.
    pub fn is_finished(&self) -> bool {
        self.phase == Phase::Done
    }

    /// Whether it runs in lockstep.
    pub fn is_lockstep(&self) -> bool {
        matches!(self.clocking, Clocking::Lockstep(_))
    }

    /// Messages it dropped after decoding, by reason.
    pub fn rejected(&self) -> &BTreeMap<Rejection, u64> {
        &self.rejected
    }
}
