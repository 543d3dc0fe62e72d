//! The world as a state machine: [`WorldCore::handle`] takes an input and
//! the time, and says what to publish, when to be woken, and what tick it
//! began and stepped. The same core runs in the `sim-world` process
//! (driven by Zenoh) and in the in-process simulation and fault simulator.
//!
//! Each tick `k` it admits the robots that said hello, schedules a pending
//! operator edit, publishes the clock and every member's own pose, and
//! reports the tick it began ([`WorldOutput::Began`]; whoever records the
//! run observes the swarm from it, outside the core). Then, in
//! lockstep, it waits until every member has answered tick `k` (or
//! `tick_timeout`), applies the commands within the actuator limits and
//! integrates; in real time it applies, at tick `k + 1`, the commands that
//! arrived, reusing a late robot's last one for `hold_ticks` ticks.

mod answers;
mod clocking;
mod edits;
mod failures;
mod inputs;
mod lockstep;
mod membership;
mod output;
mod realtime;
mod tick;

#[cfg(test)]
mod tests;

use std::collections::{BTreeMap, BTreeSet};
use std::time::Duration;

use coverage_dynamics::Pose;
use coverage_scenario::Scenario;
use coverage_wire::{CommandMsg, EditMsg, NeighbourGrid, Pattern, Topic};

use answers::Answers;
use clocking::{clock_for, WorldClock};
use failures::Failures;
use membership::Membership;

pub use answers::{MEMBER_TIMEOUT, MEMBER_TIMEOUT_TICKS};
pub use clocking::{Clocking, LockstepClock, RealtimeClock, FIRST_TICK_WAIT, START_TICKS};
pub use membership::{id_limit, SPARE_IDS};
pub use output::{
    Applied, Failure, RobotRecord, TickState, TickStep, WorldEnd, WorldNotice, WorldOutput,
};
pub use tick::{FINISHED_GAP, FINISHED_REPEATS};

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
    /// Robots to wait for before tick 0 (default: the scenario's); one
    /// seen alive and gone before then is not waited for (at least one
    /// is).
    pub expect: Option<usize>,
    /// How long to wait for them; then the run starts with those present.
    pub start_timeout: Duration,
    /// Lockstep or real time.
    pub clocking: Clocking,
    /// Whether operators' edits put on the network's edit key are taken:
    /// anybody on an open network can put there, so a world takes them only
    /// when started to (`sim-world --edits-from-network`, with DEPLOY.md's
    /// access rules to say who may). Its driver's own edits
    /// ([`Input::OperatorEdit`]: the view it hosts) need no such leave.
    pub edits_from_network: bool,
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
    /// The run is over: the last clock goes out again at `next`, `left`
    /// more times (a put is best effort, and a robot that missed the last
    /// clock would wait for a world that is gone).
    Closing {
        next: Time,
        left: usize,
    },
    Done,
}

/// The world's protocol logic and physics, without I/O: parts that own
/// their data (who takes part, the commands in, the failures, the clock
/// policy), and the tick they make together.
#[derive(Debug)]
pub struct WorldCore {
    scenario: Scenario,
    expect: usize,
    /// Ids seen alive and gone before the start, each taken off `expect`
    /// once (a robot that comes and goes twice is one robot).
    gone_before_start: BTreeSet<u32>,
    start_timeout: Duration,
    /// Lockstep or real time: the questions whose answers differ.
    clock: Box<dyn WorldClock>,
    grid: NeighbourGrid,
    /// Who takes part.
    membership: Membership,
    /// The members' commands, and the tick's answers.
    answers: Answers,
    /// When the tick's poses went out.
    sent: Time,
    failures: Failures,
    /// The run time of the tick last begun.
    run_time: f64,
    /// The operator's latest edit not yet scheduled (edits arriving while
    /// one is pending replace it: only the newest wish matters).
    pending_edit: Option<EditMsg>,
    effort_total: f64,
    phase: Phase,
    /// When tick 0 began.
    started: Time,
    rejected: BTreeMap<Rejection, u64>,
    wake: Option<Time>,
    edits_from_network: bool,
}

impl WorldCore {
    /// A world that has not started.
    pub fn new(config: WorldConfig) -> Self {
        let s = &config.scenario;
        let robots = s.robot_count();
        Self {
            expect: config.expect.unwrap_or(s.robot_count()),
            gone_before_start: BTreeSet::new(),
            start_timeout: config.start_timeout,
            clock: clock_for(&config.clocking, s.time.dt),
            grid: NeighbourGrid::for_arena(s.arena.x, s.arena.y, s.robot_count()),
            scenario: config.scenario,
            membership: Membership::new(robots),
            answers: Answers::default(),
            sent: Time::ZERO,
            failures: Failures::default(),
            run_time: 0.0,
            pending_edit: None,
            effort_total: 0.0,
            phase: Phase::New,
            started: Time::ZERO,
            rejected: BTreeMap::new(),
            wake: None,
            edits_from_network: config.edits_from_network,
        }
    }

    /// Handles one input at time `now`, appending what to do to `out`.
    pub fn handle(&mut self, now: Time, input: Input, out: &mut Vec<WorldOutput>) {
        if matches!(input, Input::Wake) {
            self.wake = None;
        }
        // Once the run is over, only the last clock's repeats (timers) and
        // queries' ends are left to do: a robot leaving then is no failure.
        let over = matches!(self.phase, Phase::Closing { .. } | Phase::Done);
        match input {
            Input::Message { .. } | Input::Token { .. } | Input::OperatorEdit(_) if over => {}
            Input::OperatorEdit(e) => self.on_edit(e, out),
            Input::Start if self.phase == Phase::New => self.start(now, out),
            Input::Message { topic, message } => {
                self.on_message(now, topic, &message.message(), out)
            }
            Input::Token { topic, alive } => self.on_token(now, topic, alive, out),
            Input::Query { query, topic } => self.on_query(now, query, topic, out),
            Input::Wake => self.on_wake(now, out),
            _ => {}
        }
        let wake = match self.phase {
            Phase::Starting(t)
            | Phase::Before { at: t, .. }
            | Phase::Awaiting { deadline: t, .. }
            | Phase::Closing { next: t, .. } => Some(t),
            Phase::New | Phase::Done => None,
        };
        if wake != self.wake {
            out.push(WorldOutput::WakeAt(wake.unwrap_or(Time::NEVER)));
        }
        self.wake = wake;
    }

    /// [`WorldCore::handle`], returning the outputs.
    pub fn handle_vec(&mut self, now: Time, input: Input) -> Vec<WorldOutput> {
        let mut out = Vec::new();
        self.handle(now, input, &mut out);
        out
    }

    fn start(&mut self, now: Time, out: &mut Vec<WorldOutput>) {
        // The edit key is heard either way: without leave to take edits
        // from the network, what comes there is refused and counted.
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
                    present: self.membership.ready().count(),
                    expected: self.expect,
                    waited: self.start_timeout,
                }));
                self.begin_run(now, out);
            }
            Phase::Before { tick, at } if now >= at => self.begin_tick(now, tick, out),
            Phase::Awaiting { tick, deadline } if now >= deadline => {
                self.tick_answered(now, tick, out);
            }
            Phase::Closing { next, left } if now >= next => self.say_finished(now, left, out),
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
            Phase::Closing { .. } | Phase::Done => (self.scenario.steps() as u64).checked_sub(1),
            Phase::New | Phase::Starting(_) => None,
        }
    }

    /// Starts the run once the expected robots are there.
    fn try_start(&mut self, now: Time, out: &mut Vec<WorldOutput>) {
        if matches!(self.phase, Phase::Starting(_)) && self.membership.enough(self.expect) {
            self.begin_run(now, out);
        }
    }

    fn begin_run(&mut self, now: Time, out: &mut Vec<WorldOutput>) {
        self.started = now;
        self.clock.start(now);
        self.begin_tick(now, 0, out);
    }

    // -- What observers and the fault simulator may look at. --

    /// The members and their poses, ascending by id.
    pub fn members(&self) -> impl Iterator<Item = (u32, Pose)> + '_ {
        self.membership.iter().map(|(id, m)| (id, m.pose))
    }

    /// The members' latest commands.
    pub fn commands(&self) -> &BTreeMap<u32, CommandMsg> {
        self.answers.latest()
    }

    /// The robots lost so far.
    pub fn failures(&self) -> &[Failure] {
        self.failures.all()
    }

    /// The density, with the updates scheduled so far.
    pub fn density(&self) -> &coverage_density::Density {
        &self.scenario.density
    }

    /// The scenario it runs.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// Whether the run is over (its last clock may still be repeated: see
    /// [`WorldCore::is_done`]).
    pub fn is_finished(&self) -> bool {
        matches!(self.phase, Phase::Closing { .. } | Phase::Done)
    }

    /// Whether the world has nothing left to do: the run is over and its
    /// last clock went out every time it is sent.
    pub fn is_done(&self) -> bool {
        self.phase == Phase::Done
    }

    /// Its clock, as `metrics.json`'s `mode` names it: `lockstep` or
    /// `realtime`.
    pub fn clock_name(&self) -> &'static str {
        self.clock.name()
    }

    /// Messages it dropped after decoding, by reason.
    pub fn rejected(&self) -> &BTreeMap<Rejection, u64> {
        &self.rejected
    }
}
