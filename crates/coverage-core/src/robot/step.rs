//! One control step: the certified cell (with the watch-radius policy),
//! the integrals, the second exchange (Lee–Neumann's `w`,
//! `min_energy_swarm`'s terms) and the command.

use coverage_dynamics::{Command, Pose};
use coverage_geometry::Vec2;
use coverage_laws::{Heard, LawKind, LawOutput, LawStatus};
use coverage_robot::{Decision, Observation};
use coverage_wire::{
    CommandMsg, Message, NeighbourTerm, NetStats, PoseMsg, TermsMsg, Topic, WMsg, WireCommand,
    MAX_TERMS,
};

use super::pace::Short;
use super::robot::{Robot, Stage};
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
    /// The cell from the positions that count at `tick`, certified out to
    /// `radius`.
    fn locate(&mut self, own: Vec2, tick: u64, radius: f64) -> Option<Observation> {
        let pace = &self.pace;
        let known = self.hood.known(|sent| pace.fresh(sent, tick));
        self.brain.locate(own, known, radius).ok()
    }

    /// The cell from what the robot heard, certified by the watch radius
    /// (`radius`, at least the watched one). When the certificate asks for
    /// more (or the safety barriers' reach is beyond the watch), the
    /// robot's policy says what now: fetch farther cells and try again
    /// (lockstep), wait on for more positions, or go on and widen the watch
    /// from the next tick (real time).
    pub(super) fn compute(&mut self, cx: &mut Ctx<'_>, tick: u64, mut radius: f64) {
        let (Some(at), Some(own)) = (self.point(), self.generator(tick)) else {
            return;
        };
        let site = self.brain.project(at);
        let floor = self.tuning.grow * self.brain.safety_reach();
        let mut obs = self.locate(own, tick, radius);
        while let Some(o) = obs {
            if (o.certified && radius >= floor) || radius > 2.0 * self.fixed.arena_diagonal {
                self.pace.certified(tick);
                break;
            }
            let asks = (self.tuning.grow * o.required_radius).max(floor);
            let short = self.ask(cx.now, tick, |pace, look| {
                pace.short(tick, radius, asks, floor, site, look)
            });
            match short {
                Short::Accept(r) => {
                    radius = r;
                    break;
                }
                Short::WaitUntil(t) => {
                    self.timers.set_stage(Some(t));
                    return;
                }
                // Resumed once they are fetched.
                Short::Widen(cells) => return self.fetch(cx, tick, &cells),
                Short::Retry(r) => {
                    radius = r;
                    obs = self.locate(own, tick, radius);
                }
            }
        }
        self.after_cell(cx, tick, radius, obs, site);
    }

    /// The cell is as good as it gets: narrow the watch after a comfortable
    /// spell, integrate, then the second exchange or the command.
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
        self.certified = obs.is_some_and(|o| o.certified) && self.pace.complete();
        self.observed = obs.is_some();
        let t = self.tuning;
        let floor = t.grow * self.brain.safety_reach();
        if let Some(o) = obs {
            let watch = &mut self.hood.watch;
            if radius > t.shrink_above * o.required_radius.max(floor) {
                watch.slack_ticks += 1;
            } else {
                watch.slack_ticks = 0;
            }
            // The start radius is a guess, not a need: the first certified
            // cell narrows the watch at once. After that, only a comfortable
            // spell does, so that the watch does not flap.
            let first = o.certified && !watch.settled;
            if watch.slack_ticks > t.shrink_after || (first && watch.slack_ticks > 0) {
                radius = (t.shrink_to * o.required_radius).max(floor);
                watch.slack_ticks = 0;
            }
            watch.settled |= o.certified;
        }
        if radius != self.hood.watch.radius {
            // Declared now, before this tick's command: causally before the
            // next tick's positions at the router.
            self.update_watch(cx, [site.x, site.y], radius);
        }
        if obs.is_some() {
            let time = self.density_time(p.time);
            self.brain.integrate(self.density.held(), time);
        }
        self.hood
            .set_neighbours(tick, self.brain.cell().neighbors());
        let kind = self.brain.law().kind;
        if !kind.needs_neighbor_w() {
            return self.finish(cx, tick);
        }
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
        if let Some(own) = self.hood.watch.own_topic(self.id) {
            cx.net(Net::Put(own, msg));
        }
        self.stage = Stage::Exchanging(tick);
        let next = self.pace.exchange(cx.now);
        self.timers.set_stage(Some(next));
        if self.pace.exchange_ends_when_heard() && self.all_w(tick) {
            self.finish(cx, tick);
        }
    }

    /// The law's command for `tick`, sent to the world.
    pub(super) fn finish(&mut self, cx: &mut Ctx<'_>, tick: u64) {
        let Some((p, arrived)) = self.pose else {
            return;
        };
        self.stage = Stage::Idle;
        self.timers.set_stage(None);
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
                .filter_map(|(j, _)| self.hood.w(*j))
                .filter(|m| self.pace.fresh(m.0, tick))
                .map(|m| m.1)
                .collect();
            let d = self.brain.decide(pose, &neighbor_w);
            let code = status_code(d.status);
            (d, code)
        };
        let msg = self.command(cx, tick, &p, arrived, d, status);
        cx.net(Net::Put(Topic::Command(self.id), Message::Command(msg)));
        if let Some(next) = self.world.command_out() {
            self.on_pose(cx, &next);
        }
    }

    /// The messages of a tick it never took, so far.
    fn losses(&self) -> coverage_wire::Losses {
        let mut losses = self.world.losses();
        losses.position = self.hood.missed_positions();
        losses
    }

    fn command(
        &self,
        cx: &Ctx<'_>,
        tick: u64,
        p: &PoseMsg,
        arrived: Time,
        d: Decision,
        status: u8,
    ) -> CommandMsg {
        let command = match d.command {
            Command::Velocity(u) => WireCommand::Velocity([u.x, u.y]),
            Command::Unicycle { v, omega } => WireCommand::Unicycle { v, omega },
        };
        let stats = NetStats::new(
            self.hood.heard_count(),
            self.hood.delaunay_heard(),
            0,
            0,
            cx.rejected_total(),
        )
        .with_rejections(cx.rejections())
        .with_losses(self.losses());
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
            self.hood.neighbours().to_vec(),
            stats,
            self.density.held().version_at(self.density_time(p.time)),
        )
    }
}
