//! One tick: joins, the poses out, the tick reported, the commands
//! applied, and the run's end.

use coverage_dynamics::{apply, Command};
use coverage_geometry::Vec2;
use coverage_wire::{
    ClockMsg, CommandMsg, Message, Phase as ClockPhase, PoseMsg, Topic, WireCommand,
};

use super::clocking::Ends;
use super::{
    Applied, Phase, RobotRecord, TickState, TickStep, WorldCore, WorldEnd, WorldNotice, WorldOutput,
};
use crate::io::Net;
use crate::time::Time;

/// How many times the run's last clock (`Finished`) is put: a put is best
/// effort, and a robot that missed it would wait for a world that is gone.
pub const FINISHED_REPEATS: usize = 3;
/// How far apart.
pub const FINISHED_GAP: std::time::Duration = std::time::Duration::from_millis(20);
/// Members up to which a clock with their cells surely fits one payload
/// (about 5 bytes a member): beyond, the clock is measured first.
const CELLS_CHECKED_ABOVE: usize = 8192;

impl WorldCore {
    /// Tick `k` begins: joins, the step of the tick before where the clock
    /// applies it now, a pending edit, the poses out, the tick reported.
    pub(super) fn begin_tick(&mut self, now: Time, k: u64, out: &mut Vec<WorldOutput>) {
        let steps = self.scenario.steps() as u64;
        // Joins and failures take effect between ticks.
        self.drop_silent(now, k, out);
        self.admit(k, out);
        if k > 0 && self.clock.steps_as_next_begins() {
            self.step(now, k - 1, out);
        }
        self.schedule_edit(k, out);
        self.answers.begin(self.membership.ids().collect(), k, now);
        // The poses go out first, then the report of the tick: whoever
        // observes the swarm from it (the whole partition, J, the files)
        // overlaps the robots' work instead of lengthening every tick.
        self.sent = now;
        self.run_time = k as f64 * self.scenario.time.dt;
        if k < steps {
            self.publish_poses(k, out);
        }
        let (answers, members) = (&self.answers, &self.membership);
        // A silent member's last command is no view of the swarm now: a
        // hung robot does not keep a lost one listed.
        self.failures.detect(self.run_time, |lost| {
            answers.latest().iter().any(|(id, c)| {
                members.is_member(*id) && !answers.is_silent(*id) && c.neighbors.contains(&lost)
            })
        });
        out.push(WorldOutput::Began(Box::new(self.tick_state(k, steps))));
        if k >= steps {
            self.finish(now, out);
            return;
        }
        match self.clock.begun(k, now) {
            Ends::Answered(deadline) => {
                self.phase = Phase::Awaiting { tick: k, deadline };
                if self.answers.all_in() {
                    self.tick_answered(now, k, out);
                }
            }
            Ends::At(at) => self.phase = Phase::Before { tick: k + 1, at },
        }
    }

    /// Members silent for the member timeout are dropped, their tokens or
    /// not (see [`super::answers`]).
    fn drop_silent(&mut self, now: Time, k: u64, out: &mut Vec<WorldOutput>) {
        for id in self.answers.timed_out(now, k) {
            if self.membership.drop_member(id) {
                self.answers.forget(id, None);
                self.failures.lost(id, self.run_time);
                out.push(WorldOutput::Notice(WorldNotice::Dropped { id, tick: k }));
            }
        }
    }

    /// Robots that are alive and said hello but are not members yet join
    /// (from this tick), at their own pose or their scenario pose.
    fn admit(&mut self, tick: u64, out: &mut Vec<WorldOutput>) {
        let arena = self.scenario.rect();
        let initial = &self.scenario.robots.initial;
        let joined = self
            .membership
            .admit(tick, &arena, |id| initial.get(id as usize).copied());
        let t = tick as f64 * self.scenario.time.dt;
        for id in joined {
            if tick > 0 {
                out.push(WorldOutput::Notice(WorldNotice::Joined { id, tick }));
                // It earns its place by answering (see `answers`).
                self.answers.newcomer(id);
            }
            self.failures.rejoined(id, t);
        }
    }

    /// The clock (naming the tick's members, so a robot takes neighbours'
    /// messages from them alone; with the tick's counts where the clock
    /// carries them, so a robot knows when it has heard every robot of the
    /// cells it watches), then each member's own pose.
    fn publish_poses(&self, k: u64, out: &mut Vec<WorldOutput>) {
        let t = k as f64 * self.scenario.time.dt;
        out.push(WorldOutput::Net(Net::Put(
            Topic::Clock,
            self.clock_msg(k, ClockPhase::Poses),
        )));
        let density = &self.scenario.density;
        let version = density.latest_version();
        let digest = density
            .updates
            .last()
            .map_or(0, |u| coverage_wire::DensityMsg::from(u).digest());
        for (id, m) in self.membership.iter() {
            let p = m.pose;
            let msg = PoseMsg::new(k, t, [p.x, p.y, p.theta], version).with_density_digest(digest);
            let msg = Message::Pose(msg);
            out.push(WorldOutput::Net(Net::Put(Topic::Pose(id), msg)));
        }
    }

    /// The clock message of tick `k` in `phase`, naming the members.
    fn clock_msg(&self, k: u64, phase: ClockPhase) -> Message {
        let t = k as f64 * self.scenario.time.dt;
        let version = self.scenario.density.latest_version();
        let clock: ClockMsg = self
            .clock
            .message(k, t, version, phase, &|| self.occupancy());
        let with_cells = Message::Clock(clock.clone().with_members_in(self.member_cells()));
        // Past some 13 000 members the cells would take the clock beyond
        // one payload: it goes without them (robots keep the last they had).
        if self.membership.len() > CELLS_CHECKED_ABOVE
            && coverage_wire::encode(&with_cells).len() > coverage_wire::MAX_PAYLOAD
        {
            return Message::Clock(clock.with_members(self.membership.ids()));
        }
        with_cells
    }

    /// Each member and the grid cell its controlled point is in (projected
    /// onto the arena, as robots make their positions and the counts are).
    fn member_cells(&self) -> impl Iterator<Item = (u32, u32)> + '_ {
        let domain = self.scenario.rect();
        self.membership.iter().map(move |(id, m)| {
            let p = domain.project(m.pose.controlled_point(&self.scenario.dynamics));
            let cell = self.grid.index(self.grid.cell_of([p.x, p.y]));
            (id, u32::try_from(cell).unwrap_or(u32::MAX))
        })
    }

    /// Robots per neighbourhood cell, from where the members stand (the
    /// cell each one publishes on); a silent member is not counted, so
    /// nobody waits for its position.
    fn occupancy(&self) -> Vec<u16> {
        let domain = self.scenario.rect();
        let points: Vec<[f64; 2]> = self
            .membership
            .iter()
            .filter(|(id, _)| !self.answers.is_silent(*id))
            .map(|(_, m)| {
                let p = domain.project(m.pose.controlled_point(&self.scenario.dynamics));
                [p.x, p.y]
            })
            .collect();
        self.grid.occupancy(&points)
    }

    /// A member was lost while the world waits for tick `k`: the tick's
    /// clock again, without it.
    pub(super) fn recount(&self, k: u64, out: &mut Vec<WorldOutput>) {
        out.push(WorldOutput::Net(Net::Put(
            Topic::Clock,
            self.clock_msg(k, ClockPhase::Recount),
        )));
    }

    /// What tick `k` began with: the members and the poses they were sent.
    fn tick_state(&self, k: u64, steps: u64) -> TickState {
        let t = self.run_time;
        let ids = self.answers.tick_ids().to_vec();
        TickState {
            k,
            steps,
            t,
            last: ids
                .iter()
                .map(|id| {
                    self.answers
                        .get(*id)
                        .map_or((0, 0), |c| (c.status, c.density_version))
                })
                .collect(),
            poses: ids
                .iter()
                .filter_map(|id| self.membership.get(*id))
                .map(|m| m.pose)
                .collect(),
            ids,
            density_version: self.scenario.density.version_at(t),
            effort_total: self.effort_total,
        }
    }

    /// Applies the commands of `tick` at `now` within the actuator limits
    /// and steps every member that was one at its start: its own command,
    /// or (where the clock reuses late ones) its last within the clock's
    /// hold ticks, else no motion.
    pub(super) fn step(&mut self, now: Time, tick: u64, out: &mut Vec<WorldOutput>) {
        let dt = self.scenario.time.dt;
        let dynamics = self.scenario.dynamics;
        let rule = self.clock.step_rule();
        let ids = self.answers.tick_ids().to_vec();
        let mut step = TickStep {
            k: tick,
            t: tick as f64 * dt,
            applied: Vec::with_capacity(ids.len()),
            effort: 0.0,
            effort_applied: 0.0,
            latency: None,
            late: 0,
            members: 0,
            failures_pending: false,
        };
        for id in ids {
            let latest = self.answers.get(id);
            let on_time = latest.is_some_and(|c| c.tick == tick);
            // Said once, when it falls silent (see `answers`).
            if rule.say_missing && !on_time && !self.answers.is_silent(id) {
                out.push(WorldOutput::Notice(WorldNotice::NoAnswer { id, tick }));
            }
            let usable = latest
                .filter(|c| c.tick <= tick && c.tick.saturating_add(rule.hold_ticks) >= tick)
                .cloned();
            let Some(m) = self.membership.get_mut(id).filter(|m| m.joined_at <= tick) else {
                continue; // lost during the tick (and perhaps back since)
            };
            // A silent member was late once, when it fell silent: a robot
            // that hangs, or an id that never answers, does not make every
            // tick after it late.
            if !on_time && !self.answers.is_silent(id) {
                step.late += 1;
            }
            let (next, a) = apply(&dynamics, m.pose, to_command(usable.as_ref()), dt);
            m.pose = next;
            if let Some(c) = &usable {
                step.effort += c.u[0] * c.u[0] + c.u[1] * c.u[1];
            }
            step.effort_applied += a.point_velocity.norm_squared();
            step.applied.push(Applied {
                id,
                command: usable,
                on_time,
            });
        }
        step.latency = self.clock.latency(tick, now, self.sent, step.late);
        self.answers.close(tick);
        self.effort_total += step.effort * dt;
        step.members = self.membership.len();
        step.failures_pending = self.failures.pending();
        out.push(WorldOutput::Stepped(Box::new(step)));
    }

    /// The run is over: the robots are told, the observers get the end;
    /// the last clock goes out [`FINISHED_REPEATS`] times, [`FINISHED_GAP`]
    /// apart.
    fn finish(&mut self, now: Time, out: &mut Vec<WorldOutput>) {
        let end = WorldEnd {
            members: self
                .membership
                .iter()
                .map(|(id, m)| RobotRecord {
                    id,
                    joined_at: m.joined_at,
                })
                .collect(),
            failures: self.failures.all().to_vec(),
            density: self.scenario.density.clone(),
            tick_wall: now.since(self.started),
            rejected: self.rejected.clone(),
        };
        self.say_finished(now, FINISHED_REPEATS, out);
        out.push(WorldOutput::Finished(Box::new(end)));
    }

    /// Puts the run's last clock (`Finished`), and once more after
    /// [`FINISHED_GAP`] while `left` says so.
    pub(super) fn say_finished(&mut self, now: Time, left: usize, out: &mut Vec<WorldOutput>) {
        let steps = self.scenario.steps() as u64;
        out.push(WorldOutput::Net(Net::Put(
            Topic::Clock,
            self.clock_msg(steps, ClockPhase::Finished),
        )));
        let left = left.saturating_sub(1);
        self.phase = if left == 0 {
            Phase::Done
        } else {
            Phase::Closing {
                next: now + FINISHED_GAP,
                left,
            }
        };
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
