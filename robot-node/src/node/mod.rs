//! The robot's event loop. What it does with density updates is in
//! [`density`], the lockstep bookkeeping of who has been heard in
//! [`counts`], and the step itself (cell, integrals, law, command) in
//! [`step`].

mod counts;
mod density;
mod step;

use std::collections::HashMap;
use std::time::{Duration, Instant};

use coverage_dynamics::Pose;
use coverage_geometry::Vec2;
use coverage_robot::RobotBrain;
use coverage_scenario::Scenario;
use coverage_wire::{
    ClockMsg, DensityMsg, HelloMsg, Keys, Message, Phase, PoseMsg, PositionMsg, WMsg,
};
use coverage_zenoh::zenoh::sample::Locality;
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
/// Real time: ticks in a row with an uncertified cell before the watched
/// radius grows.
const GROW_AFTER: u32 = 3;
/// The watched radius to start with, in mean robot spacings. An interior
/// Voronoi cell needs about 1.4 (times [`GROW`]); a robot narrows it at its
/// first certified cell. A wider start costs at once: at 3.2 spacings the
/// first ticks of a 100-robot swarm brought each robot several times the
/// positions it needs, with their keys still to declare, and ran late.
const START_RADIUS: f64 = 2.0;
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
    /// Lockstep: the latest occupancy counts and their tick.
    occupancy: Vec<u16>,
    counts_tick: Option<u64>,
    /// Lockstep: when the robot started waiting for the robots the counts
    /// announce (or, Lee–Neumann, for its neighbours' `w`).
    waiting_since: Instant,
    positions_this_tick: u32,
    from_delaunay: u32,
    slack_ticks: u32,
    /// Real time: consecutive ticks whose cell came out uncertified.
    short_ticks: u32,
    /// Whether a cell has been certified since the robot started watching
    /// [`START_RADIUS`].
    settled: bool,
    certified: bool,
    /// Lockstep: whether every robot the counts announced was heard.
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
    /// Position out; waiting for the tick's counts (lockstep) or the
    /// deadline.
    Gathering(u64),
    /// Lockstep: counts known; waiting until every robot they announce in
    /// the watched cells has been heard.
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
        counts_tick: None,
        waiting_since: Instant::now(),
        positions_this_tick: 0,
        from_delaunay: 0,
        slack_ticks: 0,
        short_ticks: 0,
        settled: false,
        certified: false,
        complete: true,
        heard_last: Vec::new(),
        realtime_wait: Duration::from_secs_f64(setup.realtime_wait * setup.scenario.time.dt),
    };
    // Own pose, density updates and the clock, each key with its one kind
    // of message.
    let forward = |key: String, pick: fn(Message) -> Option<Event>| {
        let tx = tx.clone();
        subscribe(&session, key, &traffic, move |m| match pick(m) {
            Some(ev) => {
                let _ = tx.send(ev);
                true
            }
            None => false,
        })
    };
    let _pose_sub = forward(keys.pose(id), |m| match m {
        Message::Pose(p) => Some(Event::Pose(p)),
        _ => None,
    })
    .await?;
    let _density_sub = forward(keys.density(), |m| match m {
        Message::Density(d) => Some(Event::Density(d)),
        _ => None,
    })
    .await?;
    let _clock_sub = forward(keys.clock(), |m| match m {
        Message::Clock(c) => Some(Event::Clock(c)),
        _ => None,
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
        .allowed_destination(Locality::Remote)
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
                        session.put(keys.hello(id), hello.clone()).allowed_destination(Locality::Remote).await.map_err(|e| e.to_string())?;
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
        self.nb.forget(&self.session, p.tick).await;
        // Positions of this tick that arrived before our pose count too.
        self.positions_this_tick =
            self.positions.values().filter(|m| m.tick == p.tick).count() as u32;
        let msg = Message::Position(PositionMsg::new(self.id, p.tick, [point.x, point.y]));
        self.nb.publish(&self.session, &msg, &self.traffic).await?;
        self.stage = Stage::Gathering(p.tick);
        if self.lockstep {
            self.start_completing(p.tick).await?;
        } else {
            self.deadline = Some(tokio::time::Instant::now() + self.realtime_wait);
        }
        Ok(())
    }

    async fn on_clock(&mut self, c: ClockMsg) -> Result<(), String> {
        self.lockstep = c.lockstep;
        // Counts older than the robot's pose are stale.
        let current = self.tick().is_none_or(|t| c.tick >= t);
        if c.lockstep && current && matches!(c.phase, Phase::Poses | Phase::Recount) {
            // A tick's counts come with its poses' clock; a recount of the
            // same tick (a robot was lost) replaces them.
            self.occupancy = c.occupancy;
            self.counts_tick = Some(c.tick);
            return self.start_completing(c.tick).await;
        }
        Ok(())
    }

    /// Lockstep: once the robot's position of tick `k` is out and the
    /// tick's counts are known (in either order), it waits for everyone
    /// they announce in its watched cells.
    async fn start_completing(&mut self, k: u64) -> Result<(), String> {
        if self.counts_tick != Some(k) {
            return Ok(());
        }
        match self.stage {
            Stage::Gathering(t) if t == k => {
                self.waiting_since = Instant::now();
                self.stage = Stage::Completing(k);
                self.try_complete(k, false).await
            }
            Stage::Completing(t) if t == k => self.try_complete(k, false).await,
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
                if self.lockstep
                    && self.waiting_since.elapsed() < COMPLETE_TIMEOUT
                    && !self.all_w(k)
                {
                    self.deadline = Some(tokio::time::Instant::now() + RECHECK);
                    return Ok(());
                }
                self.finish(k).await
            }
            _ => Ok(()),
        }
    }
}
