//! One control step: the certified cell, the integrals, the `w` exchange
//! (Lee–Neumann) and the command.

use std::time::Instant;

use coverage_dynamics::{Command, Pose};
use coverage_geometry::Vec2;
use coverage_laws::LawStatus;
use coverage_wire::{CommandMsg, Message, NetStats, WMsg, WireCommand};

use super::*;

impl Robot {
    /// Whether a neighbour's message of `sent` counts at tick `tick`: in
    /// lockstep only this tick's, in real time up to [`STALE_TICKS`] old.
    fn fresh(&self, sent: u64, tick: u64) -> bool {
        if self.lockstep {
            sent == tick
        } else {
            sent + STALE_TICKS >= tick
        }
    }

    pub(super) fn known(&self, tick: u64) -> Vec<(u32, Vec2)> {
        self.positions
            .values()
            .filter(|m| self.fresh(m.tick, tick))
            .map(|m| (m.id, Vec2::new(m.point[0], m.point[1])))
            .collect()
    }

    /// Cell (certified, fetching farther cells if needed), integrals, and
    /// then either the `w` exchange or the command.
    pub(super) async fn after_positions(&mut self, tick: u64) -> Result<(), String> {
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
                self.short_ticks = 0;
                break;
            }
            // In real time a cell is short mostly of positions still in
            // flight, and a wider watch would only bring more of them. So
            // real time widens the watch only once cells have come out short
            // for [`GROW_AFTER`] ticks in a row, and then as far as what the
            // robot knows asks. (On the first tick a robot has heard almost
            // nobody, and its cell asks for most of the arena.) A watch
            // short of the safety barriers' reach grows at once. Lockstep
            // fetches until certified, growing by at least a quarter per
            // round.
            if !self.lockstep && radius >= floor {
                self.short_ticks += 1;
                if self.short_ticks < GROW_AFTER {
                    break;
                }
            }
            let asked = (GROW * o.required_radius).max(floor);
            let need = if self.lockstep {
                asked.max(radius * 1.25)
            } else {
                asked
            };
            if self.lockstep {
                // Query the farther cells until they hold as many robots as
                // the tick's counts say (or the time runs out).
                let cells = self.nb.cells_beyond(site_a, need);
                let mut short = cells.clone();
                while !short.is_empty() {
                    self.fetch(&short).await;
                    short = self.shortfall(tick, &cells);
                    if self.waiting_since.elapsed() >= COMPLETE_TIMEOUT {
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
            // The start radius is a guess, not a need: the first certified
            // cell narrows the watch at once. After that, only a comfortable
            // spell does, so that the watch does not flap.
            let first = o.certified && !self.settled;
            if self.slack_ticks > SHRINK_AFTER || (first && self.slack_ticks > 0) {
                radius = (SHRINK_TO * o.required_radius).max(floor);
                self.slack_ticks = 0;
            }
            self.settled |= o.certified;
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
                self.waiting_since = Instant::now();
                self.deadline = Some(tokio::time::Instant::now() + RECHECK);
                if self.all_w(tick) {
                    return self.finish(tick).await;
                }
            }
            return Ok(());
        }
        self.finish(tick).await
    }

    pub(super) async fn finish(&mut self, tick: u64) -> Result<(), String> {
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
            .filter(|m| self.fresh(m.tick, tick))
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
            .allowed_destination(Locality::Remote)
            .await
            .map_err(|e| e.to_string())
    }
}
