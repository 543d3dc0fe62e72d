//! The world's loop.

use std::collections::{BTreeMap, BTreeSet};
use std::time::{Duration, Instant};

use coverage_density::DensityUpdate;
use coverage_dynamics::{apply, Command, Pose};
use coverage_geometry::Vec2;
use coverage_record::Recorder;
use coverage_scenario::Scenario;
use coverage_sim::{min_pairwise_distance, Metrics, Observer};
use coverage_wire::{
    AckMsg, ClaimMsg, ClockMsg, CommandMsg, DensityMsg, EditMsg, HelloMsg, Keys, Message, Phase,
    PoseMsg, ViewMsg, ViewRobot, WireCommand, MAX_PAYLOAD,
};
use coverage_zenoh::zenoh::pubsub::Publisher;
use coverage_zenoh::zenoh::query::Query;
use coverage_zenoh::zenoh::sample::SampleKind;
use coverage_zenoh::zenoh::{Session, Wait};
use coverage_zenoh::Traffic;
use tokio::sync::mpsc::{unbounded_channel, UnboundedReceiver};

use crate::outputs::{Outputs, RobotRecord};
use crate::{Mode, WorldArgs};

#[derive(Debug)]
pub(crate) enum Event {
    Ack(AckMsg),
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

/// Everything checked before the network is touched.
#[derive(Debug)]
pub(crate) struct Setup {
    pub scenario: Scenario,
    pub args: WorldArgs,
    pub config: coverage_zenoh::zenoh::Config,
}

impl Setup {
    pub(crate) fn new(args: &WorldArgs) -> Result<Self, String> {
        let text = std::fs::read_to_string(&args.scenario)
            .map_err(|e| format!("{}: cannot read the scenario: {e}", args.scenario.display()))?;
        let scenario =
            Scenario::from_toml_with(&text, &args.scenario.display().to_string(), &args.set)
                .map_err(|e| e.to_string())?;
        scenario
            .check_distributable(&args.scenario.display().to_string())
            .map_err(|e| e.to_string())?;
        for (name, v) in [
            ("--start-timeout", args.start_timeout),
            ("--tick-timeout", args.tick_timeout),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name} {v}: expected a positive number of seconds"));
            }
        }
        if args.pace.is_some_and(|p| !(p.is_finite() && p >= 0.0)) {
            return Err(format!(
                "--pace {}: expected a non-negative multiple of real time (0: as fast as possible)",
                args.pace.unwrap_or(f64::NAN)
            ));
        }
        if !(args.view_linger.is_finite() && args.view_linger >= 0.0) {
            return Err(format!(
                "--view-linger {}: expected a non-negative number of seconds",
                args.view_linger
            ));
        }
        let config = args.zenoh.to_config("router")?;
        Ok(Self {
            scenario,
            args: args.clone(),
            config,
        })
    }
}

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
    acks: BTreeSet<(u32, u64, u8)>,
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

fn phase_code(p: Phase) -> u8 {
    match p {
        Phase::Poses => 0,
        Phase::PositionsComplete => 1,
        Phase::WComplete => 2,
        _ => 3,
    }
}

pub(crate) async fn run(setup: Setup) -> Result<(), String> {
    let session = coverage_zenoh::zenoh::open(setup.config.clone())
        .await
        .map_err(|e| format!("cannot open a Zenoh session: {e}"))?;
    let keys = Keys::new(&setup.args.prefix);
    let traffic = Traffic::default();
    let (tx, rx) = unbounded_channel();
    let mut subs = Vec::new();
    for key in [keys.all_commands(), keys.all_acks(), keys.all_hellos()] {
        let (t, tx, k) = (traffic.clone(), tx.clone(), keys.clone());
        let sub = session
            .declare_subscriber(key)
            .callback(move |s| {
                let ev = match t.decode_robot_sample(&s, &k) {
                    Some(Message::Command(c)) => Event::Command(c),
                    Some(Message::Ack(a)) => Event::Ack(a),
                    Some(Message::Hello(h)) => Event::Hello(h),
                    Some(_) => {
                        t.reject();
                        return;
                    }
                    None => return,
                };
                let _ = tx.send(ev);
            })
            .await
            .map_err(|e| e.to_string())?;
        subs.push(sub);
    }
    let (k2, tx2) = (keys.clone(), tx.clone());
    let _alive = session
        .liveliness()
        .declare_subscriber(keys.all_alive())
        .history(true)
        .callback(move |s| {
            if let Some(id) = k2.robot_id(s.key_expr().as_str()) {
                let _ = tx2.send(Event::Alive(id, s.kind() == SampleKind::Put));
            }
        })
        .await
        .map_err(|e| e.to_string())?;
    let tx4 = tx.clone();
    subs.push(
        coverage_zenoh::subscribe(&session, keys.edit(), &traffic, move |m| match m {
            Message::Edit(e) => {
                let _ = tx4.send(Event::Edit(e));
                true
            }
            _ => false,
        })
        .await?,
    );
    let tx5 = tx.clone();
    let _density_queries = session
        .declare_queryable(keys.density())
        .callback(move |q| {
            let _ = tx5.send(Event::DensityQuery(q));
        })
        .await
        .map_err(|e| e.to_string())?;
    let view_pub = session
        .declare_publisher(keys.view())
        .await
        .map_err(|e| e.to_string())?;
    let view = match &setup.args.view {
        Some(addr) => {
            let info = coverage_view::ViewInfo {
                name: setup.scenario.name.clone(),
                arena_x: setup.scenario.arena.x,
                arena_y: setup.scenario.arena.y,
                mode: "live".into(),
            };
            let link =
                crate::view::start(addr, &session, &keys, info, setup.scenario.density.clone())
                    .await?;
            {
                use std::io::Write;
                let mut out = std::io::stdout();
                let _ = writeln!(out, "view: {}", link.view.url());
                let _ = out.flush();
            }
            Some(link)
        }
        None => None,
    };
    let recorder = if setup.args.no_record {
        None
    } else {
        let path = setup
            .args
            .record
            .clone()
            .unwrap_or_else(|| setup.args.out.join("run.mcap"));
        Some(
            Recorder::create(&path, &setup.scenario.to_toml(), &setup.scenario.density)
                .map_err(|e| e.to_string())?,
        )
    };
    let tx3 = tx.clone();
    let _claims = session
        .declare_queryable(keys.claim())
        .callback(move |q| {
            let _ = tx3.send(Event::Claim(q));
        })
        .await
        .map_err(|e| e.to_string())?;
    let mut world = World {
        lockstep: setup.args.clock == Mode::Lockstep,
        scenario: setup.scenario,
        args: setup.args,
        keys,
        session,
        traffic,
        rx,
        members: BTreeMap::new(),
        hellos: BTreeMap::new(),
        alive: BTreeSet::new(),
        claimed: BTreeSet::new(),
        acks: BTreeSet::new(),
        commands: BTreeMap::new(),
        published: BTreeMap::new(),
        arrivals: BTreeMap::new(),
        failures: Vec::new(),
        now: 0.0,
        last_j: 0.0,
        pending_edit: None,
        recorder,
        view_pub,
        effort_total: 0.0,
        view,
    };
    world.wait_for_start().await;
    let mut result = world.run_ticks().await;
    if let Some(rec) = world.recorder.take() {
        match rec.finish() {
            Ok(path) => eprintln!("sim-world: recorded the run to {}", path.display()),
            Err(e) => result = result.and(Err(format!("recording: {e}"))),
        }
    }
    // Tell every robot to stop, whatever happened.
    let steps = world.scenario.steps() as u64;
    for _ in 0..3 {
        let _ = world.clock(steps, Phase::Finished).await;
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    drop(subs);
    if world.view.is_some() && world.args.view_linger > 0.0 {
        tokio::time::sleep(Duration::from_secs_f64(world.args.view_linger)).await;
    }
    result
}

impl World {
    fn handle(&mut self, ev: Event) {
        match ev {
            Event::Ack(a) => {
                self.acks.insert((a.id, a.tick, phase_code(a.phase)));
            }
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
    fn occupancy(&self, missing: &BTreeSet<u32>) -> Vec<u16> {
        let grid = coverage_wire::NeighbourGrid::for_arena(
            self.scenario.arena.x,
            self.scenario.arena.y,
            self.scenario.robot_count(),
        );
        let domain = self.scenario.rect();
        let points: Vec<[f64; 2]> = self
            .members
            .iter()
            .filter(|(id, _)| !missing.contains(id))
            .map(|(_, m)| {
                let p = domain.project(m.pose.controlled_point(&self.scenario.dynamics));
                [p.x, p.y]
            })
            .collect();
        grid.occupancy(&points)
    }

    async fn publish_poses(&self, tick: u64) -> Result<(), String> {
        let t = tick as f64 * self.scenario.time.dt;
        self.clock(tick, Phase::Poses).await?;
        let version = self.scenario.density.latest_version();
        for (id, m) in &self.members {
            let p = m.pose;
            let msg = Message::Pose(PoseMsg::new(tick, t, [p.x, p.y, p.theta], version));
            self.put(self.keys.pose(*id), &msg).await?;
        }
        Ok(())
    }

    /// Lockstep: waits for every member's acknowledgement of `phase`;
    /// returns the members that did not answer in time.
    async fn barrier(&mut self, tick: u64, phase: Phase, among: &BTreeSet<u32>) -> BTreeSet<u32> {
        let code = phase_code(phase);
        let timeout = Duration::from_secs_f64(self.args.tick_timeout);
        let ids = among.clone();
        self.pump_until(timeout, |w| {
            ids.iter()
                .all(|id| w.acks.contains(&(*id, tick, code)) || !w.members.contains_key(id))
        })
        .await;
        among
            .iter()
            .copied()
            .filter(|id| !self.acks.contains(&(*id, tick, code)) && self.members.contains_key(id))
            .collect()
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
        let lee = scenario.law.kind.needs_neighbor_w();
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
            let sent = Instant::now();
            self.publish_poses(tick).await?;
            if !self.lockstep {
                self.published.insert(tick, sent);
                continue;
            }
            let live: BTreeSet<u32> = ids.iter().copied().collect();
            let mut missing = self.barrier(tick, Phase::Poses, &live).await;
            self.clock_with(tick, Phase::PositionsComplete, self.occupancy(&missing))
                .await?;
            if lee {
                let answering: BTreeSet<u32> = live.difference(&missing).copied().collect();
                missing.extend(
                    self.barrier(tick, Phase::PositionsComplete, &answering)
                        .await,
                );
                self.clock(tick, Phase::WComplete).await?;
            }
            let timeout = Duration::from_secs_f64(self.args.tick_timeout);
            let expect: Vec<u32> = live.difference(&missing).copied().collect();
            self.pump_until(timeout, |w| {
                expect.iter().all(|id| {
                    w.commands.get(id).is_some_and(|c| c.tick == tick)
                        || !w.members.contains_key(id)
                })
            })
            .await;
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
            out.record_tick(latency, missing.len());
            self.check_partition(tick, &mut out);
            metrics.record_commands(effort, applied);
        }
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

    /// Schedules the operator's pending edit as the next density update,
    /// once the previous update has started: it starts at the earliest
    /// [`EDIT_LEAD_TICKS`] ticks from now, and not before the previous
    /// transition is over. Announced before this tick's poses, which name
    /// its version, so every robot computes with it from the same tick.
    async fn schedule_edit(&mut self, tick: u64) -> Result<(), String> {
        let dt = self.scenario.time.dt;
        let now = tick as f64 * dt;
        let density = &self.scenario.density;
        if density.updates.last().is_some_and(|u| u.start > now) {
            return Ok(()); // the previous one has not started yet
        }
        let Some(edit) = self.pending_edit.take() else {
            return Ok(());
        };
        let earliest = density.updates.last().map_or(0.0, |u| u.end());
        let update = DensityUpdate {
            version: density.latest_version() + 1,
            start: (now + EDIT_LEAD_TICKS * dt).max(earliest),
            duration: edit.transition.clamp(dt, coverage_view::TRANSITION_RANGE.1),
            bumps: edit.to_bumps(),
        };
        let summary = format!(
            "density version {}: {} bumps from t = {:.3} s over {:.2} s",
            update.version,
            update.bumps.len(),
            update.start,
            update.duration
        );
        if let Err(e) = self.scenario.density.push_update(update.clone()) {
            eprintln!("sim-world: operator edit refused: {e}");
            return Ok(());
        }
        eprintln!("sim-world: {summary}");
        if let Some(rec) = &mut self.recorder {
            rec.density_update(now, self.scenario.density.base, &update)
                .map_err(|e| e.to_string())?;
        }
        self.put(
            self.keys.density(),
            &Message::Density(DensityMsg::from(&update)),
        )
        .await
    }

    /// The tick's frame for observers: on the view key if anyone listens,
    /// and into the recording.
    #[allow(clippy::too_many_arguments)]
    async fn publish_view(
        &mut self,
        tick: u64,
        steps: u64,
        j: f64,
        ids: &[u32],
        poses: &[Pose],
        points: &[Vec2],
        observer: &Observer,
    ) -> Result<(), String> {
        let listened = self
            .view_pub
            .matching_status()
            .await
            .map(|m| m.matching())
            .unwrap_or(false);
        if !listened && self.recorder.is_none() {
            return Ok(());
        }
        let domain = self.scenario.rect();
        let robots: Vec<ViewRobot> = ids
            .iter()
            .enumerate()
            .map(|(i, id)| {
                let p = domain.project(points[i]);
                let last = self.commands.get(id);
                let centroid = observer
                    .integrals
                    .get(i)
                    .map_or([p.x, p.y], |g| [g.centroid.x, g.centroid.y]);
                ViewRobot::new(
                    *id,
                    [poses[i].x, poses[i].y, poses[i].theta],
                    [p.x, p.y],
                    centroid,
                    last.map_or(0, |c| c.density_version),
                    last.map_or(0, |c| c.status),
                )
            })
            .collect();
        let cells: Vec<Vec<[f32; 2]>> = observer
            .cells
            .iter()
            .take(ids.len())
            .map(|c| {
                c.vertices
                    .iter()
                    .map(|v| [v.x as f32, v.y as f32])
                    .collect()
            })
            .collect();
        let t = tick as f64 * self.scenario.time.dt;
        let mut frame = ViewMsg::new(
            tick,
            t,
            steps,
            self.scenario.density.version_at(t),
            j,
            self.effort_total,
            robots,
            cells,
        );
        if let Some(rec) = &mut self.recorder {
            rec.frame(&frame).map_err(|e| e.to_string())?;
        }
        if listened {
            let mut bytes = self.traffic.encode(&Message::View(frame.clone()));
            if bytes.len() > MAX_PAYLOAD {
                // Too many cells for one payload: the poses still go.
                frame.cells.clear();
                bytes = self.traffic.encode(&Message::View(frame));
            }
            self.view_pub.put(bytes).await.map_err(|e| e.to_string())?;
        }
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
