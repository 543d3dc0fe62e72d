//! A robot that knows its id: the parts that own its state (the link to the
//! world, the neighbourhood, the density, the timers, the queries and the
//! pacing policy), and what it does with each kind of input, routed to the
//! part it concerns.

use coverage_dynamics::{DynamicsParams, Pose};
use coverage_geometry::Vec2;
use coverage_laws::Heard;
use coverage_robot::RobotBrain;
use coverage_wire::{HelloMsg, Message, NeighbourGrid, Pattern, PoseMsg, Topic};

use super::density::Densities;
use super::neighbourhood::Neighbourhood;
use super::pace::{pace_for, Look, Pace, PaceConfig};
use super::plausible;
use super::queries::{Pending, Queries};
use super::timers::Timers;
use super::watch::Watch;
use super::world_link::WorldLink;
use super::{Ctx, RobotConfig, Tuning};
use crate::io::{Input, Net, Rejection};
use crate::time::Time;

/// Where the robot is within a tick.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Stage {
    Idle,
    /// The pose names a density version the robot lacks: waiting for the
    /// world's answer before taking the pose.
    Syncing(PoseMsg),
    /// Position out; gathering its neighbours' until its policy says it may
    /// compute.
    Gathering(u64),
    /// The second exchange's part out; waiting for every Delaunay
    /// neighbour's (or the deadline).
    Exchanging(u64),
}

/// What the scenario fixes for the robot's whole life.
#[derive(Debug, Clone, Copy)]
pub(super) struct Fixed {
    pub dynamics: DynamicsParams,
    pub arena_diagonal: f64,
    /// Where a robot with no pose of its own starts watching.
    pub arena_centre: Vec2,
    /// The time step (s).
    pub dt: f64,
    /// The run's last tick: the one a genuine `Finished` clock names.
    pub steps: u64,
    /// How far ahead of its own a pose may move the robot's tick.
    pub max_pose_jump: u64,
}

/// A robot with an id.
#[derive(Debug)]
pub(crate) struct Robot {
    pub id: u32,
    pub(super) fixed: Fixed,
    pub(super) tuning: Tuning,
    pub(super) pace_config: PaceConfig,
    pub brain: RobotBrain,
    pub density: Densities,
    pub(super) world: WorldLink,
    pub hood: Neighbourhood,
    pub(super) timers: Timers,
    pub(super) queries: Queries,
    pub(super) pace: Box<dyn Pace>,
    /// The pose of the tick under way, and when it arrived.
    pub pose: Option<(PoseMsg, Time)>,
    /// Where the robot last stood (or starts): its hello says so.
    pub(super) last_pose: Option<[f64; 3]>,
    pub(super) stage: Stage,
    /// Whether the tick's cell is certified (and complete).
    pub(super) certified: bool,
    /// Whether the tick's cell could be computed at all.
    pub(super) observed: bool,
    /// The pose names a density version the robot does not hold.
    pub(super) density_short: bool,
    #[cfg(feature = "planted-bugs")]
    pub bug: Option<super::PlantedBug>,
}

impl Robot {
    pub fn new(id: u32, config: &RobotConfig) -> Self {
        let scenario = &config.scenario;
        let tuning = config.tuning;
        let grid =
            NeighbourGrid::for_arena(scenario.arena.x, scenario.arena.y, scenario.robot_count());
        let mut brain = RobotBrain::new(id, scenario, scenario.law);
        brain.share_integrals(config.integrals.clone());
        brain.use_external(config.external_law.clone());
        let watch = Watch::new(
            grid,
            tuning.start_radius * grid.spacing(),
            tuning.unsubscribe_per_update,
        );
        let pace_config = PaceConfig {
            tuning,
            wait: config.realtime_wait_duration(),
            every: config.position_every.clamp(1, super::MAX_POSITION_EVERY),
            never_forget: false,
        };
        Self {
            id,
            fixed: Fixed {
                dynamics: scenario.dynamics,
                arena_diagonal: scenario.rect().diagonal(),
                arena_centre: scenario.rect().center(),
                dt: scenario.time.dt,
                steps: scenario.steps() as u64,
                max_pose_jump: plausible::pose_jump_ticks(tuning.pose_jump(), scenario.time.dt),
            },
            tuning,
            pace_config,
            brain,
            density: Densities::new(&scenario.density),
            world: WorldLink::default(),
            hood: Neighbourhood::new(scenario.rect(), watch)
                .with_max_step(
                    coverage_dynamics::max_point_speed(&scenario.dynamics)
                        .map_or(f64::INFINITY, |v| v * scenario.time.dt),
                )
                .with_period(pace_config.every),
            timers: Timers::default(),
            queries: Queries::default(),
            pace: pace_for(None, pace_config),
            pose: None,
            last_pose: config.initial_pose(id),
            stage: Stage::Idle,
            certified: false,
            observed: false,
            density_short: false,
            #[cfg(feature = "planted-bugs")]
            bug: None,
        }
    }

    /// The planted bug that never forgets a neighbour (always `false`
    /// without the `planted-bugs` feature).
    pub(super) fn keeps_stale(&self) -> bool {
        #[cfg(feature = "planted-bugs")]
        if self.bug == Some(super::PlantedBug::NeverForget) {
            return true;
        }
        false
    }

    /// The time the robot computes the density at, for a pose of time `t`.
    pub(super) fn density_time(&self, t: f64) -> f64 {
        #[cfg(feature = "planted-bugs")]
        if self.bug == Some(super::PlantedBug::EarlyDensity) {
            return t + self.fixed.dt;
        }
        t
    }

    /// The robot's policy for the world's clock `c`.
    pub(super) fn pace_for(&self, c: Option<&coverage_wire::ClockMsg>) -> Box<dyn Pace> {
        pace_for(
            c,
            PaceConfig {
                never_forget: self.keeps_stale(),
                ..self.pace_config
            },
        )
    }

    /// Subscribes and watches around where the robot starts, before it
    /// announces itself.
    pub fn declare(&mut self, cx: &mut Ctx<'_>) {
        cx.net(Net::Subscribe(Pattern::Exact(Topic::Pose(self.id))));
        cx.net(Net::WatchTokens(Pattern::Exact(Topic::WorldAlive)));
        let start = self.last_pose.map(|p| {
            let q = Pose::from_array(p).controlled_point(&self.fixed.dynamics);
            self.brain.project(q)
        });
        let point = start.unwrap_or(self.fixed.arena_centre);
        let radius = self.hood.watch.radius;
        self.update_watch(cx, [point.x, point.y], radius);
    }

    /// Says hello (and keeps saying it until a pose comes).
    pub fn hello(&mut self, cx: &mut Ctx<'_>) {
        cx.net(Net::Put(
            Topic::Hello(self.id),
            Message::Hello(HelloMsg::new(self.id, self.last_pose)),
        ));
        self.timers
            .set_hello(Some(cx.now + self.tuning.hello_period));
    }

    /// Moves the watch to `point` with `radius`; what is missing of the
    /// tick is counted again.
    pub(super) fn update_watch(&mut self, cx: &mut Ctx<'_>, point: [f64; 2], radius: f64) {
        self.pace.recount();
        self.hood
            .watch
            .update(self.id, point, radius, &mut cx.nets());
    }

    /// The world was heard at `now`.
    pub(super) fn heard_world(&mut self, now: Time) {
        self.world.heard(now);
    }

    /// The controlled point of the pose under way.
    pub fn point(&self) -> Option<Vec2> {
        self.pose
            .map(|(p, _)| Pose::from_array(p.pose).controlled_point(&self.fixed.dynamics))
    }

    /// The point the robot's own cell is built around at `tick`: where it
    /// stands, unless its policy says it is the position it last put (which
    /// its neighbours build their cells with).
    pub(super) fn generator(&self, tick: u64) -> Option<Vec2> {
        self.pace
            .agreed_site(self.hood.published(), tick)
            .or_else(|| self.point())
    }

    pub fn tick(&self) -> Option<u64> {
        self.pose.map(|(p, _)| p.tick)
    }

    /// The robot's tick as a neighbour's message is judged: while it
    /// fetches a density update, that of the pose it holds back (its
    /// neighbours' positions of that tick are kept for when it computes,
    /// not refused as from the future).
    pub(super) fn judging_tick(&self) -> Option<u64> {
        let syncing = match &self.stage {
            Stage::Syncing(p) => Some(p.tick),
            _ => None,
        };
        self.tick().max(syncing)
    }

    /// Asks the robot's policy `f` about tick `k` at `now`, showing it what
    /// it may see of the robot.
    pub(super) fn ask<R>(
        &mut self,
        now: Time,
        k: u64,
        f: impl FnOnce(&mut dyn Pace, &Look<'_>) -> R,
    ) -> R {
        let look = Look {
            now,
            hood: &self.hood,
            arrived: self.pose.map(|(_, at)| at),
            fetching: self.queries.fetching(k),
            timer_set: self.timers.stage().is_some(),
        };
        f(&mut *self.pace, &look)
    }

    /// The earliest time the robot must look again.
    pub fn next_wake(&self) -> Option<Time> {
        self.timers.next(self.pose.is_none(), self.watchdog())
    }

    /// When the robot gives the world up for lost, from the last word it
    /// had of it: from its pose on, unless its policy holds the watchdog
    /// while the tick is under way.
    fn watchdog(&self) -> Option<Time> {
        let held = self.pace.holds_watchdog(self.stage != Stage::Idle);
        self.pose
            .filter(|_| !held)
            .map(|_| self.world.last_heard() + self.tuning.world_timeout)
    }

    /// One input; `Some` when the robot is done.
    pub fn handle(&mut self, cx: &mut Ctx<'_>, input: Input) -> Option<()> {
        match input {
            Input::Message { topic, message } => {
                // A clock is kept as it came (shared among in-process robots).
                let shared = match &message {
                    crate::io::Payload::Shared(m) if matches!(**m, Message::Clock(_)) => {
                        Some(m.clone())
                    }
                    _ => None,
                };
                let message = message.message();
                if !message.fits(&topic) {
                    cx.reject(Rejection::WrongKey);
                    return None;
                }
                match &*message {
                    Message::Pose(p) if topic == Topic::Pose(self.id) => self.on_pose(cx, p),
                    Message::Clock(c) => return self.on_clock(cx, c, shared),
                    // Taken once a pose confirms it (see `density`).
                    Message::Density(d) => {
                        if self.density.offer(d) {
                            cx.reject(Rejection::UnconfirmedDensity);
                        }
                    }
                    Message::Position(m) if m.id != self.id => {
                        if self.take_position(cx, m) {
                            self.after_position(cx, false);
                        }
                    }
                    Message::W(m) if m.id != self.id => {
                        self.take_w(cx, m.tick, Heard::new(m.id, Vec2::from(m.w)));
                    }
                    // What the sender's cell does when this robot moves
                    // (zero if it does not count this robot a neighbour),
                    // kept like a `w`, with the sender's ∂G/∂t.
                    Message::Terms(m) if m.id != self.id => {
                        let h = Heard::new(m.id, Vec2::from(m.term_for(self.id)))
                            .with_rate(Vec2::from(m.dg_dt));
                        self.take_w(cx, m.tick, h);
                    }
                    _ => cx.reject(Rejection::WrongKey),
                }
            }
            Input::Reply { query, message } => {
                let message = message.message();
                match (self.queries.get_mut(query), &*message) {
                    (Some(Pending::Density(got)), Message::Density(d)) => {
                        // A flood of replies must not grow without end.
                        if got.len() < plausible::MAX_HEARD {
                            got.push(d.clone());
                        } else {
                            cx.reject(Rejection::TooMany);
                        }
                    }
                    (Some(Pending::Cells(_)), Message::Position(m)) if m.id != self.id => {
                        if self.take_position(cx, m) {
                            self.after_position(cx, true);
                        }
                    }
                    _ => cx.reject(Rejection::WrongKey),
                }
            }
            Input::QueryDone { query } => match self.queries.done(query) {
                Some(Pending::Density(got)) => self.synced(cx, got),
                Some(Pending::Cells(tick))
                    if self.tick() == Some(tick) && !self.queries.fetching(tick) =>
                {
                    self.fetched(cx, tick);
                }
                _ => {}
            },
            Input::Query { query, topic } => {
                let own = self.hood.watch.own_topic(self.id);
                if let (Some(own), Some(latest)) = (own, self.hood.latest()) {
                    if own == topic {
                        cx.net(Net::Reply {
                            query,
                            topic: own,
                            message: Message::Position(latest),
                        });
                    }
                }
                cx.net(Net::ReplyEnd(query));
            }
            Input::Wake => self.on_wake(cx),
            Input::Token {
                topic: Topic::WorldAlive,
                alive,
            } => {
                if self.world.token(alive) {
                    return Some(());
                }
            }
            Input::Start
            | Input::Token { .. }
            | Input::TokenFound { .. }
            | Input::OperatorEdit(_) => {}
        }
        None
    }

    fn on_wake(&mut self, cx: &mut Ctx<'_>) {
        let now = cx.now;
        if self.pose.is_none() && self.timers.hello_due(now) {
            self.hello(cx);
        }
        if self.watchdog().is_some_and(|t| t <= now) {
            self.world_lost(cx);
        }
        if self.timers.take_stage(now) {
            self.stage_due(cx);
        }
    }
}
