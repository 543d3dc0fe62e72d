//! One tick: the poses out, the observation, the commands applied.

use coverage_dynamics::{apply, Command, Pose};
use coverage_geometry::Vec2;
use coverage_wire::{
    ClockMsg, CommandMsg, Message, Phase as ClockPhase, PoseMsg, Topic, WireCommand,
};

use super::{
    min_pairwise_distance, Applied, Clocking, Phase, RobotRecord, TickState, TickStep, WorldCore,
    WorldEnd, WorldError, WorldNotice, WorldOutput,
};
use crate::io::Net;
use crate::time::Time;

impl WorldCore {
    /// Tick `k` begins: joins, the real-time step of the tick before, a
    /// pending edit, the poses out, the observation.
    pub(super) fn begin_tick(&mut self, now: Time, k: u64, out: &mut Vec<WorldOutput>) {
        let steps = self.scenario.steps() as u64;
        if !self.catch_up(out) {
            return;
        }
        // Joins and failures take effect between ticks.
        self.admit(k, out);
        if k > 0 && !self.is_lockstep() {
            self.step_realtime(k - 1, out);
        }
        self.schedule_edit(k, out);
        self.tick_ids = self.members.keys().copied().collect();
        self.answers = 0;
        // The poses go out first: the world's own observation of the tick
        // (the whole partition, J, the outputs) then overlaps the robots'
        // work instead of lengthening every tick.
        self.sent = now;
        if k < steps {
            self.publish_poses(k, out);
        }
        let poses: Vec<Pose> = self
            .tick_ids
            .iter()
            .map(|id| self.members[id].pose)
            .collect();
        if self.observe_after_poses && k < steps {
            // The driver sends the poses first and wakes the core at once.
            self.unobserved = Some((k, poses));
        } else if let Err(e) = self.observe(k, steps, poses, out) {
            self.phase = Phase::Done;
            out.push(WorldOutput::Finished(Err(e)));
            return;
        }
        if k >= steps {
            self.finish(now, steps, out);
            return;
        }
        if let Clocking::Realtime(rt) = &mut self.clocking {
            rt.published.insert(k, now);
        }
        match &self.clocking {
            Clocking::Lockstep(ls) => {
                let deadline = now + ls.tick_timeout;
                self.phase = Phase::Awaiting { tick: k, deadline };
                if self.answered(k) {
                    self.end_tick(now, k, out);
                }
            }
            // A start tick waits for every member's command (see
            // [`RealtimeClock`]).
            Clocking::Realtime(rt) if rt.waits_at(k) => {
                let deadline = now + rt.first_tick_wait;
                self.phase = Phase::Awaiting { tick: k, deadline };
                if self.answered(k) {
                    self.tick_answered(now, k, out);
                }
            }
            Clocking::Realtime(_) => {
                let at = self
                    .clocking
                    .begin_of(k + 1, self.started, self.scenario.time.dt, now);
                self.phase = Phase::Before { tick: k + 1, at };
            }
        }
    }

    /// Every member answered tick `k` the world waits on, or its time is
    /// up. Lockstep: the tick ends. Real time (a start tick): tick `k + 1`
    /// begins now or `dt` after tick `k`, whichever is later (a tick is
    /// never shorter than `dt`, so the neighbours' positions have the time
    /// they have at every tick), and the fixed rate counts from it.
    pub(super) fn tick_answered(&mut self, now: Time, k: u64, out: &mut Vec<WorldOutput>) {
        let due = self
            .clocking
            .begin_of(k + 1, self.started, self.scenario.time.dt, now);
        match &mut self.clocking {
            Clocking::Lockstep(_) => self.end_tick(now, k, out),
            Clocking::Realtime(rt) => {
                let at = due.max(now);
                rt.origin = Some((k + 1, at));
                self.phase = Phase::Before { tick: k + 1, at };
            }
        }
    }

    /// The clock (naming the tick's members, so a robot takes neighbours'
    /// messages from them alone; in lockstep with the tick's counts, so it
    /// knows when it has heard every robot of the cells it watches), then
    /// each member's own pose.
    fn publish_poses(&self, k: u64, out: &mut Vec<WorldOutput>) {
        let t = k as f64 * self.scenario.time.dt;
        let counts = if self.is_lockstep() {
            self.occupancy()
        } else {
            Vec::new()
        };
        out.push(WorldOutput::Net(Net::Put(
            Topic::Clock,
            self.clock(k, ClockPhase::Poses, counts),
        )));
        let version = self.scenario.density.latest_version();
        for (id, m) in &self.members {
            let p = m.pose;
            let msg = Message::Pose(PoseMsg::new(k, t, [p.x, p.y, p.theta], version));
            out.push(WorldOutput::Net(Net::Put(Topic::Pose(*id), msg)));
        }
    }

    pub(super) fn clock(&self, k: u64, phase: ClockPhase, occupancy: Vec<u16>) -> Message {
        let t = k as f64 * self.scenario.time.dt;
        Message::Clock(
            ClockMsg::new(
                k,
                t,
                self.scenario.density.latest_version(),
                phase,
                self.is_lockstep(),
            )
            .with_occupancy(occupancy)
            .with_members(self.members.keys().copied()),
        )
    }

    /// Robots per neighbourhood cell, from where the members stand (the
    /// cell each one publishes on).
    fn occupancy(&self) -> Vec<u16> {
        let domain = self.scenario.rect();
        let points: Vec<[f64; 2]> = self
            .members
            .values()
            .map(|m| {
                let p = domain.project(m.pose.controlled_point(&self.scenario.dynamics));
                [p.x, p.y]
            })
            .collect();
        self.grid.occupancy(&points)
    }

    /// Lockstep: a member was lost while the world waits for tick `k`:
    /// the tick's counts again, without it.
    pub(super) fn recount(&self, k: u64, out: &mut Vec<WorldOutput>) {
        out.push(WorldOutput::Net(Net::Put(
            Topic::Clock,
            self.clock(k, ClockPhase::Recount, self.occupancy()),
        )));
    }

    /// The swarm from outside: every cell, J and H; failures detected.
    /// Makes the observation a tick's poses left for later
    /// ([`WorldCore::observe_after_poses`]); `false` if it failed (the run
    /// is then over).
    pub(super) fn catch_up(&mut self, out: &mut Vec<WorldOutput>) -> bool {
        let Some((k, poses)) = self.unobserved.take() else {
            return true;
        };
        let steps = self.scenario.steps() as u64;
        match self.observe(k, steps, poses, out) {
            Ok(()) => true,
            Err(e) => {
                self.phase = Phase::Done;
                out.push(WorldOutput::Finished(Err(e)));
                false
            }
        }
    }

    fn observe(
        &mut self,
        k: u64,
        steps: u64,
        poses: Vec<Pose>,
        out: &mut Vec<WorldOutput>,
    ) -> Result<(), WorldError> {
        let dt = self.scenario.time.dt;
        let dynamics = self.scenario.dynamics;
        let domain = self.scenario.rect();
        let t = k as f64 * dt;
        let points: Vec<Vec2> = poses
            .iter()
            .map(|p| p.controlled_point(&dynamics))
            .collect();
        let (j, h) = self
            .observer
            .observe_ids(&self.tick_ids, &points, &self.scenario.density, t)
            .map_err(|e| WorldError::Observer(e.to_string()))?;
        let centres: Vec<Vec2> = poses.iter().map(|p| p.position()).collect();
        self.run_time = t;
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
        let state = TickState {
            k,
            steps,
            t,
            last: self
                .tick_ids
                .iter()
                .map(|id| {
                    self.commands
                        .get(id)
                        .map_or((0, 0), |c| (c.status, c.density_version))
                })
                .collect(),
            ids: self.tick_ids.clone(),
            points: points.iter().map(|p| domain.project(*p)).collect(),
            poses,
            j,
            h,
            min_distance: min_pairwise_distance(&centres),
            outside: centres.iter().any(|c| !domain.contains(*c, 0.0)),
            min_obstacle_clearance: {
                let free = self.observer.free_space();
                centres
                    .iter()
                    .map(|c| free.clearance(*c))
                    .fold(f64::INFINITY, f64::min)
            },
            density_version: self.scenario.density.version_at(t),
            effort_total: self.effort_total,
        };
        out.push(WorldOutput::Observed(Box::new(state)));
        Ok(())
    }

    /// Lockstep: the commands of tick `k` are in (or the time is up):
    /// apply them, integrate, and go on to the next tick.
    pub(super) fn end_tick(&mut self, now: Time, k: u64, out: &mut Vec<WorldOutput>) {
        if !self.catch_up(out) {
            return;
        }
        let dt = self.scenario.time.dt;
        let dynamics = self.scenario.dynamics;
        let latency = Some(now.since(self.sent));
        let ids = std::mem::take(&mut self.tick_ids);
        let mut step = TickStep {
            k,
            t: k as f64 * dt,
            applied: Vec::with_capacity(ids.len()),
            effort: 0.0,
            effort_applied: 0.0,
            latency,
            late: 0,
            partition_gap: None,
        };
        for id in &ids {
            let cmd = self.commands.get(id).filter(|c| c.tick == k).cloned();
            if cmd.is_none() {
                out.push(WorldOutput::Notice(WorldNotice::NoAnswer {
                    id: *id,
                    tick: k,
                }));
            }
            let Some(m) = self.members.get_mut(id) else {
                continue; // lost during the tick
            };
            if cmd.is_none() {
                step.late += 1;
            }
            let (next, a) = apply(&dynamics, m.pose, to_command(cmd.as_ref()), dt);
            m.pose = next;
            if let Some(c) = &cmd {
                step.effort += c.u[0] * c.u[0] + c.u[1] * c.u[1];
            }
            step.effort_applied += a.point_velocity.norm_squared();
            step.applied.push(Applied {
                id: *id,
                on_time: cmd.is_some(),
                command: cmd,
            });
        }
        self.tick_ids = ids;
        self.effort_total += step.effort * dt;
        step.partition_gap = self.partition_gap(k);
        out.push(WorldOutput::Stepped(Box::new(step)));
        let at = self.clocking.begin_of(k + 1, self.started, dt, now);
        self.phase = Phase::Before { tick: k + 1, at };
    }

    /// Real time: applies the commands for `tick` (reusing a late robot's
    /// last command for at most `hold_ticks` ticks, then zero) and steps.
    fn step_realtime(&mut self, tick: u64, out: &mut Vec<WorldOutput>) {
        let Clocking::Realtime(rt) = &mut self.clocking else {
            return;
        };
        let hold = rt.hold_ticks;
        let sent = rt.published.remove(&tick);
        let last = rt.arrivals.remove(&tick);
        let dt = self.scenario.time.dt;
        let dynamics = self.scenario.dynamics;
        let mut step = TickStep {
            k: tick,
            t: tick as f64 * dt,
            applied: Vec::new(),
            effort: 0.0,
            effort_applied: 0.0,
            latency: None,
            late: 0,
            partition_gap: None,
        };
        for (id, m) in self.members.iter_mut() {
            if m.joined_at > tick {
                continue; // it joined after this tick's poses
            }
            let latest = self.commands.get(id);
            let on_time = latest.is_some_and(|c| c.tick == tick);
            let usable = latest
                .filter(|c| c.tick.saturating_add(hold) >= tick)
                .cloned();
            if !on_time {
                step.late += 1;
            }
            let (next, a) = apply(&dynamics, m.pose, to_command(usable.as_ref()), dt);
            m.pose = next;
            if let Some(c) = &usable {
                step.effort += c.u[0] * c.u[0] + c.u[1] * c.u[1];
            }
            step.effort_applied += a.point_velocity.norm_squared();
            step.applied.push(Applied {
                id: *id,
                command: usable,
                on_time,
            });
        }
        if let (Some(sent), Some(last), 0) = (sent, last, step.late) {
            step.latency = Some(last.since(sent));
        }
        self.effort_total += step.effort * dt;
        step.partition_gap = self.partition_gap(tick);
        out.push(WorldOutput::Stepped(Box::new(step)));
    }

    /// How far the cells the robots computed themselves for `tick` are from
    /// partitioning the arena, if every failure was detected and every
    /// member answered.
    fn partition_gap(&self, tick: u64) -> Option<f64> {
        if self.failures.iter().any(|f| f.detected_at.is_none()) {
            return None;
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
            let area = self.scenario.rect().area();
            Some((total - area).abs() / area)
        } else {
            None
        }
    }

    /// The run is over: the robots are told, the observers get the end.
    fn finish(&mut self, now: Time, steps: u64, out: &mut Vec<WorldOutput>) {
        self.phase = Phase::Done;
        out.push(WorldOutput::Net(Net::Put(
            Topic::Clock,
            self.clock(steps, ClockPhase::Finished, Vec::new()),
        )));
        let end = WorldEnd {
            members: self
                .members
                .iter()
                .map(|(id, m)| RobotRecord {
                    id: *id,
                    joined_at: m.joined_at,
                })
                .collect(),
            failures: self.failures.clone(),
            density: self.scenario.density.clone(),
            tick_wall: now.since(self.started),
            rejected: self.rejected.clone(),
        };
        out.push(WorldOutput::Finished(Ok(Box::new(end))));
    }
}

/// The world's reading of a command (none: no motion).
pub(crate) fn to_command(c: Option<&CommandMsg>) -> Command {
    match c.map(|c| c.command) {
        Some(WireCommand::Velocity(u)) => Command::Velocity(Vec2::new(u[0], u[1])),
        Some(WireCommand::Unicycle { v, omega }) => Command::Unicycle { v, omega },
        _ => Command::Velocity(Vec2::zeros()),
    }
}
