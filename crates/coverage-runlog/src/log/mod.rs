//! The record of a run, made from what the world reports and nothing else:
//! it observes each tick the world began (every cell, J and H, from the
//! poses the world sent), and keeps the metrics and time series, trails and
//! snapshots, every pose, the robots' counters and the timing of the ticks.
//! `swarm compare` (the in-process run) and `sim-world` (the distributed
//! one) both fill it from [`coverage_core::WorldOutput`]s, so for the same
//! scenario they write the same files.

use std::collections::{BTreeMap, VecDeque};
use std::time::Duration;

use coverage_core::{Applied, TickState, TickStep, WorldEnd, WorldOutput};
use coverage_dynamics::Pose;
use coverage_geometry::Vec2;
use coverage_scenario::Scenario;

mod fields;

use crate::network::NetCounters;
use crate::{Metrics, NetFile, Observation, Snapshot, SnapshotRobot, StatusCounts, WorldObserver};

/// Trail length in ticks, for snapshots (10 s at the paper's dt).
pub const TRAIL_TICKS: usize = 300;
/// Fractions of the run at which snapshots are taken.
pub const SNAPSHOT_FRACTIONS: [f64; 4] = [0.0, 0.25, 0.5, 1.0];
/// J counts as recovered after a failure once it is back below its level
/// before the failure plus this margin (m²).
pub const RECOVERY_MARGIN: f64 = 0.02;

/// What to record besides the metrics.
#[derive(Debug, Clone, PartialEq)]
pub struct LogOptions {
    /// Times (s) at which to take a snapshot (the nearest tick is used).
    pub snapshot_times: Vec<f64>,
    /// Number of past positions kept for each robot's trail.
    pub trail_length: usize,
    /// Keep every robot's pose at every tick (`poses.csv`, determinism
    /// checks).
    pub record_trajectory: bool,
}

impl Default for LogOptions {
    fn default() -> Self {
        Self {
            snapshot_times: Vec::new(),
            trail_length: TRAIL_TICKS,
            record_trajectory: false,
        }
    }
}

impl LogOptions {
    /// Snapshots at [`SNAPSHOT_FRACTIONS`] of `scenario`'s run.
    pub fn with_snapshots(mut self, scenario: &Scenario) -> Self {
        let duration = scenario.steps() as f64 * scenario.time.dt;
        self.snapshot_times = SNAPSHOT_FRACTIONS.iter().map(|f| f * duration).collect();
        self
    }
}

/// How many late ticks `metrics.json` lists by number (`late_ticks_first`).
pub const LATE_TICKS_LISTED: usize = 32;

/// The record of one run.
#[derive(Debug, Clone)]
pub struct RunLog {
    dt: f64,
    /// What the record sees of each tick.
    watch: WorldObserver,
    /// The last tick's observation.
    seen: Option<Observation>,
    metrics: Metrics,
    statuses: StatusCounts,
    trail_length: usize,
    trails: BTreeMap<u32, VecDeque<[f64; 2]>>,
    /// Robots observed at each tick.
    robot_counts: Vec<usize>,
    snapshot_ticks: Vec<u64>,
    snapshots: Vec<Snapshot>,
    poses: Option<Vec<(Vec<u32>, Vec<Pose>)>>,
    last_poses: Vec<Pose>,
    last_ids: Vec<u32>,
    last_commands: Vec<(u32, Option<[f64; 2]>)>,
    net: NetCounters,
    latencies_ms: Vec<f64>,
    lockstep: bool,
    ticks: u64,
    late_ticks: u64,
    /// The first [`LATE_TICKS_LISTED`] late ticks (real time): whether
    /// lateness is the start's or the run's.
    late_first: Vec<u64>,
    late_robot_ticks: u64,
    /// Members' ticks applied, and of those, without the tick's own command
    /// (`robot_on_time_share`).
    robot_ticks: u64,
    robot_ticks_without_command: u64,
    missing_ticks: u64,
    /// The largest relative gap between the arena's area and the sum of the
    /// robots' own cells, over ticks after every failure was detected.
    partition_error: f64,
    partition_ticks: u64,
    /// The arena's area, which the robots' own cells should tile.
    arena_area: f64,
    last_tick: Option<u64>,
    end: Option<WorldEnd>,
}

impl RunLog {
    /// An empty record of a run of `scenario`, in lockstep or in real time.
    pub fn new(scenario: &Scenario, options: &LogOptions, lockstep: bool) -> Self {
        let dt = scenario.time.dt;
        let steps = scenario.steps() as u64;
        Self {
            dt,
            watch: WorldObserver::new(scenario),
            seen: None,
            metrics: Metrics::new(dt),
            statuses: StatusCounts::default(),
            trail_length: options.trail_length.max(1),
            trails: BTreeMap::new(),
            robot_counts: Vec::new(),
            snapshot_ticks: options
                .snapshot_times
                .iter()
                .map(|t| ((t / dt).round().max(0.0) as u64).min(steps))
                .collect(),
            snapshots: Vec::new(),
            poses: options.record_trajectory.then(Vec::new),
            last_poses: Vec::new(),
            last_ids: Vec::new(),
            last_commands: Vec::new(),
            net: NetCounters::default(),
            latencies_ms: Vec::new(),
            lockstep,
            ticks: 0,
            late_ticks: 0,
            late_first: Vec::new(),
            late_robot_ticks: 0,
            robot_ticks: 0,
            robot_ticks_without_command: 0,
            missing_ticks: 0,
            partition_error: 0.0,
            partition_ticks: 0,
            arena_area: scenario.rect().area(),
            last_tick: None,
            end: None,
        }
    }

    /// Integrates every cell in full, as the robots do, so that robots of
    /// the same process may take their own from [`RunLog::observer`].
    pub fn full_integrals(mut self) -> Self {
        self.watch = self.watch.full_integrals();
        self
    }

    /// Observes the cells on rayon's pool for large swarms (the same bits).
    pub fn parallel(mut self, on: bool) -> Self {
        self.watch = self.watch.parallel(on);
        self
    }

    /// Takes one of the world's outputs, in the order the world made them.
    pub fn record(&mut self, out: &WorldOutput) {
        match out {
            WorldOutput::Began(s) => {
                let seen = self.watch.observe(s);
                self.record_state(s, &seen);
                self.seen = Some(seen);
            }
            WorldOutput::Scheduled { .. } => {
                self.watch.take(out);
            }
            WorldOutput::Stepped(s) => self.record_step(s),
            WorldOutput::Finished(end) => self.end = Some((**end).clone()),
            _ => {}
        }
    }

    /// The last tick's observation and the observer that made it (its
    /// cells and integrals), once a tick was observed.
    pub fn seen(&self) -> Option<(&Observation, &crate::Observer)> {
        self.seen.as_ref().map(|s| (s, self.watch.observer()))
    }

    /// The cells and integrals of the last observation.
    pub fn observer(&self) -> &crate::Observer {
        self.watch.observer()
    }

    /// The newest version of the density the record holds: the world's
    /// (the scenario's, with every update it scheduled).
    pub fn density_version(&self) -> u32 {
        self.watch.density().latest_version()
    }

    /// Why an observation failed (a position that is not finite), if one
    /// did: its J and H are then not numbers.
    pub fn error(&self) -> Option<&str> {
        self.watch.error()
    }

    fn record_state(&mut self, s: &TickState, seen: &Observation) {
        self.metrics.record_state(
            s.k as usize,
            seen.j,
            seen.h,
            seen.min_distance,
            seen.outside,
        );
        self.metrics.record_clearance(seen.min_obstacle_clearance);
        self.robot_counts.push(s.ids.len());
        self.last_tick = Some(s.k);
        for (id, p) in s.ids.iter().zip(&seen.points) {
            let trail = self.trails.entry(*id).or_default();
            trail.push_back([p.x, p.y]);
            while trail.len() > self.trail_length {
                trail.pop_front();
            }
        }
        if let Some(frames) = &mut self.poses {
            frames.push((s.ids.clone(), s.poses.clone()));
        }
        self.last_poses.clone_from(&s.poses);
        self.last_ids.clone_from(&s.ids);
        for _ in self.snapshot_ticks.iter().filter(|&&k| k == s.k) {
            let observer = self.watch.observer();
            let robots = s
                .ids
                .iter()
                .zip(s.poses.iter().zip(&seen.points))
                .enumerate()
                .map(|(i, (id, (pose, p)))| SnapshotRobot {
                    id: *id,
                    pose: [pose.x, pose.y, pose.theta],
                    point: [p.x, p.y],
                    cell: observer
                        .cells
                        .get(i)
                        .map(|c| c.vertices.iter().map(|v| [v.x, v.y]).collect())
                        .unwrap_or_default(),
                    centroid: observer
                        .integrals
                        .get(i)
                        .map(|g| [g.centroid.x, g.centroid.y])
                        .unwrap_or([p.x, p.y]),
                    trail: self
                        .trails
                        .get(id)
                        .map(|t| t.iter().copied().collect())
                        .unwrap_or_default(),
                })
                .collect();
            self.snapshots.push(Snapshot {
                k: s.k as usize,
                t: s.t,
                robots,
            });
        }
    }

    fn record_step(&mut self, s: &TickStep) {
        self.last_commands.clear();
        self.last_commands.extend(s.applied.iter().map(|a| {
            let c = a.command.as_ref().and_then(|c| match c.command {
                coverage_wire::WireCommand::Velocity(v) => Some(v),
                coverage_wire::WireCommand::Unicycle { v, omega } => Some([v, omega]),
                _ => None,
            });
            (a.id, c)
        }));
        for Applied {
            id,
            command,
            on_time,
        } in &s.applied
        {
            match command {
                Some(c) => {
                    self.metrics.record_safety(
                        Vec2::new(c.u[0], c.u[1]),
                        Vec2::new(c.nominal[0], c.nominal[1]),
                    );
                    if *on_time {
                        self.record_command(*id, c);
                    }
                }
                None => self.net.missed(*id),
            }
        }
        self.metrics.record_commands(s.effort, s.effort_applied);
        self.robot_ticks += s.applied.len() as u64;
        self.robot_ticks_without_command += s.applied.iter().filter(|a| !a.on_time).count() as u64;
        self.ticks += 1;
        if self.lockstep {
            if let Some(l) = s.latency {
                self.latencies_ms.push(l.as_secs_f64() * 1e3);
            }
            if s.late > 0 {
                self.missing_ticks += 1;
            }
        } else {
            if s.late > 0 {
                self.late_ticks += 1;
                self.late_robot_ticks += s.late as u64;
                if self.late_first.len() < LATE_TICKS_LISTED {
                    self.late_first.push(s.k);
                }
            }
            if let Some(l) = s.latency {
                self.latencies_ms.push(l.as_secs_f64() * 1e3);
            }
        }
        if let Some(gap) = s.partition_gap(self.arena_area) {
            self.partition_error = self.partition_error.max(gap);
            self.partition_ticks += 1;
        }
    }

    fn record_command(&mut self, id: u32, c: &coverage_wire::CommandMsg) {
        self.net.command(id, c);
        self.statuses.add_code(c.status);
    }

    /// The last tick observed.
    pub fn last_tick(&self) -> Option<u64> {
        self.last_tick
    }

    /// The run's bookkeeping of J, H and effort.
    /// The run's figures; with no robot left at the end, `final_J` and
    /// `final_H` are not numbers (`null` in metrics.json): an empty arena's
    /// J of 0 is no coverage.
    pub fn summary(&self) -> crate::LawMetrics {
        let mut m = self.metrics.summary();
        if self.robot_counts.last() == Some(&0) {
            m.final_j = f64::NAN;
            m.final_h = f64::NAN;
        }
        m
    }

    /// The running metrics.
    pub fn metrics(&self) -> &Metrics {
        &self.metrics
    }

    /// Robot-ticks per status.
    pub fn statuses(&self) -> StatusCounts {
        self.statuses
    }

    /// The snapshots taken.
    pub fn snapshots(&self) -> &[Snapshot] {
        &self.snapshots
    }

    /// The poses at the last tick observed, ascending by id.
    pub fn last_poses(&self) -> &[Pose] {
        &self.last_poses
    }

    /// The commands the world applied at the last step, by robot: `(v, ω)`
    /// for a unicycle, the velocity for a single integrator, as the robot
    /// asked (before the world's limits); `None`: no command, no motion.
    pub fn last_commands(&self) -> &[(u32, Option<[f64; 2]>)] {
        &self.last_commands
    }

    /// The members at the last tick observed, ascending: whose are
    /// [`RunLog::last_poses`] and the observer's cells.
    pub fn last_ids(&self) -> &[u32] {
        &self.last_ids
    }

    /// Every pose at every tick, if recorded: `(ids, poses)` per tick.
    pub fn trajectory(&self) -> Option<&[(Vec<u32>, Vec<Pose>)]> {
        self.poses.as_deref()
    }

    /// `poses.csv`: `k,id,x,y,theta` for every tick and robot, if recorded.
    pub fn poses_csv(&self) -> Option<String> {
        let frames = self.poses.as_ref()?;
        let mut csv = String::from("k,id,x,y,theta\n");
        for (k, (ids, poses)) in frames.iter().enumerate() {
            for (id, q) in ids.iter().zip(poses) {
                csv.push_str(&format!("{k},{id},{:e},{:e},{:e}\n", q.x, q.y, q.theta));
            }
        }
        Some(csv)
    }

    /// What the world knew at the end, once the run is over.
    pub fn end(&self) -> Option<&WorldEnd> {
        self.end.as_ref()
    }

    /// `network.json`, with the world's own count of rejected payloads.
    pub fn network(&self, world_rejected: u64) -> NetFile {
        let world = self
            .end
            .as_ref()
            .map(|e| coverage_core::Rejection::tally(&e.rejected))
            .unwrap_or_default();
        self.net.file(world_rejected, world)
    }

    /// J at the last tick observed at or before run time `t` (J's level
    /// when a robot lost at `t` went); not a number before the first.
    fn j_at(&self, t: f64) -> f64 {
        self.metrics
            .rows()
            .iter()
            .take_while(|r| r.t <= t)
            .last()
            .map_or(f64::NAN, |r| r.j)
    }

    /// The step of the run.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The tick loop's wall time (from the end of the run).
    pub fn tick_wall(&self) -> Option<Duration> {
        self.end.as_ref().map(|e| e.tick_wall)
    }
}
