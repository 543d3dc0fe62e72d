use rayon::prelude::*;
use serde::Serialize;

use coverage_dynamics::{apply, Pose};
use coverage_geometry::{SpatialGrid, Vec2};
use coverage_integrals::CellIntegrals;
use coverage_laws::{lee_centralized, LawKind, LawOutput, LawParams, LawStatus};
use coverage_robot::{Decision, RobotBrain};
use coverage_scenario::Scenario;

use crate::snapshot::arr;
use crate::{
    gather_certified, min_pairwise_distance, LawMetrics, Metrics, Snapshot, SnapshotRobot, TickRow,
};

/// What to record besides the metrics.
#[derive(Debug, Clone, PartialEq)]
pub struct SimOptions {
    /// Times (s) at which to take a snapshot (the nearest tick is used).
    pub snapshot_times: Vec<f64>,
    /// Number of past positions kept for each robot's trail.
    pub trail_length: usize,
    /// Keep every robot's pose at every tick (for determinism checks).
    pub record_trajectory: bool,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            snapshot_times: Vec::new(),
            trail_length: 60,
            record_trajectory: false,
        }
    }
}

/// How often each law status occurred (robot-ticks).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct StatusCounts {
    /// Normal commands.
    pub ok: usize,
    /// Infeasible QPs (safe stop).
    pub infeasible: usize,
    /// Failed solves or non-finite values (safe stop).
    pub failed: usize,
    /// Missing neighbour data (Lee–Neumann).
    pub missing_neighbor_data: usize,
    /// Empty cells or coincident ties (Lloyd used).
    pub degenerate: usize,
    /// Safety constraints that could not all hold (least-violating command).
    pub unsafe_fallback: usize,
}

impl StatusCounts {
    fn add(&mut self, s: LawStatus) {
        match s {
            LawStatus::Ok => self.ok += 1,
            LawStatus::Infeasible => self.infeasible += 1,
            LawStatus::Failed | LawStatus::NotLocal => self.failed += 1,
            LawStatus::MissingNeighborData => self.missing_neighbor_data += 1,
            LawStatus::Degenerate => self.degenerate += 1,
            LawStatus::Unsafe => self.unsafe_fallback += 1,
        }
    }
}

/// The result of one in-process run.
#[derive(Debug, Clone, PartialEq)]
pub struct SimRun {
    /// The law that ran.
    pub law: LawParams,
    /// The figures of `metrics.json`.
    pub metrics: LawMetrics,
    /// One row per tick `k = 0..=K`.
    pub rows: Vec<TickRow>,
    /// The snapshots asked for.
    pub snapshots: Vec<Snapshot>,
    /// `trajectory[k][i]`: robot `i`'s pose at tick `k` (if recorded).
    pub trajectory: Vec<Vec<Pose>>,
    /// The final poses.
    pub final_poses: Vec<Pose>,
    /// Law statuses over the run.
    pub statuses: StatusCounts,
}

/// Below this many robots a tick runs on one thread: handing six cells to
/// a thread pool costs more than computing them.
pub const PARALLEL_THRESHOLD: usize = 48;

fn for_each_slot<F>(slots: &mut [Slot], f: F)
where
    F: Fn(usize, &mut Slot) + Sync + Send,
{
    if slots.len() >= PARALLEL_THRESHOLD {
        slots.par_iter_mut().enumerate().for_each(|(i, s)| f(i, s));
    } else {
        slots.iter_mut().enumerate().for_each(|(i, s)| f(i, s));
    }
}

struct Slot {
    brain: RobotBrain,
    scratch: Vec<(u32, Vec2)>,
    observed: bool,
}

/// Runs `law` on `scenario` in one process. `progress(k, K)` is called after
/// each tick. Deterministic: the same inputs give bit-identical outputs.
pub fn simulate(
    scenario: &Scenario,
    law: LawParams,
    options: &SimOptions,
    progress: &mut dyn FnMut(usize, usize),
) -> SimRun {
    let domain = scenario.rect();
    let dynamics = scenario.dynamics;
    let dt = scenario.time.dt;
    let steps = scenario.steps();
    let n = scenario.robot_count();
    let mut poses = scenario.initial_poses();
    let mut slots: Vec<Slot> = (0..n)
        .map(|i| Slot {
            brain: RobotBrain::new(i as u32, scenario, law),
            scratch: Vec::new(),
            observed: false,
        })
        .collect();
    let spacing = (domain.area() / n.max(1) as f64).sqrt();
    let start_radius = 2.5 * spacing;
    let max_radius = 2.0 * domain.diagonal();
    let snapshot_ticks: Vec<usize> = options
        .snapshot_times
        .iter()
        .map(|t| ((t / dt).round().max(0.0) as usize).min(steps))
        .collect();
    let mut metrics = Metrics::new(dt);
    let mut grid = SpatialGrid::default();
    let mut trails: Vec<std::collections::VecDeque<Vec2>> = vec![Default::default(); n];
    let mut snapshots = Vec::new();
    let mut trajectory = Vec::new();
    let mut statuses = StatusCounts::default();
    let mut decisions: Vec<Decision> = Vec::with_capacity(n);

    for k in 0..=steps {
        let t = k as f64 * dt;
        let points: Vec<Vec2> = poses
            .iter()
            .map(|p| p.controlled_point(&dynamics))
            .collect();
        let projected: Vec<Vec2> = points.iter().map(|p| domain.project(*p)).collect();
        grid.rebuild(&domain, &projected, spacing);
        for_each_slot(&mut slots, |i, s| {
            s.observed = gather_certified(
                &mut s.brain,
                &grid,
                points[i],
                start_radius,
                max_radius,
                &scenario.density,
                t,
                &mut s.scratch,
            )
            .is_ok();
        });
        let j: f64 = slots.iter().map(|s| s.brain.integrals().j).sum();
        let h: f64 = slots.iter().map(|s| s.brain.integrals().h).sum();
        let centres: Vec<Vec2> = poses.iter().map(|p| p.position()).collect();
        let outside = centres.iter().any(|c| !domain.contains(*c, 0.0));
        metrics.record_state(k, j, h, min_pairwise_distance(&centres), outside);
        for (i, p) in projected.iter().enumerate() {
            let trail = &mut trails[i];
            trail.push_back(*p);
            while trail.len() > options.trail_length.max(1) {
                trail.pop_front();
            }
        }
        if options.record_trajectory {
            trajectory.push(poses.clone());
        }
        for _ in snapshot_ticks.iter().filter(|&&s| s == k) {
            snapshots.push(snapshot(k, t, &poses, &projected, &slots, &trails));
        }
        if k == steps {
            progress(k, steps);
            break;
        }

        decide_all(law, &poses, &mut slots, &mut decisions);
        let (mut effort, mut applied) = (0.0, 0.0);
        for (pose, d) in poses.iter_mut().zip(&decisions) {
            statuses.add(d.status);
            metrics.record_safety(d.u, d.nominal);
            let (next, a) = apply(&dynamics, *pose, d.command, dt);
            *pose = next;
            effort += d.u.norm_squared();
            applied += a.point_velocity.norm_squared();
        }
        metrics.record_commands(effort, applied);
        progress(k, steps);
    }
    SimRun {
        law,
        metrics: metrics.summary(),
        rows: metrics.rows().to_vec(),
        snapshots,
        trajectory,
        final_poses: poses,
        statuses,
    }
}

fn decide_all(law: LawParams, poses: &[Pose], slots: &mut [Slot], out: &mut Vec<Decision>) {
    out.clear();
    match law.kind {
        LawKind::LeeCentralized => {
            let all: Vec<CellIntegrals> =
                slots.iter().map(|s| s.brain.integrals().clone()).collect();
            let sol = lee_centralized(&all, law.kappa);
            let status = if sol.solve.converged {
                LawStatus::Ok
            } else {
                LawStatus::Failed
            };
            for (i, s) in slots.iter().enumerate() {
                let o = LawOutput::new(sol.u[i], 0.0, status);
                out.push(s.brain.command_for(poses[i], o));
            }
        }
        kind => {
            let ws: Vec<Vec2> = if kind.needs_neighbor_w() {
                slots.iter().map(|s| s.brain.w()).collect()
            } else {
                Vec::new()
            };
            let decide = |i: usize, s: &mut Slot| {
                let neighbor_w: Vec<(u32, Vec2)> = if ws.is_empty() {
                    Vec::new()
                } else {
                    s.brain
                        .integrals()
                        .dg_dx_neighbors
                        .iter()
                        .map(|(j, _)| (*j, ws[*j as usize]))
                        .collect()
                };
                if s.observed {
                    s.brain.decide(poses[i], &neighbor_w)
                } else {
                    let stop = LawOutput::new(Vec2::zeros(), 0.0, LawStatus::Failed);
                    s.brain.command_for(poses[i], stop)
                }
            };
            if slots.len() >= PARALLEL_THRESHOLD {
                let decided: Vec<Decision> = slots
                    .par_iter_mut()
                    .enumerate()
                    .map(|(i, s)| decide(i, s))
                    .collect();
                out.extend(decided);
            } else {
                out.extend(slots.iter_mut().enumerate().map(|(i, s)| decide(i, s)));
            }
        }
    }
}

fn snapshot(
    k: usize,
    t: f64,
    poses: &[Pose],
    points: &[Vec2],
    slots: &[Slot],
    trails: &[std::collections::VecDeque<Vec2>],
) -> Snapshot {
    let robots = slots
        .iter()
        .enumerate()
        .map(|(i, s)| SnapshotRobot {
            id: i as u32,
            pose: [poses[i].x, poses[i].y, poses[i].theta],
            point: arr(points[i]),
            cell: s.brain.cell().vertices.iter().map(|v| arr(*v)).collect(),
            centroid: arr(s.brain.integrals().centroid),
            trail: trails[i].iter().map(|v| arr(*v)).collect(),
        })
        .collect();
    Snapshot { k, t, robots }
}
