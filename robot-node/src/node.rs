//! The robot's event loop.

use std::collections::HashMap;
use std::time::{Duration, Instant};

use coverage_dynamics::{Command, Pose};
use coverage_geometry::Vec2;
use coverage_laws::LawStatus;
use coverage_robot::RobotBrain;
use coverage_scenario::Scenario;
use coverage_wire::{
    AckMsg, ClockMsg, CommandMsg, DensityMsg, HelloMsg, Keys, Message, NetStats, Phase, PoseMsg,
    PositionMsg, WMsg, WireCommand,
};
use coverage_zenoh::zenoh::query::{ConsolidationMode, QueryTarget};
use coverage_zenoh::zenoh::Session;
use coverage_zenoh::{subscribe, Traffic};
use tokio::sync::mpsc::{unbounded_channel, UnboundedSender};

use crate::neighbourhood::Neighbourhood;
use crate::setup::{claim_id, refuse_duplicate, Setup};

/// What the Zenoh callbacks hand to the loop.
#[derive(Debug)]
pub(crate) enum Event {
    Pose(PoseMsg),
    Clock(ClockMsg),
    Position(PositionMsg),
    W(WMsg),
    Density(DensityMsg),
}

/// Positions older than this many ticks are stale (real time).
const STALE_TICKS: u64 = 3;
/// How long a query for farther cells may take.
const QUERY_TIMEOUT: Duration = Duration::from_millis(500);
/// Silence from the world after which a robot stops and waits for it.
const WORLD_TIMEOUT: Duration = Duration::from_secs(1);
/// How often a robot repeats its hello until the world answers.
const HELLO_PERIOD: Duration = Duration::from_millis(200);
/// Ticks of comfortable slack before the watched radius shrinks.
const SHRINK_AFTER: u32 = 10;
/// The watched radius to start with, in mean robot spacings (an interior
/// Voronoi cell needs about 1.4).
const START_RADIUS: f64 = 1.6;
/// Margins on the radius the certificate asks for: grow to 1.1× it, shrink
/// when the radius exceeds 1.3× it, to 1.15× it.
const GROW: f64 = 1.1;
const SHRINK_ABOVE: f64 = 1.3;
const SHRINK_TO: f64 = 1.15;

struct Robot {
    id: u32,
    scenario: Scenario,
    keys: Keys,
    session: Session,
    traffic: Traffic,
    tx: UnboundedSender<Event>,
    brain: RobotBrain,
    nb: Neighbourhood,
    positions: HashMap<u32, PositionMsg>,
    ws: HashMap<u32, WMsg>,
    pose: Option<(PoseMsg, Instant)>,
    lockstep: bool,
    stage: Stage,
    /// When the loop must look again (real-time deadline, or a lockstep
    /// re-check while positions are still missing).
    deadline: Option<tokio::time::Instant>,
    /// The last barrier's occupancy counts and when it came.
    occupancy: Vec<u16>,
    barrier_at: Instant,
    positions_this_tick: u32,
    from_delaunay: u32,
    slack_ticks: u32,
    certified: bool,
    /// Lockstep: whether every robot the barrier announced was heard.
    complete: bool,
    /// Real time: the robots heard last tick; once all of them have sent
    /// this tick's position the robot computes without waiting for the
    /// deadline.
    heard_last: Vec<u32>,
    realtime_wait: Duration,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Stage {
    Idle,
    /// Position out; waiting for the barrier (lockstep) or the deadline.
    Gathering(u64),
    /// Lockstep: barrier seen; waiting until every robot the occupancy
    /// counts announce in the watched cells has been heard.
    Completing(u64),
    /// `w` out; waiting for every Delaunay neighbour's `w` (or the deadline).
    WaitingW(u64),
}

/// Lockstep: how often to look again (and query the cells still short of
/// their count) while positions are missing.
const RECHECK: Duration = Duration::from_millis(25);
/// Lockstep: how long to wait for missing positions or `w`s before going on
/// with what was heard (the cell is then reported uncertified).
const COMPLETE_TIMEOUT: Duration = Duration::from_secs(2);

pub(crate) async fn run(setup: Setup) -> Result<(), String> {
    let session = coverage_zenoh::zenoh::open(setup.config.clone())
        .await
        .map_err(|e| format!("cannot open a Zenoh session: {e}"))?;
    let (tx, mut rx) = unbounded_channel();
    let traffic = Traffic::default();
    let keys = setup.keys.clone();
    let id = match setup.id {
        Some(id) => id,
        None => {
            let id = claim_id(&session, &keys, &traffic).await?;
            eprintln!("robot-node: the world granted id {id}");
            id
        }
    };
    let initial_pose = setup.initial_pose(id);
    let law = setup.scenario.law;
    let mut robot = Robot {
        id,
        brain: RobotBrain::new(id, &setup.scenario, law),
        nb: Neighbourhood::new(
            setup.grid,
            keys.clone(),
            id,
            START_RADIUS * setup.grid.spacing(),
        ),
        scenario: setup.scenario.clone(),
        keys: keys.clone(),
        session: session.clone(),
        traffic: traffic.clone(),
        tx: tx.clone(),
        positions: HashMap::new(),
        ws: HashMap::new(),
        pose: None,
        lockstep: true,
        stage: Stage::Idle,
        deadline: None,
        occupancy: Vec::new(),
        barrier_at: Instant::now(),
        positions_this_tick: 0,
        from_delaunay: 0,
        slack_ticks: 0,
        certified: false,
        complete: true,
        heard_last: Vec::new(),
        realtime_wait: Duration::from_secs_f64(setup.realtime_wait * setup.scenario.time.dt),
    };
    // Own pose, density updates and the clock.
    let tx1 = tx.clone();
    let _pose_sub = subscribe(&session, keys.pose(id), &traffic, move |m| match m {
        Message::Pose(p) => {
            let _ = tx1.send(Event::Pose(p));
            true
        }
        _ => false,
    })
    .await?;
    let tx3 = tx.clone();
    let _density_sub = subscribe(&session, keys.density(), &traffic, move |m| match m {
        Message::Density(d) => {
            let _ = tx3.send(Event::Density(d));
            true
        }
        _ => false,
    })
    .await?;
    let tx2 = tx.clone();
    let _clock_sub = subscribe(&session, keys.clock(), &traffic, move |m| match m {
        Message::Clock(c) => {
            let _ = tx2.send(Event::Clock(c));
            true
        }
        _ => false,
    })
    .await?;
    // Subscribe around where the robot starts, before announcing itself.
    let start =
        initial_pose.map(|p| Pose::from_array(p).controlled_point(&robot.scenario.dynamics));
    let start_point = start.map(|p| [p.x, p.y]).unwrap_or([
        0.5 * (robot.scenario.arena.x[0] + robot.scenario.arena.x[1]),
        0.5 * (robot.scenario.arena.y[0] + robot.scenario.arena.y[1]),
    ]);
    let radius = robot.nb.radius;
    robot
        .nb
        .update(&session, start_point, radius, &traffic, &tx)
        .await?;
    let mut hello = traffic.encode(&Message::Hello(HelloMsg::new(id, initial_pose)));
    let mut last_world = tokio::time::Instant::now();
    refuse_duplicate(&session, &keys, id).await?;
    session
        .put(keys.hello(id), hello.clone())
        .await
        .map_err(|e| e.to_string())?;
    let _token = session
        .liveliness()
        .declare_token(keys.alive(id))
        .await
        .map_err(|e| e.to_string())?;

    loop {
        // Until the world answers with a pose, say hello again now and then:
        // a put made before the session reached its router is lost.
        if robot.pose.is_none() && robot.deadline.is_none() {
            robot.deadline = Some(tokio::time::Instant::now() + HELLO_PERIOD);
        }
        // A real robot must not drive blind: if the world falls silent, the
        // robot drops its pose (sending nothing: it commands no motion) and
        // says hello again, with its last pose, until a world answers.
        let watchdog = last_world + WORLD_TIMEOUT;
        let ev = match robot.deadline {
            Some(d) => tokio::select! {
                ev = rx.recv() => ev,
                _ = tokio::time::sleep_until(d) => {
                    robot.deadline = None;
                    if robot.pose.is_none() {
                        session.put(keys.hello(id), hello.clone()).await.map_err(|e| e.to_string())?;
                    } else {
                        robot.on_deadline().await?;
                    }
                    continue;
                }
            },
            None => tokio::select! {
                ev = rx.recv() => ev,
                _ = tokio::time::sleep_until(watchdog), if robot.pose.is_some() => {
                    if let Some((p, _)) = robot.pose.take() {
                        eprintln!(
                            "robot-node {id}: no word from the world for {:.1} s after tick {}; commanding no motion until it returns",
                            WORLD_TIMEOUT.as_secs_f64(),
                            p.tick
                        );
                        hello = traffic.encode(&Message::Hello(HelloMsg::new(id, Some(p.pose))));
                        robot.stage = Stage::Idle;
                        // A world that comes back starts its own clock.
                        robot.positions.clear();
                        robot.ws.clear();
                    }
                    continue;
                }
            },
        };
        if !matches!(
            ev,
            Some(Event::Position(_) | Event::W(_) | Event::Density(_))
        ) {
            last_world = tokio::time::Instant::now();
        }
        let Some(ev) = ev else { return Ok(()) };
        match ev {
            Event::Pose(p) => robot.on_pose(p).await?,
            Event::Density(d) => {
                robot.on_density(&d);
            }
            Event::Clock(c) => {
                if c.phase == Phase::Finished {
                    return Ok(());
                }
                robot.on_clock(c).await?;
            }
            Event::Position(m) => {
                robot.on_position(m);
                match robot.stage {
                    Stage::Completing(k) => robot.try_complete(k, false).await?,
                    Stage::Gathering(k) if !robot.lockstep && robot.heard_all_again(k) => {
                        robot.deadline = None;
                        robot.after_positions(k).await?;
                        if let Stage::WaitingW(_) = robot.stage {
                            robot.deadline =
                                Some(tokio::time::Instant::now() + robot.realtime_wait / 2);
                        }
                    }
                    _ => {}
                }
            }
            Event::W(m) => {
                let newer = robot.ws.get(&m.id).is_none_or(|old| m.tick >= old.tick);
                if newer {
                    robot.ws.insert(m.id, m);
                }
                if let Stage::WaitingW(k) = robot.stage {
                    if robot.lockstep && robot.all_w(k) {
                        robot.finish(k).await?;
                    }
                }
            }
        }
    }
}

impl Robot {
    fn point(&self) -> Option<Vec2> {
        self.pose
            .map(|(p, _)| Pose::from_array(p.pose).controlled_point(&self.scenario.dynamics))
    }

    fn tick(&self) -> Option<u64> {
        self.pose.map(|(p, _)| p.tick)
    }

    fn on_position(&mut self, m: PositionMsg) {
        let newer = self
            .positions
            .get(&m.id)
            .is_none_or(|old| m.tick >= old.tick);
        if newer {
            if Some(m.tick) == self.tick() {
                self.positions_this_tick += 1;
            }
            self.positions.insert(m.id, m);
        }
    }

    /// Takes a density update if it is the next version; returns whether
    /// it did. Anything else (a repeat, a gap, an invalid update) is left:
    /// a gap is closed by [`Robot::sync_density`] when a pose asks for a
    /// version the robot lacks.
    fn on_density(&mut self, d: &DensityMsg) -> bool {
        let density = &mut self.scenario.density;
        if d.version != density.latest_version() + 1 {
            return false;
        }
        match density.push_update(d.to_update()) {
            Ok(()) => true,
            Err(e) => {
                eprintln!(
                    "robot-node {}: density update {} refused: {e}",
                    self.id, d.version
                );
                false
            }
        }
    }

    /// Asks the world for every density update and takes the ones missing,
    /// until the robot holds `version` (or the query times out).
    async fn sync_density(&mut self, version: u32) {
        let query = self
            .session
            .get(self.keys.density())
            .target(QueryTarget::All)
            .consolidation(ConsolidationMode::None)
            .timeout(QUERY_TIMEOUT);
        let mut updates = Vec::new();
        if let Ok(replies) = query.await {
            while let Ok(reply) = replies.recv_async().await {
                if let Ok(sample) = reply.result() {
                    if let Some(Message::Density(d)) = self.traffic.decode_sample(sample) {
                        updates.push(d);
                    }
                }
            }
        }
        updates.sort_by_key(|d| d.version);
        for d in &updates {
            self.on_density(d);
        }
        let have = self.scenario.density.latest_version();
        if have < version {
            eprintln!(
                "robot-node {}: the pose asks for density version {version}, the world gave up to {have}; computing with {have}",
                self.id
            );
        }
    }

    async fn on_pose(&mut self, p: PoseMsg) -> Result<(), String> {
        if self.tick().is_some_and(|t| p.tick <= t) {
            return Ok(()); // stale or duplicate
        }
        // The world announces an update before the first pose that names
        // its version; one still in flight is fetched before computing.
        if p.density_version > self.scenario.density.latest_version() {
            self.sync_density(p.density_version).await;
        }
        self.pose = Some((p, Instant::now()));
        let point = self.point().unwrap_or_else(Vec2::zeros);
        let projected = self.brain.project(point);
        self.nb
            .update(
                &self.session,
                [projected.x, projected.y],
                self.nb.radius,
                &self.traffic,
                &self.tx,
            )
            .await?;
        // Positions of this tick that arrived before our pose count too.
        self.positions_this_tick =
            self.positions.values().filter(|m| m.tick == p.tick).count() as u32;
        let msg = Message::Position(PositionMsg::new(self.id, p.tick, [point.x, point.y]));
        self.nb.publish(&self.session, &msg, &self.traffic).await?;
        self.stage = Stage::Gathering(p.tick);
        if self.lockstep {
            self.ack(p.tick, Phase::Poses).await?;
        } else {
            self.deadline = Some(tokio::time::Instant::now() + self.realtime_wait);
        }
        Ok(())
    }

    async fn on_clock(&mut self, c: ClockMsg) -> Result<(), String> {
        self.lockstep = c.lockstep;
        match (c.phase, self.stage) {
            (Phase::PositionsComplete, Stage::Gathering(k)) if k == c.tick => {
                self.occupancy = c.occupancy;
                self.barrier_at = Instant::now();
                self.stage = Stage::Completing(k);
                self.try_complete(k, false).await
            }
            (Phase::WComplete, Stage::WaitingW(k)) if k == c.tick && self.all_w(k) => {
                self.finish(k).await
            }
            _ => Ok(()),
        }
    }

    async fn on_deadline(&mut self) -> Result<(), String> {
        match self.stage {
            Stage::Gathering(k) if !self.lockstep => {
                self.after_positions(k).await?;
                if let Stage::WaitingW(_) = self.stage {
                    self.deadline = Some(tokio::time::Instant::now() + self.realtime_wait / 2);
                }
                Ok(())
            }
            Stage::Completing(k) => self.try_complete(k, true).await,
            Stage::WaitingW(k) => {
                if self.lockstep && self.barrier_at.elapsed() < COMPLETE_TIMEOUT && !self.all_w(k) {
                    self.deadline = Some(tokio::time::Instant::now() + RECHECK);
                    return Ok(());
                }
                self.finish(k).await
            }
            _ => Ok(()),
        }
    }

    /// Cells of the watched block, with how many robots each should hold
    /// (by the barrier's counts) and how many of them were heard.
    fn shortfall(
        &self,
        tick: u64,
        cells: &[coverage_wire::CellKey],
    ) -> Vec<coverage_wire::CellKey> {
        let grid = self.nb.grid;
        let own = self
            .point()
            .map(|p| self.brain.project(p))
            .map(|p| grid.cell_of([p.x, p.y]));
        let mut heard: HashMap<usize, u16> = HashMap::new();
        for m in self.positions.values().filter(|m| m.tick == tick) {
            let p = self.brain.project(Vec2::new(m.point[0], m.point[1]));
            *heard
                .entry(grid.index(grid.cell_of([p.x, p.y])))
                .or_default() += 1;
        }
        cells
            .iter()
            .copied()
            .filter(|c| {
                let i = grid.index(*c);
                let mut expected = self.occupancy.get(i).copied().unwrap_or(0);
                if own == Some(*c) {
                    expected = expected.saturating_sub(1);
                }
                heard.get(&i).copied().unwrap_or(0) < expected
            })
            .collect()
    }

    /// Lockstep: computes once every robot of the watched cells has been
    /// heard; on a re-check, queries the cells still short first.
    async fn try_complete(&mut self, tick: u64, recheck: bool) -> Result<(), String> {
        let block = self.nb.block();
        let mut short = self.shortfall(tick, &block);
        if !short.is_empty() && recheck {
            self.fetch(&short).await;
            short = self.shortfall(tick, &block);
        }
        if short.is_empty() || self.barrier_at.elapsed() >= COMPLETE_TIMEOUT {
            self.complete = short.is_empty();
            if !short.is_empty() {
                eprintln!("robot-node {}: tick {tick}: still missing robots in {} cells after {COMPLETE_TIMEOUT:?}; going on", self.id, short.len());
            }
            self.deadline = None;
            return self.after_positions(tick).await;
        }
        self.deadline = Some(tokio::time::Instant::now() + RECHECK);
        Ok(())
    }

    /// Real time: whether everyone heard last tick has sent tick `k`.
    fn heard_all_again(&self, k: u64) -> bool {
        !self.heard_last.is_empty()
            && self
                .heard_last
                .iter()
                .all(|j| self.positions.get(j).is_some_and(|m| m.tick >= k))
    }

    fn all_w(&self, tick: u64) -> bool {
        self.brain
            .integrals()
            .dg_dx_neighbors
            .iter()
            .all(|(j, _)| self.ws.get(j).is_some_and(|w| w.tick == tick))
    }

    async fn ack(&self, tick: u64, phase: Phase) -> Result<(), String> {
        let bytes = self
            .traffic
            .encode(&Message::Ack(AckMsg::new(self.id, tick, phase)));
        self.session
            .put(self.keys.ack(self.id), bytes)
            .await
            .map_err(|e| e.to_string())
    }

    fn known(&self, tick: u64) -> Vec<(u32, Vec2)> {
        self.positions
            .values()
            .filter(|m| {
                if self.lockstep {
                    m.tick == tick
                } else {
                    m.tick + STALE_TICKS >= tick
                }
            })
            .map(|m| (m.id, Vec2::new(m.point[0], m.point[1])))
            .collect()
    }

    /// Every robot's latest position in `cells`, by query.
    async fn fetch(&mut self, cells: &[coverage_wire::CellKey]) {
        for c in cells {
            let query = self
                .session
                .get(self.keys.neighbourhood_cell(*c))
                .target(QueryTarget::All)
                .consolidation(ConsolidationMode::None)
                .timeout(QUERY_TIMEOUT);
            let Ok(replies) = query.await else {
                continue;
            };
            while let Ok(reply) = replies.recv_async().await {
                if let Ok(sample) = reply.result() {
                    if let Some(Message::Position(m)) =
                        self.traffic.decode_robot_sample(sample, &self.keys)
                    {
                        if m.id != self.id {
                            self.on_position(m);
                        }
                    }
                }
            }
        }
    }

    /// Cell (certified, fetching farther cells if needed), integrals, and
    /// then either the `w` exchange or the command.
    async fn after_positions(&mut self, tick: u64) -> Result<(), String> {
        let Some((p, _)) = self.pose else {
            return Ok(());
        };
        let own = self.point().unwrap_or_else(Vec2::zeros);
        let site = self.brain.project(own);
        let site_a = [site.x, site.y];
        let mut radius = self.nb.radius;
        let mut known = self.known(tick);
        let mut obs = self.brain.locate(own, &known, radius).ok();
        let arena = self.scenario.rect().diagonal();
        // The safety barriers need every robot within their reach too.
        let floor = GROW * self.brain.safety_reach();
        while let Some(o) = obs {
            if (o.certified && radius >= floor) || radius > 2.0 * arena {
                break;
            }
            let need = (GROW * o.required_radius).max(radius * 1.25).max(floor);
            if self.lockstep {
                // Query the farther cells until they hold as many robots as
                // the barrier's counts say (or the time runs out).
                let cells = self.nb.cells_beyond(site_a, need);
                let mut short = cells.clone();
                while !short.is_empty() {
                    self.fetch(&short).await;
                    short = self.shortfall(tick, &cells);
                    if self.barrier_at.elapsed() >= COMPLETE_TIMEOUT {
                        break;
                    }
                    if !short.is_empty() {
                        tokio::time::sleep(RECHECK).await;
                    }
                }
                known = self.known(tick);
            }
            radius = need;
            obs = self.brain.locate(own, &known, radius).ok();
            if !self.lockstep {
                break;
            }
        }
        // A cell is certified only if nobody the counts announced is missing.
        self.certified = obs.is_some_and(|o| o.certified) && (self.complete || !self.lockstep);
        // Watch as far as this tick needed; narrow after a comfortable spell.
        if let Some(o) = obs {
            if radius > SHRINK_ABOVE * o.required_radius.max(floor) {
                self.slack_ticks += 1;
            } else {
                self.slack_ticks = 0;
            }
            if self.slack_ticks > SHRINK_AFTER {
                radius = (SHRINK_TO * o.required_radius).max(floor);
                self.slack_ticks = 0;
            }
        }
        if radius != self.nb.radius {
            // Declared now, before this tick's command: causally before the
            // next tick's positions at the router.
            self.nb
                .update(&self.session, site_a, radius, &self.traffic, &self.tx)
                .await?;
        }
        if obs.is_some() {
            self.brain.integrate(&self.scenario.density, p.time);
        }
        if !self.lockstep {
            self.heard_last = self
                .positions
                .values()
                .filter(|m| m.tick == tick)
                .map(|m| m.id)
                .collect();
        }
        let neighbours = self.brain.cell().neighbors();
        self.from_delaunay = self
            .positions
            .values()
            .filter(|m| m.tick == tick && neighbours.binary_search(&m.id).is_ok())
            .count() as u32;
        if self.brain.law().kind.needs_neighbor_w() {
            let w = self.brain.w();
            let msg = Message::W(WMsg::new(self.id, tick, [w.x, w.y]));
            self.nb.publish(&self.session, &msg, &self.traffic).await?;
            self.stage = Stage::WaitingW(tick);
            if self.lockstep {
                self.ack(tick, Phase::PositionsComplete).await?;
                self.barrier_at = Instant::now();
                self.deadline = Some(tokio::time::Instant::now() + RECHECK);
                if self.all_w(tick) {
                    return self.finish(tick).await;
                }
            }
            return Ok(());
        }
        self.finish(tick).await
    }

    async fn finish(&mut self, tick: u64) -> Result<(), String> {
        let Some((p, arrived)) = self.pose else {
            return Ok(());
        };
        self.stage = Stage::Idle;
        self.deadline = None;
        let pose = Pose::from_array(p.pose);
        let neighbours = self
            .brain
            .integrals()
            .dg_dx_neighbors
            .iter()
            .map(|(j, _)| *j)
            .collect::<Vec<_>>();
        let neighbor_w: Vec<(u32, Vec2)> = neighbours
            .iter()
            .filter_map(|j| self.ws.get(j))
            .filter(|m| {
                if self.lockstep {
                    m.tick == tick
                } else {
                    m.tick + STALE_TICKS >= tick
                }
            })
            .map(|m| (m.id, Vec2::new(m.w[0], m.w[1])))
            .collect();
        let d = self.brain.decide(pose, &neighbor_w);
        let command = match d.command {
            Command::Velocity(u) => WireCommand::Velocity([u.x, u.y]),
            Command::Unicycle { v, omega } => WireCommand::Unicycle { v, omega },
        };
        let status = match d.status {
            LawStatus::Ok => 0,
            LawStatus::Infeasible => 1,
            LawStatus::Failed | LawStatus::NotLocal => 2,
            LawStatus::Unsafe => 5,
            LawStatus::MissingNeighborData => 3,
            LawStatus::Degenerate => 4,
        };
        let stats = NetStats::new(
            self.positions_this_tick,
            self.from_delaunay,
            self.traffic.bytes_in(),
            self.traffic.bytes_out(),
            self.traffic.rejected(),
        );
        let msg = CommandMsg::new(
            self.id,
            tick,
            command,
            [d.u.x, d.u.y],
            [d.nominal.x, d.nominal.y],
            d.delta,
            self.brain.integrals().j,
            status,
            self.certified,
            self.brain.cell().area(),
            arrived.elapsed().as_micros().min(u32::MAX as u128) as u32,
            self.brain.cell().neighbors(),
            stats,
            self.scenario.density.version_at(p.time),
        );
        let bytes = self.traffic.encode(&Message::Command(msg));
        self.session
            .put(self.keys.command(self.id), bytes)
            .await
            .map_err(|e| e.to_string())
    }
}
