//! One control step: the certified cell (with the watch-radius policy),
//! the integrals, the `w` exchange (Lee–Neumann) and the command.

use coverage_dynamics::{Command, Pose};
use coverage_geometry::Vec2;
use coverage_laws::{Heard, LawKind, LawOutput, LawStatus};
use coverage_robot::{Decision, Observation};
use coverage_wire::{
    CommandMsg, Message, NeighbourTerm, NetStats, TermsMsg, Topic, WMsg, WireCommand, MAX_TERMS,
};

use super::run::{Robot, Stage};
use super::timing::{Realtime, Timing};
use super::tuning::{
    FIRST_CELL_PATIENCE, GROW, GROW_AFTER, LOCKSTEP_GROWTH, RECHECK, SHRINK_ABOVE, SHRINK_AFTER,
    SHRINK_TO,
};
use super::Ctx;
use crate::io::Net;
use crate::time::Time;

/// The status code a command carries for a law status (see
/// [`CommandMsg::status`]).
pub fn status_code(s: LawStatus) -> u8 {
    match s {
        LawStatus::Ok => 0,
        LawStatus::Infeasible => 1,
        LawStatus::Failed | LawStatus::NotLocal => 2,
        LawStatus::MissingNeighborData => 3,
        LawStatus::Degenerate => 4,
        LawStatus::Unsafe => 5,
    }
}

/// The status code of a command a robot sent without computing because it
/// lacks the density version its pose names: no motion.
pub const STATUS_MISSING_DENSITY: u8 = 6;

impl Robot {
    /// The positions that count at `tick`, into the scratch list.
    fn gather_known(&mut self, tick: u64) {
        self.known.clear();
        for m in self.positions.values() {
            if self.fresh(m.tick, tick) {
                self.known.push((m.id, Vec2::new(m.point[0], m.point[1])));
            }
        }
    }

    fn locate(&mut self, own: Vec2, tick: u64, radius: f64) -> Option<Observation> {
        self.gather_known(tick);
        self.brain.locate(own, &self.known, radius).ok()
    }

    /// The cell from what the robot heard, certified by the watch radius
    /// (`radius`, at least the watched one), widened when the certificate
    /// asks for more: lockstep fetches the farther cells for this tick and
    /// tries again (by at least a quarter per round); real time widens the
    /// watch only once cells have come out short for [`GROW_AFTER`] ticks in
    /// a row, from the next tick on, since a cell there is short mostly of
    /// positions still in flight. A watch short of the safety barriers'
    /// reach grows at once. The first tick computed in real time waits on
    /// for a certified cell (each new position recomputes it), up to
    /// [`FIRST_CELL_PATIENCE`] after its pose, and grows the watch then if
    /// it is still short.
    pub(super) fn compute(&mut self, cx: &mut Ctx<'_>, tick: u64, mut radius: f64) {
        let (Some(at), Some(own)) = (self.point(), self.generator(tick)) else {
            return;
        };
        let site = self.brain.project(at);
        let floor = GROW * self.brain.safety_reach();
        let mut obs = self.locate(own, tick, radius);
        while let Some(o) = obs {
            if (o.certified && radius >= floor) || radius > 2.0 * self.arena_diagonal {
                if let Timing::Realtime(rt) = &mut self.timing {
                    rt.short_ticks = 0;
                    rt.first_tick.get_or_insert(tick);
                    rt.first_cell_until = None;
                }
                break;
            }
            let asked = (GROW * o.required_radius).max(floor);
            match &mut self.timing {
                Timing::Realtime(rt) => {
                    // The first tick waits on for a certified cell.
                    let arrived = self.pose.map(|(_, at)| at);
                    if let (Some(until), true) =
                        (first_cell_wait(rt, tick, arrived), radius >= floor)
                    {
                        if cx.now < until {
                            rt.first_cell_until = Some(until);
                            self.stage_wake = Some(until);
                            return;
                        }
                        // It waited long enough for what was in flight:
                        // the cell is short of robots beyond the watch, so
                        // the watch grows now, while the world waits,
                        // rather than after GROW_AFTER ticks at the rate.
                        rt.first_cell_until = None;
                        radius = asked;
                        break;
                    }
                    if radius >= floor {
                        rt.short_ticks += 1;
                        if rt.short_ticks < GROW_AFTER {
                            break;
                        }
                    }
                    // From the next tick on: this tick's cell is only as
                    // good as what the robot heard within the old radius.
                    radius = asked;
                    break;
                }
                Timing::Lockstep(_) => {
                    let need = asked.max(radius * LOCKSTEP_GROWTH);
                    let cells = self.watch.cells_beyond([site.x, site.y], need);
                    if !cells.is_empty() {
                        // Resumed by `fetched`/`rewiden` with `need`.
                        return self.widen(cx, tick, need, cells);
                    }
                    radius = need;
                    obs = self.locate(own, tick, radius);
                }
            }
        }
        self.after_cell(cx, tick, radius, obs, site);
    }

    /// The cell is as good as it gets: narrow the watch after a comfortable
    /// spell, integrate, then the `w` exchange or the command.
    fn after_cell(
        &mut self,
        cx: &mut Ctx<'_>,
        tick: u64,
        mut radius: f64,
        obs: Option<Observation>,
        site: Vec2,
    ) {
        let Some((p, _)) = self.pose else {
            return;
        };
        // A cell is certified only if nobody the counts announced is missing.
        let complete = match &self.timing {
            Timing::Lockstep(ls) => ls.complete,
            Timing::Realtime(_) => true,
        };
        self.certified = obs.is_some_and(|o| o.certified) && complete;
        self.observed = obs.is_some();
        let floor = GROW * self.brain.safety_reach();
        if let Some(o) = obs {
            if radius > SHRINK_ABOVE * o.required_radius.max(floor) {
                self.watch.slack_ticks += 1;
            } else {
                self.watch.slack_ticks = 0;
            }
            // The start radius is a guess, not a need: the first certified
            // cell narrows the watch at once. After that, only a comfortable
            // spell does, so that the watch does not flap.
            let first = o.certified && !self.watch.settled;
            if self.watch.slack_ticks > SHRINK_AFTER || (first && self.watch.slack_ticks > 0) {
                radius = (SHRINK_TO * o.required_radius).max(floor);
                self.watch.slack_ticks = 0;
            }
            self.watch.settled |= o.certified;
        }
        if radius != self.watch.radius {
            // Declared now, before this tick's command: causally before the
            // next tick's positions at the router.
            self.update_watch(cx, [site.x, site.y], radius);
        }
        if obs.is_some() {
            self.brain
                .integrate(&self.density, self.density_time(p.time));
        }
        self.neighbours = self.brain.cell().neighbors();
        let neighbours = &self.neighbours;
        self.from_delaunay = self
            .positions
            .values()
            .filter(|m| m.tick == tick && neighbours.binary_search(&m.id).is_ok())
            .count() as u32;
        let kind = self.brain.law().kind;
        if kind.needs_neighbor_w() {
            let msg = if kind == LawKind::MinEnergySwarm {
                let terms = self
                    .brain
                    .neighbour_terms()
                    .into_iter()
                    .take(MAX_TERMS)
                    .map(|(j, v)| NeighbourTerm::new(j, [v.x, v.y]))
                    .collect();
                let rate = self.brain.shared_rate();
                Message::Terms(TermsMsg::new(self.id, tick, [rate.x, rate.y], terms))
            } else {
                let w = self.brain.w();
                Message::W(WMsg::new(self.id, tick, [w.x, w.y]))
            };
            if let Some(own) = self.watch.own_topic(self.id) {
                cx.net(Net::Put(own, msg));
            }
            self.stage = Stage::WaitingW(tick);
            match &mut self.timing {
                Timing::Lockstep(ls) => {
                    ls.waiting_since = cx.now;
                    self.stage_wake = Some(cx.now + RECHECK);
                    if self.all_w(tick) {
                        self.finish(cx, tick);
                    }
                }
                Timing::Realtime(_) => self.stage_wake = Some(cx.now + self.realtime_wait / 2),
            }
            return;
        }
        self.finish(cx, tick);
    }

    /// The law's command for `tick`, sent to the world.
    pub(super) fn finish(&mut self, cx: &mut Ctx<'_>, tick: u64) {
        let Some((p, arrived)) = self.pose else {
            return;
        };
        self.stage = Stage::Idle;
        self.stage_wake = None;
        let pose = Pose::from_array(p.pose);
        let (d, status) = if self.density_short || !self.observed {
            // Without the density in force (or a cell) there is nothing
            // sound to compute: no motion.
            let stop = LawOutput::new(Vec2::zeros(), 0.0, LawStatus::Failed);
            let code = if self.density_short {
                STATUS_MISSING_DENSITY
            } else {
                status_code(LawStatus::Failed)
            };
            (self.brain.command_for(pose, stop), code)
        } else {
            let neighbor_w: Vec<Heard> = self
                .brain
                .integrals()
                .dg_dx_neighbors
                .iter()
                .filter_map(|(j, _)| self.ws.get(j))
                .filter(|m| self.fresh(m.0, tick))
                .map(|m| m.1)
                .collect();
            let d = self.brain.decide(pose, &neighbor_w);
            let code = status_code(d.status);
            (d, code)
        };
        let msg = self.command(cx, tick, &p, arrived, d, status);
        cx.net(Net::Put(Topic::Command(self.id), Message::Command(msg)));
    }

    fn command(
        &self,
        cx: &Ctx<'_>,
        tick: u64,
        p: &coverage_wire::PoseMsg,
        arrived: crate::time::Time,
        d: Decision,
        status: u8,
    ) -> CommandMsg {
        let command = match d.command {
            Command::Velocity(u) => WireCommand::Velocity([u.x, u.y]),
            Command::Unicycle { v, omega } => WireCommand::Unicycle { v, omega },
        };
        let stats = NetStats::new(
            self.positions_this_tick,
            self.from_delaunay,
            0,
            0,
            cx.rejected_total(),
        )
        .with_rejections(cx.rejections());
        let compute_us = cx.now.since(arrived).as_micros().min(u32::MAX as u128) as u32;
        CommandMsg::new(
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
            compute_us,
            self.neighbours.clone(),
            stats,
            self.density.version_at(self.density_time(p.time)),
        )
    }
}

/// Until when tick `tick` may wait for a certified cell: only the first
/// tick computed in real time does, [`FIRST_CELL_PATIENCE`] after its
/// pose `arrived`.
fn first_cell_wait(rt: &mut Realtime, tick: u64, arrived: Option<Time>) -> Option<Time> {
    if *rt.first_tick.get_or_insert(tick) != tick {
        return None;
    }
    rt.first_cell_until
        .or_else(|| arrived.map(|at| at + FIRST_CELL_PATIENCE))
}
