//! The world: its state and the tick loop. Start-up (the Zenoh wiring) is
//! in [`start`], the scenario and flag checks in [`setup`], what the world
//! publishes for observers and how operator edits become density updates
//! in [`observers`].

mod observers;
mod setup;
mod start;

pub(crate) use setup::Setup;
pub(crate) use start::run;

use std::collections::{BTreeMap, BTreeSet};
use std::time::{Duration, Instant};

use coverage_dynamics::{apply, Command, Pose};
use coverage_geometry::Vec2;
use coverage_record::Recorder;
use coverage_scenario::Scenario;
use coverage_sim::{min_pairwise_distance, Metrics, Observer};
use coverage_wire::{
    ClaimMsg, ClockMsg, CommandMsg, DensityMsg, EditMsg, HelloMsg, Keys, Message, Phase, PoseMsg,
    WireCommand,
};
use coverage_zenoh::zenoh::pubsub::Publisher;
use coverage_zenoh::zenoh::query::Query;
use coverage_zenoh::zenoh::sample::Locality;
use coverage_zenoh::zenoh::{Session, Wait};
use coverage_zenoh::Traffic;
use tokio::sync::mpsc::UnboundedReceiver;

use crate::outputs::{Outputs, RobotRecord};
use crate::WorldArgs;

#[derive(Debug)]
pub(crate) enum Event {
    Command(CommandMsg),
    Hello(HelloMsg),
    Alive(u32, bool),
    /// A robot started with `--id auto` asks for an id.
    Claim(Query),
    /// An operator's edit of the density.
    Edit(EditMsg),
    /// Someone (a robot that missed an update, a view) asks for every
    /// density update.
    DensityQuery(Query),
}

/// An edit takes effect at the earliest this many ticks after the tick at
/// which the world schedules it, so every robot has it before it starts.
const EDIT_LEAD_TICKS: f64 = 2.0;

struct Member {
    pose: Pose,
    /// The last command received and its tick.
    last: Option<CommandMsg>,
    joined_at: u64,
}

pub(crate) struct World {
    scenario: Scenario,
    args: WorldArgs,
    keys: Keys,
    session: Session,
    traffic: Traffic,
    rx: UnboundedReceiver<Event>,
    members: BTreeMap<u32, Member>,
    hellos: BTreeMap<u32, HelloMsg>,
    alive: BTreeSet<u32>,
    /// Ids handed out to `--id auto` robots (each once).
    claimed: BTreeSet<u32>,
    commands: BTreeMap<u32, CommandMsg>,
    lockstep: bool,
    /// Real time: when each tick's poses went out, and when its last command
    /// arrived (with how many had arrived).
    published: BTreeMap<u64, Instant>,
    arrivals: BTreeMap<u64, (usize, Instant)>,
    /// Robots lost during the run, and the run's time and J as last observed.
    failures: Vec<crate::outputs::Failure>,
    now: f64,
    last_j: f64,
    /// The operator's latest edit not yet scheduled (edits arriving while
    /// one is pending replace it: only the newest wish matters).
    pending_edit: Option<EditMsg>,
    recorder: Option<Recorder>,
    view_pub: Publisher<'static>,
    /// `Σ dt ‖u‖²` so far.
    effort_total: f64,
    /// The live view, kept alive for the run (and `--view-linger`).
    view: Option<crate::view::ViewLink>,
}

impl World {
    fn handle(&mut self, ev: Event) {
        match ev {
            Event::Command(c) => {
                if self.members.contains_key(&c.id) {
                    let newer = self.commands.get(&c.id).is_none_or(|old| c.tick > old.tick);
                    if newer {
                        let a = self.arrivals.entry(c.tick).or_insert((0, Instant::now()));
                        a.0 += 1;
                        a.1 = Instant::now();
                        self.commands.insert(c.id, c);
                    }
                }
            }
            Event::Hello(h) => {
                self.hellos.insert(h.id, h);
            }
            Event::Claim(query) => {
                let id = self.free_id();
                self.claimed.insert(id);
                let bytes = self.traffic.encode(&Message::Claim(ClaimMsg::new(id)));
                match query.reply(self.keys.claim(), bytes).wait() {
                    Ok(()) => {
                        eprintln!("sim-world: granted id {id} to a robot started with --id auto")
                    }
                    Err(e) => eprintln!("sim-world: could not send the grant of id {id}: {e}"),
                }
            }
            Event::Edit(e) => {
                if self.pending_edit.is_some() {
                    eprintln!("sim-world: a newer edit replaces the one not yet scheduled");
                }
                self.pending_edit = Some(e);
            }
            Event::DensityQuery(query) => {
                for u in &self.scenario.density.updates {
                    let bytes = self.traffic.encode(&Message::Density(DensityMsg::from(u)));
                    if let Err(e) = query.reply(self.keys.density(), bytes).wait() {
                        eprintln!("sim-world: could not answer a density query: {e}");
                        break;
                    }
                }
            }
            Event::Alive(id, true) => {
                self.alive.insert(id);
            }
            Event::Alive(id, false) => {
                self.alive.remove(&id);
                if self.members.remove(&id).is_some() {
                    self.failures.push(crate::outputs::Failure {
                        id,
                        killed_at: self.now,
                        j_before: self.last_j,
                        detected_at: None,
                    });
                    eprintln!(
                        "sim-world: robot {id} is gone (liveliness lost); it no longer takes part"
                    );
                }
            }
        }
    }

    /// The lowest id nobody holds, was granted, or announced itself with:
    /// the scenario's poses are used in order, and no id is granted twice.
    fn free_id(&self) -> u32 {
        (0..=u32::MAX)
            .find(|id| {
                !self.claimed.contains(id)
                    && !self.alive.contains(id)
                    && !self.members.contains_key(id)
                    && !self.hellos.contains_key(id)
            })
            .unwrap_or(u32::MAX)
    }

    /// Processes events until `done(self)` or the timeout; returns whether
    /// `done` held.
    async fn pump_until(&mut self, timeout: Duration, done: impl Fn(&World) -> bool) -> bool {
        let end = tokio::time::Instant::now() + timeout;
        loop {
            while let Ok(ev) = self.rx.try_recv() {
                self.handle(ev);
            }
            if done(self) {
                return true;
            }
            match tokio::time::timeout_at(end, self.rx.recv()).await {
                Ok(Some(ev)) => self.handle(ev),
                Ok(None) | Err(_) => return done(self),
            }
        }
    }

    /// Robots that are alive and said hello but are not members yet join
    /// (from the next tick), at their own pose or their scenario pose.
    fn admit(&mut self, tick: u64) {
        let ready: Vec<u32> = self
            .alive
            .iter()
            .copied()
            .filter(|id| !self.members.contains_key(id) && self.hellos.contains_key(id))
            .collect();
        for id in ready {
            let pose = self.hellos[&id]
                .pose
                .or_else(|| self.scenario.robots.initial.get(id as usize).copied())
                .unwrap_or_else(|| {
                    let c = self.scenario.rect().center();
                    [c.x, c.y, 0.0]
                });
            if tick > 0 {
                eprintln!("sim-world: robot {id} joins at tick {tick}");
            }
            self.members.insert(
                id,
                Member {
                    pose: Pose::from_array(pose),
                    last: None,
                    joined_at: tick,
                },
            );
        }
    }

    async fn wait_for_start(&mut self) {
        let expect = self.args.expect.unwrap_or(self.scenario.robot_count());
        let timeout = Duration::from_secs_f64(self.args.start_timeout);
        let ok = self
            .pump_until(timeout, |w| {
                w.alive
                    .iter()
                    .filter(|id| w.hellos.contains_key(id))
                    .count()
                    >= expect
            })
            .await;
        if !ok {
            eprintln!(
                "sim-world: only {} of {expect} robots came within {:.0} s; starting with them",
                self.alive.len(),
                timeout.as_secs_f64()
            );
        }
        self.admit(0);
    }

    async fn put(&self, key: String, m: &Message) -> Result<(), String> {
        let bytes = self.traffic.encode(m);
        self.session
            .put(key, bytes)
            .await
            .map_err(|e| e.to_string())
    }

    async fn clock(&self, tick: u64, phase: Phase) -> Result<(), String> {
        self.clock_with(tick, phase, Vec::new()).await
    }

    async fn clock_with(&self, tick: u64, phase: Phase, occupancy: Vec<u16>) -> Result<(), String> {
        let t = tick as f64 * self.scenario.time.dt;
        let m = Message::Clock(
            ClockMsg::new(
                tick,
                t,
                self.scenario.density.latest_version(),
                phase,
                self.lockstep,
            )
            .with_occupancy(occupancy),
        );
        self.put(self.keys.clock(), &m).await
    }

    /// Robots per neighbourhood cell, from where the members stand (the
    /// cell each one publishes on).
    fn occupancy(&self) -> Vec<u16> {
        let grid = coverage_wire::NeighbourGrid::for_arena(
            self.scenario.arena.x,
            self.scenario.arena.y,
            self.scenario.robot_count(),
        );
        let domain = self.scenario.rect();
        let points: Vec<[f64; 2]> = self
            .members
            .values()
            .map(|m| {
                let p = domain.project(m.pose.controlled_point(&self.scenario.dynamics));
                [p.x, p.y]
            })
            .collect();
        grid.occupancy(&points)
    }

    async fn publish_poses(&self, tick: u64) -> Result<(), String> {
        let t = tick as f64 * self.scenario.time.dt;
        // Lockstep: the clock carries how many robots will publish in each
        // neighbourhood cell, so a robot knows when it has heard them all.
        let counts = if self.lockstep {
            self.occupancy()
        } else {
            Vec::new()
        };
        self.clock_with(tick, Phase::Poses, counts).await?;
        let version = self.scenario.density.latest_version();
        for (id, m) in &self.members {
            let p = m.pose;
            let msg = Message::Pose(PoseMsg::new(tick, t, [p.x, p.y, p.theta], version));
            // Only the robot listens; nothing in this process needs a copy.
            self.session
                .put(self.keys.pose(*id), self.traffic.encode(&msg))
                .allowed_destination(Locality::Remote)
                .await
                .map_err(|e| e.to_string())?;
        }
        Ok(())
    }

    /// Lockstep: waits until every member has sent its command for `tick`
    /// (or `--tick-timeout` passed); returns how many did not. A member
    /// lost meanwhile is not waited for, and its neighbours, who may be
    /// waiting for its position, get the tick's counts again without it.
    async fn await_commands(&mut self, tick: u64) -> Result<usize, String> {
        let end = tokio::time::Instant::now() + Duration::from_secs_f64(self.args.tick_timeout);
        let answered = |w: &World| {
            w.members
                .keys()
                .all(|id| w.commands.get(id).is_some_and(|c| c.tick == tick))
        };
        loop {
            let counted = self.members.len();
            let left = end.saturating_duration_since(tokio::time::Instant::now());
            let done = self
                .pump_until(left, |w| answered(w) || w.members.len() < counted)
                .await;
            if answered(self) || !done {
                break;
            }
            let counts = self.occupancy();
            self.clock_with(tick, Phase::Recount, counts).await?;
        }
        Ok(self
            .members
            .keys()
            .filter(|id| self.commands.get(id).is_none_or(|c| c.tick != tick))
            .count())
    }

    async fn run_ticks(&mut self) -> Result<(), String> {
        let scenario = self.scenario.clone();
        let steps = scenario.steps();
        let dt = scenario.time.dt;
        let dynamics = scenario.dynamics;
        let domain = scenario.rect();
        let mut observer = Observer::new(domain, scenario.quadrature_settings());
        let mut metrics = Metrics::new(dt);
        let mut out = Outputs::new(&scenario, &self.args);
        let hold = self.args.hold_ticks;
        let started = Instant::now();
        for k in 0..=steps {
            let tick = k as u64;
            if self.lockstep {
                // Joins and failures take effect between ticks.
                if let Some(pace) = self.args.pace.filter(|p| *p > 0.0) {
                    let at = started + Duration::from_secs_f64(k as f64 * dt / pace);
                    self.pump_until(at.saturating_duration_since(Instant::now()), |_| false)
                        .await;
                }
                while let Ok(ev) = self.rx.try_recv() {
                    self.handle(ev);
                }
                self.admit(tick);
            } else {
                // Real time: tick k starts at k · dt.
                let at = started + Duration::from_secs_f64(k as f64 * dt);
                self.pump_until(at.saturating_duration_since(Instant::now()), |_| false)
                    .await;
                self.admit(tick);
                if k > 0 {
                    self.step_realtime(tick - 1, hold, &mut out, &mut metrics, &dynamics, dt);
                }
            }
            self.schedule_edit(tick).await?;
            let ids: Vec<u32> = self.members.keys().copied().collect();
            let poses: Vec<Pose> = ids.iter().map(|id| self.members[id].pose).collect();
            // The poses go out first: the world's own observation of the
            // tick (the whole partition, J, the outputs) then overlaps the
            // robots' work instead of lengthening every tick.
            let sent = Instant::now();
            if k < steps {
                self.publish_poses(tick).await?;
            }
            let points: Vec<Vec2> = poses
                .iter()
                .map(|p| p.controlled_point(&dynamics))
                .collect();
            let t = k as f64 * dt;
            let (j, h) = observer
                .observe(&points, &self.scenario.density, t)
                .map_err(|e| format!("observer: {e}"))?;
            let centres: Vec<Vec2> = poses.iter().map(|p| p.position()).collect();
            let outside = centres.iter().any(|c| !domain.contains(*c, 0.0));
            metrics.record_state(k, j, h, min_pairwise_distance(&centres), outside);
            self.now = t;
            self.last_j = j;
            // A lost robot is dropped once no survivor counts it among its
            // Delaunay neighbours any more.
            for f in self.failures.iter_mut().filter(|f| f.detected_at.is_none()) {
                let listed = self
                    .commands
                    .iter()
                    .any(|(rid, c)| self.members.contains_key(rid) && c.neighbors.contains(&f.id));
                if !listed {
                    f.detected_at = Some(t);
                }
            }
            out.record_state(k, t, &ids, &poses, &points, &observer);
            self.publish_view(tick, steps as u64, j, &ids, &poses, &points, &observer)
                .await?;
            if self.args.progress {
                println!("progress {k} {steps}");
            }
            if k == steps {
                break;
            }
            if !self.lockstep {
                self.published.insert(tick, sent);
                continue;
            }
            let missing = self.await_commands(tick).await?;
            let latency = sent.elapsed();
            let (mut effort, mut applied) = (0.0, 0.0);
            for id in &ids {
                let cmd = self.commands.get(id).filter(|c| c.tick == tick).cloned();
                if cmd.is_none() {
                    eprintln!("sim-world: robot {id} did not answer tick {tick} in time; treated as stopped");
                }
                let Some(m) = self.members.get_mut(id) else {
                    continue;
                };
                let (next, a) = apply(&dynamics, m.pose, to_command(cmd.as_ref()), dt);
                m.pose = next;
                if let Some(c) = &cmd {
                    effort += c.u[0] * c.u[0] + c.u[1] * c.u[1];
                    metrics.record_safety(
                        Vec2::new(c.u[0], c.u[1]),
                        Vec2::new(c.nominal[0], c.nominal[1]),
                    );
                    out.record_command(*id, c);
                    if let Some(rec) = &mut self.recorder {
                        rec.command(t, c).map_err(|e| e.to_string())?;
                    }
                } else {
                    out.record_missing(*id);
                }
                applied += a.point_velocity.norm_squared();
                m.last = cmd;
            }
            self.effort_total += effort * dt;
            out.record_tick(latency, missing);
            self.check_partition(tick, &mut out);
            metrics.record_commands(effort, applied);
        }
        out.set_tick_wall(started.elapsed());
        let members: Vec<RobotRecord> = self
            .members
            .iter()
            .map(|(id, m)| RobotRecord {
                id: *id,
                joined_at: m.joined_at,
            })
            .collect();
        out.set_density(&self.scenario.density);
        out.finish(&metrics, &members, &self.failures, self.traffic.rejected())
            .map_err(|e| e.to_string())?;
        Ok(())
    }

    /// Whether the cells the robots computed themselves for `tick` still
    /// partition the arena (all failures detected, every member answered).
    fn check_partition(&self, tick: u64, out: &mut Outputs) {
        if self.failures.iter().any(|f| f.detected_at.is_none()) {
            return;
        }
        let areas: Vec<f64> = self
            .members
            .keys()
            .filter_map(|id| self.commands.get(id))
            .filter(|c| c.tick == tick)
            .map(|c| c.cell_area)
            .collect();
        if areas.len() == self.members.len() && !areas.is_empty() {
            let total: f64 = areas.iter().sum();
            out.record_partition(
                (total - self.scenario.rect().area()).abs() / self.scenario.rect().area(),
            );
        }
    }

    /// Real time: applies the commands for `tick` (reusing a late robot's
    /// last command for at most `hold` ticks, then zero) and steps.
    fn step_realtime(
        &mut self,
        tick: u64,
        hold: u64,
        out: &mut Outputs,
        metrics: &mut Metrics,
        dynamics: &coverage_dynamics::DynamicsParams,
        dt: f64,
    ) {
        let (mut effort, mut applied) = (0.0, 0.0);
        let mut late = 0;
        let ids: Vec<u32> = self.members.keys().copied().collect();
        for id in ids {
            let latest = self.commands.get(&id).cloned();
            let on_time = latest.as_ref().is_some_and(|c| c.tick == tick);
            let usable = latest.filter(|c| c.tick + hold >= tick);
            if !on_time {
                late += 1;
            }
            let Some(m) = self.members.get_mut(&id) else {
                continue;
            };
            if m.joined_at > tick {
                continue;
            }
            let (next, a) = apply(dynamics, m.pose, to_command(usable.as_ref()), dt);
            m.pose = next;
            if let Some(c) = &usable {
                effort += c.u[0] * c.u[0] + c.u[1] * c.u[1];
                metrics.record_safety(
                    Vec2::new(c.u[0], c.u[1]),
                    Vec2::new(c.nominal[0], c.nominal[1]),
                );
                if on_time {
                    out.record_command(id, c);
                    if let Some(rec) = &mut self.recorder {
                        if let Err(e) = rec.command(tick as f64 * dt, c) {
                            eprintln!("sim-world: recording: {e}; recording stops");
                            self.recorder = None;
                        }
                    }
                }
            } else {
                out.record_missing(id);
            }
            applied += a.point_velocity.norm_squared();
        }
        let latency = match (self.published.remove(&tick), self.arrivals.remove(&tick)) {
            (Some(sent), Some((_, last))) if late == 0 => {
                Some(last.saturating_duration_since(sent))
            }
            _ => None,
        };
        self.effort_total += effort * dt;
        out.record_realtime_tick(late, latency);
        self.check_partition(tick, out);
        metrics.record_commands(effort, applied);
    }
}

fn to_command(c: Option<&CommandMsg>) -> Command {
    match c.map(|c| c.command) {
        Some(WireCommand::Velocity(u)) => Command::Velocity(Vec2::new(u[0], u[1])),
        Some(WireCommand::Unicycle { v, omega }) => Command::Unicycle { v, omega },
        _ => Command::Velocity(Vec2::zeros()),
    }
}
