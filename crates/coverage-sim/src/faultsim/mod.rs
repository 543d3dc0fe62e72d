//! A deterministic fault simulator: the real cores ([`coverage_core`]) in
//! real time on the in-memory bus, in simulated time, under a seeded
//! [`Schedule`] of faults (delayed, dropped, duplicated and reordered
//! messages; robots killed, restarted and added; the world stalled and
//! restarted; operator edits), with invariants checked at every tick (see
//! [`Invariant`]). A failing seed replays exactly.

mod check;
mod links;
mod schedule;

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use coverage_core::robot::{MAX_POSITION_EVERY, POSITION_EVERY};
use coverage_core::{
    Clocking, RealtimeClock, RobotConfig, RobotNode, Time, WorldConfig, WorldCore,
};
use coverage_density::{Bump, DensityUpdate, Weight};
use coverage_scenario::Scenario;
use coverage_wire::{
    ClockMsg, CommandMsg, DensityMsg, Message, NeighbourGrid, Phase, PoseMsg, PositionMsg, Topic,
};

use crate::bus::{Bus, Node, NodeId, Traffic};
use check::{CheckSink, Checker};
pub use check::{Invariant, Violation, LOSS_COST_FACTOR};
pub use schedule::{
    draw_tuning, Episode, Fault, FaultLinks, Forgery, Loss, Rng, Schedule, FAULT_WINDOW, MAX_LOSS,
    RECOVERY_WINDOW, RETRANSMIT,
};

/// How long the world waits for the robots at its start.
const START_TIMEOUT: Duration = Duration::from_secs(5);
/// Real time: ticks a late robot's last command is reused.
const HOLD_TICKS: u64 = 3;
/// The robots' real-time wait for their neighbours (fraction of dt).
const REALTIME_WAIT: f64 = 0.35;

/// What one seed did and found.
#[derive(Debug, Clone)]
pub struct SeedReport {
    /// The seed.
    pub seed: u64,
    /// Its schedule.
    pub schedule: Schedule,
    /// The invariants it broke (empty: all held).
    pub violations: Vec<Violation>,
    /// Ticks the world observed.
    pub ticks: u64,
    /// J at the end.
    pub final_j: Option<f64>,
    /// J once per simulated second.
    pub j_per_second: Vec<(f64, f64)>,
    /// The mean of J over the ticks observed (the run's ∫J over its
    /// length).
    pub mean_j: Option<f64>,
    /// Under sustained loss, the same in the lossless run of the seed.
    pub lossless_mean_j: Option<f64>,
    /// The lowest J in the run's last second.
    pub last_second_j: Option<f64>,
    /// Under sustained loss, the same in the lossless run of the seed.
    pub lossless_last_second_j: Option<f64>,
    /// The latest density version the world held at the end (the
    /// operator's edits it scheduled).
    pub density_version: u32,
    /// Under sustained loss, the same in the lossless run: where they
    /// differ (an edit lost in a spell in one run and not in the other),
    /// the runs covered different densities and
    /// [`Invariant::LossCost`] is not judged.
    pub lossless_density_version: Option<u32>,
    /// What the robots and the world asked of the network.
    pub traffic: Traffic,
}

impl SeedReport {
    /// Whether this lossy run was not judged against its lossless run
    /// ([`Invariant::LossCost`]): the two ended at different density
    /// versions.
    pub fn loss_unjudged(&self) -> bool {
        self.lossless_density_version
            .is_some_and(|v| v != self.density_version)
    }
}

/// How a seed's robots are tuned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Tuned {
    /// Every constant drawn from the seed within its range
    /// ([`coverage_core::Tuning::RANGES`]; see [`Schedule::tuning`]).
    #[default]
    Drawn,
    /// The defaults, as every process runs them.
    Default,
}

/// Runs schedule `seed` on `scenario` (real time, simulated), with the
/// robots' tuning drawn from the seed, and checks every invariant. A panic
/// anywhere is caught and reported as the [`Invariant::NoPanic`] violation.
pub fn run_seed(scenario: &Scenario, seed: u64) -> SeedReport {
    run_seed_every(scenario, seed, POSITION_EVERY)
}

/// [`run_seed`] with robots that publish their positions every `every`
/// ticks (`robot-node --position-every`; clamped to 1 to
/// [`MAX_POSITION_EVERY`]).
pub fn run_seed_every(scenario: &Scenario, seed: u64, every: u64) -> SeedReport {
    run_seed_tuned(scenario, seed, every, Tuned::Drawn)
}

/// [`run_seed_every`] with the robots tuned as `tuned` says.
pub fn run_seed_tuned(scenario: &Scenario, seed: u64, every: u64, tuned: Tuned) -> SeedReport {
    run(scenario, seed, every, tuned, &|_| {})
}

/// [`run_seed`], with `prepare` applied to every robot before it starts
/// (to plant a bug).
pub fn run_seed_with(
    scenario: &Scenario,
    seed: u64,
    prepare: &(dyn Fn(&mut RobotNode) + Sync),
) -> SeedReport {
    run(scenario, seed, POSITION_EVERY, Tuned::Drawn, prepare)
}

fn run(
    scenario: &Scenario,
    seed: u64,
    every: u64,
    tuned: Tuned,
    prepare: &(dyn Fn(&mut RobotNode) + Sync),
) -> SeedReport {
    let schedule = match tuned {
        Tuned::Drawn => Schedule::generate(seed, scenario),
        Tuned::Default => Schedule::generate(seed, scenario).with_default_tuning(),
    };
    let every = every.clamp(1, MAX_POSITION_EVERY);
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        if schedule.loss.is_none() {
            return Sim::new(scenario, &schedule, every, prepare).run(None);
        }
        // Judged against the same seed without the loss.
        let clean = schedule.clone().without_loss();
        let lossless = Sim::new(scenario, &clean, every, prepare).run(None);
        let judge = lossless
            .mean_j
            .zip(lossless.last_second_j)
            .map(|(mean, last)| (mean, last, lossless.density_version));
        let mut r = Sim::new(scenario, &schedule, every, prepare).run(judge);
        r.lossless_density_version = Some(lossless.density_version);
        r.lossless_mean_j = lossless.mean_j;
        r.lossless_last_second_j = lossless.last_second_j;
        r
    }));
    match result {
        Ok(mut r) => {
            r.seed = seed;
            r
        }
        Err(p) => {
            let what = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| (*s).to_owned()))
                .unwrap_or_else(|| "a panic".to_owned());
            SeedReport {
                seed,
                schedule,
                violations: vec![Violation {
                    at: Time::ZERO,
                    invariant: Invariant::NoPanic,
                    detail: what,
                }],
                ticks: 0,
                final_j: None,
                j_per_second: Vec::new(),
                mean_j: None,
                lossless_mean_j: None,
                last_second_j: None,
                lossless_last_second_j: None,
                density_version: 0,
                lossless_density_version: None,
                traffic: Traffic::default(),
            }
        }
    }
}

/// One seed's run.
struct Sim<'a> {
    scenario: Scenario,
    schedule: &'a Schedule,
    bus: Bus<FaultLinks>,
    checker: Arc<Mutex<Checker>>,
    /// Robot id → its node.
    robots: BTreeMap<u32, NodeId>,
    world: NodeId,
    /// The robots' `position_every`.
    every: u64,
    prepare: &'a (dyn Fn(&mut RobotNode) + Sync),
}

impl<'a> Sim<'a> {
    fn new(
        scenario: &Scenario,
        schedule: &'a Schedule,
        every: u64,
        prepare: &'a (dyn Fn(&mut RobotNode) + Sync),
    ) -> Self {
        let mut scenario = scenario.clone();
        scenario.time.duration = schedule.end.as_secs_f64() + 1.0;
        let links = FaultLinks::new(schedule.seed, schedule.episodes()).with_loss(schedule.loss);
        let mut bus = Bus::new(links).tap();
        let checker = Arc::new(Mutex::new(Checker::new(&scenario, schedule, every)));
        let world = bus.add(Node::world(
            world_core(&scenario, scenario.robot_count()),
            Box::new(CheckSink::new(checker.clone(), &scenario)),
        ));
        let mut sim = Self {
            scenario,
            schedule,
            bus,
            checker,
            robots: BTreeMap::new(),
            world,
            every,
            prepare,
        };
        for id in 0..sim.scenario.robot_count() as u32 {
            sim.start_robot(id, None, None);
        }
        let lossy = schedule.loss.and_then(|l| l.robot);
        if let Some(node) = lossy.and_then(|id| sim.robots.get(&id).copied()) {
            sim.bus.links_mut().set_lossy_node(node);
        }
        sim
    }

    fn start_robot(&mut self, id: u32, pose: Option<[f64; 3]>, slot: Option<NodeId>) {
        let mut r = RobotNode::new(RobotConfig {
            pose,
            realtime_wait: REALTIME_WAIT,
            position_every: self.every,
            tuning: self.schedule.tuning,
            ..RobotConfig::new(Some(id), self.scenario.clone())
        });
        (self.prepare)(&mut r);
        let node = match slot {
            Some(s) => {
                self.bus.replace(s, Node::robot(r));
                s
            }
            None => self.bus.add(Node::robot(r)),
        };
        self.robots.insert(id, node);
    }

    /// Runs the schedule; under sustained loss, J is judged against
    /// `lossless`: the mean J, the last second's and the density version at
    /// the end of the same seed without it, if the world ends at the same
    /// version here.
    fn run(mut self, lossless: Option<(f64, f64, u32)>) -> SeedReport {
        let faults = self.schedule.faults.clone();
        for (at, fault) in faults {
            self.run_until(at);
            self.bus.advance_to(at);
            self.apply(at, fault);
        }
        self.run_until(self.schedule.end);
        let mut checker = match self.checker.lock() {
            Ok(c) => c.clone(),
            Err(p) => p.into_inner().clone(),
        };
        checker.finish(self.schedule.end);
        let mean_j = checker.mean_j();
        let last_second_j = checker.last_second_j(self.schedule.end);
        let density_version = checker.density_version();
        if self.schedule.loss.is_some() {
            // Against the lossless run only if both covered one density.
            let same = lossless.filter(|l| l.2 == density_version);
            checker.judge_loss(self.schedule.end, same.map(|l| (l.0, l.1)));
        }
        SeedReport {
            seed: self.schedule.seed,
            schedule: self.schedule.clone(),
            ticks: checker.ticks(),
            final_j: checker.final_j(),
            j_per_second: checker.j_per_second(),
            mean_j,
            lossless_mean_j: None,
            last_second_j,
            lossless_last_second_j: None,
            density_version,
            lossless_density_version: None,
            violations: checker.violations().to_vec(),
            traffic: self.bus.traffic(),
        }
    }

    /// Runs the bus up to `t`, checking what every node put.
    fn run_until(&mut self, t: Time) {
        while self.bus.next_at().is_some_and(|n| n <= t) {
            self.bus.step();
            let tapped = self.bus.drain_tapped();
            if tapped.is_empty() {
                continue;
            }
            let world = self.bus.node(self.world).and_then(Node::as_world);
            let mut checker = self.checker.lock().unwrap_or_else(|p| p.into_inner());
            for p in &tapped {
                let heard = self.bus.last_heard(p.from, self.world);
                checker.put(p, world, heard);
            }
        }
    }

    fn apply(&mut self, at: Time, fault: Fault) {
        let disturbs = !matches!(fault, Fault::Edit(_) | Fault::Network(_) | Fault::Forge(_));
        // (A hung robot disturbs: the world drops it, and takes it again.)
        match fault {
            Fault::Kill(id) => {
                if let Some(n) = self.robots.get(&id) {
                    self.bus.kill(*n);
                }
            }
            Fault::Restart(id) => {
                // It stands where it was killed: the world's last pose of it.
                let pose = self
                    .checker
                    .lock()
                    .ok()
                    .and_then(|c| c.last_pose(id))
                    .map(|p| [p.x, p.y, p.theta]);
                let slot = self.robots.get(&id).copied();
                if slot.is_some_and(|s| self.bus.node(s).is_none()) {
                    self.start_robot(id, pose, slot);
                }
            }
            Fault::Join { id, pose } => self.start_robot(id, Some(pose), None),
            Fault::PauseWorld(_) => self.bus.pause(self.world),
            Fault::ResumeWorld => self.bus.resume(self.world),
            Fault::Hang(id) => {
                if let Some(n) = self.robots.get(&id) {
                    self.bus.pause(*n);
                }
            }
            Fault::Unhang(id) => {
                if let Some(n) = self.robots.get(&id) {
                    self.bus.resume(*n);
                }
            }
            Fault::RestartWorld => {
                self.bus.kill(self.world);
                let live = self
                    .robots
                    .values()
                    .filter(|n| self.bus.node(**n).is_some())
                    .count();
                let sink = Box::new(CheckSink::new(self.checker.clone(), &self.scenario));
                let core = world_core(&self.scenario, live);
                self.bus.replace(self.world, Node::world(core, sink));
                if let Ok(mut c) = self.checker.lock() {
                    c.world_restarted(at);
                }
            }
            Fault::Edit(e) => self.bus.inject(Topic::Edit, Message::Edit(e)),
            Fault::Network(_) => {} // the links know their spells
            Fault::Forge(f) => self.forge(f),
        }
        if disturbs {
            self.disturbed(at);
        }
    }

    /// Puts a forged message from outside every node.
    fn forge(&mut self, f: Forgery) {
        let steps = self.scenario.steps() as u64;
        let dt = self.scenario.time.dt;
        let point = |id: u32| {
            let p = self.checker.lock().ok().and_then(|c| c.last_pose(id));
            p.map_or([0.0, 0.0], |p| [p.x, p.y])
        };
        let grid = NeighbourGrid::for_arena(
            self.scenario.arena.x,
            self.scenario.arena.y,
            self.scenario.robot_count(),
        );
        let at_cell = |id: u32, tick: u64| {
            let q = point(id);
            let cell = grid.cell_of(q);
            (
                Topic::Neighbourhood(cell, id),
                Message::Position(PositionMsg::new(id, tick, q)),
            )
        };
        let (topic, message) = match f {
            Forgery::FuturePose(id) => (
                Topic::Pose(id),
                Message::Pose(PoseMsg::new(
                    u64::MAX,
                    1e9,
                    [point(id)[0], point(id)[1], 0.0],
                    0,
                )),
            ),
            Forgery::FuturePosition(id) => at_cell(id, u64::MAX - 3),
            Forgery::PastPosition(id) => at_cell(id, 0),
            Forgery::FutureCommand(id) => (
                Topic::Command(id),
                Message::Command(CommandMsg::velocity(id, u64::MAX, [0.5, 0.0])),
            ),
            Forgery::Finished => (
                Topic::Clock,
                Message::Clock(ClockMsg::new(
                    steps,
                    steps as f64 * dt,
                    0,
                    Phase::Finished,
                    false,
                )),
            ),
            Forgery::FutureClock => (
                Topic::Clock,
                Message::Clock(ClockMsg::new(u64::MAX, 1e9, 0, Phase::Poses, false)),
            ),
            Forgery::FarPosition(id, on_own) => {
                let (tick, _, _) = self.world_now();
                let a = self.scenario.rect();
                let q = point(id);
                // Across the arena's middle from where it stands, on the
                // key of the cell there or of the cell it stands in (where
                // its neighbours know it), as the seed says.
                let far = [a.min.x + a.max.x - q[0], a.min.y + a.max.y - q[1]];
                let cell = grid.cell_of(if on_own { q } else { far });
                (
                    Topic::Neighbourhood(cell, id),
                    Message::Position(PositionMsg::new(id, tick, far)),
                )
            }
            Forgery::NextDensity => {
                let (_, version, _) = self.world_now();
                let a = self.scenario.rect();
                let bump = Bump {
                    center: [a.min.x, a.min.y],
                    width: 0.2,
                    weight: Weight::constant(900.0),
                    orbit: None,
                };
                let update = DensityUpdate {
                    version: version + 1,
                    start: 0.0,
                    duration: 0.2,
                    bumps: vec![bump],
                };
                (Topic::Density, Message::Density(DensityMsg::from(&update)))
            }
            Forgery::NextClock => {
                let (tick, version, members) = self.world_now();
                let next = tick.saturating_add(1);
                let occupancy = vec![200; grid.len()];
                (
                    Topic::Clock,
                    Message::Clock(
                        // Lockstep's, counts and all, to a real-time swarm.
                        ClockMsg::new(next, next as f64 * dt, version, Phase::Poses, true)
                            .with_members(members)
                            .with_occupancy(occupancy),
                    ),
                )
            }
        };
        self.bus.inject(topic, message);
    }

    /// The world's last tick published, its density version and its
    /// members (what a liar on the network sees).
    fn world_now(&self) -> (u64, u32, Vec<u32>) {
        let Some(w) = self.bus.node(self.world).and_then(Node::as_world) else {
            return (0, 0, Vec::new());
        };
        let tick = w.published().unwrap_or(0);
        let members = w.members().map(|(id, _)| id).collect();
        (tick, w.density().latest_version(), members)
    }

    fn disturbed(&mut self, at: Time) {
        if let Ok(mut c) = self.checker.lock() {
            c.disturbed(at);
        }
    }
}

fn world_core(scenario: &Scenario, expect: usize) -> WorldCore {
    WorldCore::new(WorldConfig {
        scenario: scenario.clone(),
        expect: Some(expect),
        start_timeout: START_TIMEOUT,
        clocking: Clocking::Realtime(RealtimeClock::new(HOLD_TICKS)),
        // The schedule's edits stand for an operator with authority.
        edits_from_network: true,
    })
}
