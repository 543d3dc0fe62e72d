//! A robot that knows its id: its state between messages, and what it does
//! with each kind of input.

use std::collections::btree_map::Entry;
use std::collections::BTreeMap;
use std::time::Duration;

use coverage_density::Density;
use coverage_dynamics::{DynamicsParams, Pose};
use coverage_geometry::Vec2;
use coverage_laws::Heard;
use coverage_robot::RobotBrain;
use coverage_wire::{
    ClockMsg, DensityMsg, HelloMsg, Message, NeighbourGrid, Pattern, Phase, PoseMsg, PositionMsg,
    Topic,
};

use super::plausible;
use super::timing::{last_due, CellCounts, Timing};
use super::tuning::{HELLO_PERIOD, STALE_TICKS, START_RADIUS, WORLD_TIMEOUT};
use super::watch::Watch;
use super::{Ctx, RobotConfig};
use crate::io::{Input, Net, QueryId, Rejection};
use crate::time::Time;

/// What one of the robot's own queries is for.
#[derive(Debug, Clone)]
pub(super) enum Pending {
    /// Every density update so far (the replies gathered until done).
    Density(Vec<DensityMsg>),
    /// The latest positions in one grid cell, for a tick.
    Cells(u64),
}

/// Where the robot is within a tick.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Stage {
    Idle,
    /// The pose names a density version the robot lacks: waiting for the
    /// world's answer before taking the pose.
    Syncing(PoseMsg),
    /// Position out; waiting for the tick's counts (lockstep) or the
    /// deadline (real time).
    Gathering(u64),
    /// Lockstep: counts known; waiting until every robot they announce in
    /// the watched cells has been heard.
    Completing(u64),
    /// Lockstep: the cell asks for farther robots; fetching the cells
    /// within `need` until they hold as many robots as the counts say.
    Widening {
        tick: u64,
        need: f64,
        cells: Vec<coverage_wire::CellKey>,
    },
    /// `w` out; waiting for every Delaunay neighbour's `w` (or the
    /// deadline).
    WaitingW(u64),
}

/// A robot with an id.
#[derive(Debug)]
pub(crate) struct Robot {
    pub id: u32,
    pub brain: RobotBrain,
    /// The density as far as the robot holds its updates.
    pub density: Density,
    /// The scenario's own density, without updates: what a world that
    /// starts afresh has.
    pub scenario_density: Density,
    pub dynamics: DynamicsParams,
    pub arena_diagonal: f64,
    /// Where a robot with no pose of its own starts watching.
    pub arena_centre: Vec2,
    /// The time step (s).
    pub dt: f64,
    /// The run's last tick: the one a genuine `Finished` clock names.
    pub steps: u64,
    /// How far ahead of its own a pose may move the robot's tick
    /// ([`plausible::POSE_JUMP`] in ticks).
    pub max_pose_jump: u64,
    /// The tick of the last pose the robot held (kept when it loses the
    /// world): a pose far beyond it is taken only once the next confirms it.
    pub last_tick: Option<u64>,
    /// A far pose's tick waiting for that confirmation.
    pub far_pose: Option<u64>,
    /// The world's liveliness tokens present, as seen: a restarted world's
    /// may be seen to come before the old one's is seen to go.
    pub world_tokens: u32,
    /// The world's liveliness token was seen to go (and none is left).
    pub world_gone: bool,
    /// A `Finished` clock came that was not plausible yet: it ends the run
    /// once the world's token is gone.
    pub finish_heard: bool,
    pub realtime_wait: Duration,
    /// Real time: ticks between the robot's positions (1 to
    /// [`super::tuning::MAX_POSITION_EVERY`]).
    pub position_every: u64,
    pub watch: Watch,
    pub positions: BTreeMap<u32, PositionMsg>,
    /// What each neighbour sent in its last second exchange, and its tick.
    pub ws: BTreeMap<u32, (u64, Heard)>,
    /// Who the world's latest clock named: neighbours' messages from
    /// anyone else are refused.
    pub members: plausible::Members,
    /// The pose of the tick under way, and when it arrived.
    pub pose: Option<(PoseMsg, Time)>,
    /// Where the robot last stood (or starts): its hello says so.
    pub last_pose: Option<[f64; 3]>,
    pub stage: Stage,
    pub timing: Timing,
    pub stage_wake: Option<Time>,
    pub hello_wake: Option<Time>,
    /// When the world was last heard (pose or clock).
    pub last_world: Time,
    /// The position last published: what queries of the robot's key get.
    pub latest: Option<PositionMsg>,
    /// The position last put on the network. In real time with positions
    /// every K > 1 ticks, the robot's own cell is built around it, as its
    /// neighbours' cells are (see [`Robot::generator`]).
    pub published: Option<PositionMsg>,
    pub queries: BTreeMap<QueryId, Pending>,
    /// Position messages of this tick heard.
    pub positions_this_tick: u32,
    /// This tick's positions heard per neighbourhood grid cell (row-major
    /// index), kept as they arrive so that lockstep's completion check is
    /// a look-up, not a recount.
    pub heard_in: CellCounts,
    /// Lockstep: how many robots the tick's counts announce in the watched
    /// cells that have not been heard yet (`None`: to be counted again,
    /// after the counts or the watch changed).
    pub block_missing: Option<u32>,
    /// Of those, from Delaunay neighbours.
    pub from_delaunay: u32,
    /// The Delaunay neighbours of the last cell.
    pub neighbours: Vec<u32>,
    pub certified: bool,
    /// Whether the tick's cell could be computed at all.
    pub observed: bool,
    /// The pose names a density version the robot does not hold.
    pub density_short: bool,
    /// Scratch for the known positions.
    pub known: Vec<(u32, Vec2)>,
    #[cfg(feature = "planted-bugs")]
    pub bug: Option<super::PlantedBug>,
}

impl Robot {
    pub fn new(id: u32, config: &RobotConfig) -> Self {
        let scenario = &config.scenario;
        let grid =
            NeighbourGrid::for_arena(scenario.arena.x, scenario.arena.y, scenario.robot_count());
        let mut brain = RobotBrain::new(id, scenario, scenario.law);
        brain.share_integrals(config.memo.clone());
        Self {
            id,
            brain,
            density: scenario.density.clone(),
            scenario_density: scenario.density.clone(),
            dynamics: scenario.dynamics,
            arena_diagonal: scenario.rect().diagonal(),
            arena_centre: scenario.rect().center(),
            dt: scenario.time.dt,
            steps: scenario.steps() as u64,
            max_pose_jump: plausible::pose_jump_ticks(scenario.time.dt),
            last_tick: None,
            far_pose: None,
            world_tokens: 0,
            world_gone: false,
            finish_heard: false,
            realtime_wait: config.realtime_wait_duration(),
            position_every: config
                .position_every
                .clamp(1, super::tuning::MAX_POSITION_EVERY),
            watch: Watch::new(grid, START_RADIUS * grid.spacing()),
            positions: BTreeMap::new(),
            ws: BTreeMap::new(),
            members: plausible::Members::default(),
            pose: None,
            last_pose: config.initial_pose(id),
            stage: Stage::Idle,
            timing: Timing::default(),
            stage_wake: None,
            hello_wake: None,
            last_world: Time::ZERO,
            latest: None,
            published: None,
            queries: BTreeMap::new(),
            positions_this_tick: 0,
            heard_in: CellCounts::default(),
            block_missing: None,
            from_delaunay: 0,
            neighbours: Vec::new(),
            certified: false,
            observed: false,
            density_short: false,
            known: Vec::new(),
            #[cfg(feature = "planted-bugs")]
            bug: None,
        }
    }

    /// Whether a neighbour's message of tick `sent` counts at `tick`.
    pub fn fresh(&self, sent: u64, tick: u64) -> bool {
        if self.keeps_stale() && !self.timing.is_lockstep() {
            return true;
        }
        self.timing.fresh(sent, tick)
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
    pub fn density_time(&self, t: f64) -> f64 {
        #[cfg(feature = "planted-bugs")]
        if self.bug == Some(super::PlantedBug::EarlyDensity) {
            return t + self.dt;
        }
        t
    }

    /// Subscribes and watches around where the robot starts, before it
    /// announces itself.
    pub fn declare(&mut self, cx: &mut Ctx<'_>) {
        cx.net(Net::Subscribe(Pattern::Exact(Topic::Pose(self.id))));
        cx.net(Net::WatchTokens(Pattern::Exact(Topic::WorldAlive)));
        let start = self.last_pose.map(|p| {
            let q = Pose::from_array(p).controlled_point(&self.dynamics);
            self.brain.project(q)
        });
        let point = start.unwrap_or(self.arena_centre);
        self.update_watch(cx, [point.x, point.y], self.watch.radius);
    }

    /// Says hello (and keeps saying it until a pose comes).
    pub fn hello(&mut self, cx: &mut Ctx<'_>) {
        cx.net(Net::Put(
            Topic::Hello(self.id),
            Message::Hello(HelloMsg::new(self.id, self.last_pose)),
        ));
        self.hello_wake = Some(cx.now + HELLO_PERIOD);
    }

    pub fn update_watch(&mut self, cx: &mut Ctx<'_>, point: [f64; 2], radius: f64) {
        self.block_missing = None;
        self.watch.update(self.id, point, radius, &mut cx.nets());
    }

    pub fn point(&self) -> Option<Vec2> {
        self.pose
            .map(|(p, _)| Pose::from_array(p.pose).controlled_point(&self.dynamics))
    }

    /// The point the robot's own cell is built around at `tick`: where it
    /// stands, except in real time with positions every K > 1 ticks. There
    /// it is the position it last put on the network, which is the one its
    /// neighbours build their cells with, so that the cells still tile the
    /// arena; it is at most K - 1 ticks old (where it stands, should that
    /// position be older than [`STALE_TICKS`]).
    pub fn generator(&self, tick: u64) -> Option<Vec2> {
        let agreed = self.position_every > 1 && !self.timing.is_lockstep();
        match self.published {
            Some(m) if agreed && m.tick.saturating_add(STALE_TICKS) >= tick => {
                Some(Vec2::new(m.point[0], m.point[1]))
            }
            _ => self.point(),
        }
    }

    pub fn tick(&self) -> Option<u64> {
        self.pose.map(|(p, _)| p.tick)
    }

    /// The earliest time the robot must look again.
    pub fn next_wake(&self) -> Option<Time> {
        let hello = self.hello_wake.filter(|_| self.pose.is_none());
        [self.stage_wake, hello, self.watchdog()]
            .into_iter()
            .flatten()
            .min()
    }

    /// When the robot gives the world up for lost. In real time, from its
    /// pose on: a real robot must not act on a stale pose. In lockstep only
    /// once its command is out: while it waits for its neighbours the world
    /// waits too, and nothing moves.
    fn watchdog(&self) -> Option<Time> {
        let waiting = self.timing.is_lockstep() && self.stage != Stage::Idle;
        self.pose
            .filter(|_| !waiting)
            .map(|_| self.last_world + WORLD_TIMEOUT)
    }

    /// One input; `Some` when the robot is done.
    pub fn handle(&mut self, cx: &mut Ctx<'_>, input: Input<'_>) -> Option<()> {
        match input {
            Input::Message { topic, message } => {
                if !message.fits(&topic) {
                    cx.reject(Rejection::WrongKey);
                    return None;
                }
                match message {
                    Message::Pose(p) if topic == Topic::Pose(self.id) => self.on_pose(cx, p),
                    Message::Clock(c) => return self.on_clock(cx, c),
                    Message::Density(d) => {
                        self.on_density(cx, d);
                    }
                    Message::Position(m) if m.id != self.id => {
                        if self.take_position(cx, m) {
                            self.after_position(cx);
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
            Input::Reply { query, message } => match (self.queries.get_mut(&query), message) {
                (Some(Pending::Density(got)), Message::Density(d)) => {
                    // A flood of replies must not grow without end.
                    if got.len() < plausible::MAX_HEARD {
                        got.push(d.clone());
                    } else {
                        cx.reject(Rejection::TooMany);
                    }
                }
                (Some(Pending::Cells(_)), Message::Position(m)) if m.id != self.id => {
                    if !self.take_position(cx, m) {
                        return None;
                    }
                    if matches!(self.stage, Stage::Completing(_)) {
                        self.after_position(cx);
                    }
                }
                _ => cx.reject(Rejection::WrongKey),
            },
            Input::QueryDone { query } => match self.queries.remove(&query) {
                Some(Pending::Density(got)) => self.synced(cx, got),
                Some(Pending::Cells(tick)) if self.tick() == Some(tick) && !self.fetching(tick) => {
                    self.fetched(cx);
                }
                _ => {}
            },
            Input::Query { query, topic } => {
                if let (Some(own), Some(latest)) = (self.watch.own_topic(self.id), self.latest) {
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
                if alive {
                    self.world_tokens += 1;
                } else {
                    self.world_tokens = self.world_tokens.saturating_sub(1);
                }
                self.world_gone = !alive && self.world_tokens == 0;
                if self.world_gone && self.finish_heard {
                    return Some(());
                }
            }
            Input::Start | Input::Token { .. } | Input::TokenFound { .. } => {}
        }
        None
    }

    /// Keeps a neighbour's position if its tick is plausible and it is not
    /// older than the one held; a new sender only while there is room
    /// (what is dropped is counted). Returns whether it was plausible and
    /// had room.
    fn take_position(&mut self, cx: &mut Ctx<'_>, m: &PositionMsg) -> bool {
        if !self.take_neighbour(cx, m.tick) || !self.take_member(cx, m.id, m.tick) {
            return false;
        }
        let full = self.positions.len() >= plausible::MAX_HEARD;
        let old = match self.positions.entry(m.id) {
            Entry::Occupied(mut e) => {
                let old = e.get().tick;
                if m.tick < old {
                    return true;
                }
                e.insert(*m);
                Some(old)
            }
            Entry::Vacant(_) if full => {
                cx.reject(Rejection::TooMany);
                return false;
            }
            Entry::Vacant(e) => {
                e.insert(*m);
                None
            }
        };
        let now = self.tick();
        if Some(m.tick) == now && old != now {
            self.count_heard(m);
        }
        true
    }

    /// Whether the sender of a neighbour's message of tick `sent` is one the
    /// world's clock named (counted when not).
    fn take_member(&self, cx: &mut Ctx<'_>, id: u32, sent: u64) -> bool {
        match self.members.admits(id, sent) {
            Ok(()) => true,
            Err(why) => {
                cx.reject(why);
                false
            }
        }
    }

    /// A clock named the members of tick `named`: what was taken from
    /// anyone else goes, and the tick's positions are counted again.
    ///
    /// Each clock replaces the last one's members, as its counts do, and
    /// never only a later one: a robot without a pose takes a clock of any
    /// tick, and a forged clock of a far tick that naming nobody would
    /// otherwise keep every neighbour out for good.
    fn new_members(&mut self, named: u64, ids: &[u32]) {
        self.members.tick = Some(named);
        self.members.ids.clear();
        self.members.ids.extend_from_slice(ids);
        if self.keeps_stale() {
            return;
        }
        let members = &self.members;
        let before = (self.positions.len(), self.ws.len());
        self.positions.retain(|id, m| members.keeps(*id, m.tick));
        self.ws.retain(|id, (tick, _)| members.keeps(*id, *tick));
        if (self.positions.len(), self.ws.len()) != before {
            if let Some(tick) = self.tick() {
                self.count_tick(tick);
            }
        }
    }

    /// Whether a neighbour's message of tick `sent` may change anything
    /// (counted when not).
    fn take_neighbour(&self, cx: &mut Ctx<'_>, sent: u64) -> bool {
        // While it fetches a density update, the robot is at the tick of
        // the pose it holds back: its neighbours' positions of that tick
        // are kept for when it computes, not refused as from the future.
        let syncing = match &self.stage {
            Stage::Syncing(p) => Some(p.tick),
            _ => None,
        };
        match plausible::neighbour_tick(self.tick().max(syncing), sent) {
            Ok(()) => true,
            Err(why) => {
                cx.reject(why);
                false
            }
        }
    }

    fn on_wake(&mut self, cx: &mut Ctx<'_>) {
        let now = cx.now;
        if self.pose.is_none() && self.hello_wake.is_some_and(|t| t <= now) {
            self.hello(cx);
        }
        if self.watchdog().is_some_and(|t| t <= now) {
            self.world_lost(cx);
        }
        if self.stage_wake.is_some_and(|t| t <= now) {
            self.stage_wake = None;
            self.stage_due(cx);
        }
    }

    fn on_clock(&mut self, cx: &mut Ctx<'_>, c: &ClockMsg) -> Option<()> {
        let own = self.tick();
        if c.phase == Phase::Finished {
            // A forged `Finished` must not stop a running swarm: honoured
            // at the run's end, or once the world is gone.
            if plausible::finish_now(own, c.tick, self.steps, self.max_pose_jump) || self.world_gone
            {
                return Some(());
            }
            cx.reject(Rejection::EarlyFinish);
            self.finish_heard = true;
            return None;
        }
        if !plausible::clock_tick(own, c.tick, self.max_pose_jump) {
            cx.reject(if own.is_some_and(|t| c.tick > t) {
                Rejection::FutureTick
            } else {
                Rejection::StaleTick
            });
            return None;
        }
        self.last_world = cx.now;
        let was_lockstep = self.timing.is_lockstep();
        self.timing.follow(c.lockstep);
        if was_lockstep && !self.timing.is_lockstep() {
            // A pose taken before the first clock waits as lockstep does,
            // for counts that no real-time clock brings: from now on it
            // waits as real time does, from the pose's arrival (before,
            // the robot skipped that tick).
            if let (Stage::Gathering(_), Some((_, arrived)), None) =
                (&self.stage, self.pose, self.stage_wake)
            {
                self.stage_wake = Some(arrived + self.realtime_wait);
            }
        }
        // Counts older than the robot's pose are stale, and no genuine
        // count runs further ahead than a neighbour's position.
        let current =
            own.is_none_or(|t| c.tick >= t && c.tick <= t.saturating_add(plausible::AHEAD_TICKS));
        if current && matches!(c.phase, Phase::Poses | Phase::Recount) {
            self.new_members(c.tick, &c.members);
        }
        if let Timing::Lockstep(ls) = &mut self.timing {
            if current && matches!(c.phase, Phase::Poses | Phase::Recount) {
                // A tick's counts come with its poses' clock; a recount of
                // the same tick (a robot was lost) replaces them.
                ls.occupancy.clone_from(&c.occupancy);
                ls.counts_tick = Some(c.tick);
                self.block_missing = None;
                self.start_completing(cx, c.tick);
            }
        }
        None
    }

    /// Counts a position of the tick under way.
    pub(super) fn count_heard(&mut self, m: &PositionMsg) {
        self.positions_this_tick += 1;
        let grid = self.watch.grid;
        let p = self.brain.project(Vec2::new(m.point[0], m.point[1]));
        let cell = grid.cell_of([p.x, p.y]);
        let heard = self.heard_in.bump(grid.index(cell));
        if let Some(missing) = self.block_missing.filter(|m| *m > 0) {
            if heard <= self.announced(cell) && self.watch.block().contains(&cell) {
                self.block_missing = Some(missing - 1);
            }
        }
    }

    /// What a new position may let the robot do now.
    fn after_position(&mut self, cx: &mut Ctx<'_>) {
        match self.stage {
            Stage::Completing(k) => self.try_complete(cx, k),
            Stage::Gathering(k) if self.heard_all_again(k) || self.awaits_first_cell(k, cx.now) => {
                self.stage_wake = None;
                self.compute(cx, k, self.watch.radius);
            }
            _ => {}
        }
    }

    /// A neighbour's `w` (or its term for this robot), if there is room.
    fn take_w(&mut self, cx: &mut Ctx<'_>, tick: u64, h: Heard) {
        if !self.take_member(cx, h.id, tick) {
            return;
        }
        let room = self.ws.len() < plausible::MAX_HEARD || self.ws.contains_key(&h.id);
        if !room {
            cx.reject(Rejection::TooMany);
        } else if self.take_neighbour(cx, tick) {
            self.on_w(cx, tick, h);
        }
    }

    fn on_w(&mut self, cx: &mut Ctx<'_>, tick: u64, h: Heard) {
        let newer = self.ws.get(&h.id).is_none_or(|old| tick >= old.0);
        if newer {
            self.ws.insert(h.id, (tick, h));
        }
        if let Stage::WaitingW(k) = self.stage {
            if self.timing.is_lockstep() && self.all_w(k) {
                self.finish(cx, k);
            }
        }
    }

    /// The stage's deadline has come.
    fn stage_due(&mut self, cx: &mut Ctx<'_>) {
        match self.stage.clone() {
            Stage::Gathering(k) if !self.timing.is_lockstep() => {
                self.compute(cx, k, self.watch.radius);
            }
            Stage::Completing(k) => self.recheck(cx, k),
            Stage::Widening { tick, need, cells } => self.rewiden(cx, tick, need, &cells),
            Stage::WaitingW(k) => {
                if self.timing.is_lockstep() && !self.timed_out(cx.now) && !self.all_w(k) {
                    self.stage_wake = Some(cx.now + super::tuning::RECHECK);
                } else {
                    self.finish(cx, k);
                }
            }
            _ => {}
        }
    }

    /// Real time: whether tick `k` is the first one, still waiting for a
    /// certified cell (each new position may bring it).
    fn awaits_first_cell(&self, k: u64, now: Time) -> bool {
        matches!(&self.timing, Timing::Realtime(rt) if rt.awaits_first_cell(k, now))
    }

    /// Real time: whether everyone heard on the ticks before has sent what
    /// its schedule puts on tick `k` or before (every tick's position, with
    /// `position_every` 1).
    pub fn heard_all_again(&self, k: u64) -> bool {
        let Timing::Realtime(rt) = &self.timing else {
            return false;
        };
        let every = self.position_every;
        !rt.heard_last.is_empty()
            && rt.heard_last.iter().all(|&j| {
                self.positions
                    .get(&j)
                    .is_some_and(|m| m.tick >= last_due(j, k, every))
            })
    }

    pub fn all_w(&self, tick: u64) -> bool {
        self.brain
            .integrals()
            .dg_dx_neighbors
            .iter()
            .all(|(j, _)| self.ws.get(j).is_some_and(|w| w.0 == tick))
    }

    /// Lockstep: whether the wait for this tick has lasted too long.
    pub fn timed_out(&self, now: Time) -> bool {
        match &self.timing {
            Timing::Lockstep(ls) => now.since(ls.waiting_since) >= super::tuning::COMPLETE_TIMEOUT,
            Timing::Realtime(_) => false,
        }
    }
}
