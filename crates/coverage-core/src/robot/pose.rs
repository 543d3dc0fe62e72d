//! The world's poses: which to take (plausible ticks, confirmed jumps, the
//! density version they name), what taking one does (the watch, the
//! staleness window, the position sent, the tick's gathering), the density
//! fetched for a pose that waits, and losing the world.

use coverage_dynamics::Pose;
use coverage_geometry::Vec2;
use coverage_wire::{DensityMsg, Message, Pattern, PoseMsg, PositionMsg, Topic};

use super::plausible::{self, PoseTick};
use super::queries::Pending;
use super::robot::{Robot, Stage};
use super::{Ctx, RobotNotice};
use crate::io::{Net, Rejection};

impl Robot {
    /// A real robot must not drive blind: if the world falls silent, the
    /// robot drops its pose (sending nothing: it commands no motion), forgets
    /// its neighbours and the density updates (a world that comes back
    /// starts its own clock, from the scenario's density; one that was only
    /// stalled names its versions again, and the robot fetches them) and
    /// says hello again, with its last pose, until a world answers.
    pub(super) fn world_lost(&mut self, cx: &mut Ctx<'_>) {
        if let Some((p, _)) = self.pose.take() {
            cx.notice(RobotNotice::WorldLost {
                after: self.tuning.world_timeout,
                tick: p.tick,
            });
            self.last_pose = Some(p.pose);
            self.stage = Stage::Idle;
            self.timers.set_stage(None);
            self.hood.forget();
            self.density.reset();
            self.timers
                .set_hello(Some(cx.now + self.tuning.hello_period));
            self.pace.world_lost();
            self.world.forget_clock();
        }
    }

    pub(super) fn on_pose(&mut self, cx: &mut Ctx<'_>, p: &PoseMsg) {
        let own = self.judging_tick();
        // No genuine pose lies beyond the run's last tick.
        if p.tick > self.fixed.steps {
            cx.reject(Rejection::FutureTick);
            return;
        }
        let (jump, stale) = (self.fixed.max_pose_jump, self.tuning.stale_ticks);
        match plausible::pose_tick(own, p.tick, jump, stale) {
            PoseTick::Next if own.is_none() && !self.world.confirmed(p.tick, jump, stale) => {
                cx.reject(Rejection::FutureTick);
                return;
            }
            PoseTick::Next => {}
            PoseTick::Old => {
                self.heard_world(cx.now); // a duplicate: the world is there
                return;
            }
            PoseTick::Implausible(Rejection::StaleTick)
                if self.pose.is_some()
                    && self.world.silent_for(cx.now) >= self.tuning.world_timeout =>
            {
                // The world has sent only poses far behind the robot's own
                // tick for its timeout: its tick is the wrong one (a forged
                // pose it took, or a world that started again). It starts
                // over from this pose, as after losing the world.
                cx.reject(Rejection::StaleTick);
                self.world_lost(cx);
                if self.pose.is_none() {
                    self.on_pose(cx, p);
                }
                return;
            }
            PoseTick::Implausible(why) => {
                cx.reject(why);
                return;
            }
        }
        if self.world.hold_if_ahead(p) {
            return; // taken when a clock names its tick
        }
        if let Stage::Gathering(k) | Stage::Exchanging(k) = self.stage {
            if self.pace.waits_for_command(k) && self.world.hold_while_computing(k, p) {
                return; // taken once its command for `k` is out
            }
        }
        self.heard_world(cx.now);
        let (notices, refused) = self.density.confirm(p.density_version, p.density_digest);
        for n in notices {
            cx.notice(n);
        }
        for _ in 0..refused {
            cx.reject(Rejection::UnconfirmedDensity);
        }
        // The world announces an update before the first pose that names
        // its version; one still in flight is fetched before computing.
        if p.density_version > self.density.version() {
            self.stage = Stage::Syncing(*p);
            self.timers.set_stage(None);
            // Its neighbours need its position whatever the density: sent
            // now, they compute their cells with it while it fetches.
            let point = Pose::from_array(p.pose).controlled_point(&self.fixed.dynamics);
            let site = self.brain.project(point);
            let radius = self.hood.watch.radius;
            self.update_watch(cx, [site.x, site.y], radius);
            self.publish_position(cx, p.tick, point);
            if !self.queries.syncing() {
                let query = cx.query_id();
                self.queries.sent(query, Pending::Density(Vec::new()));
                cx.net(Net::Query {
                    query,
                    target: Pattern::Exact(Topic::Density),
                    timeout: self.tuning.query_timeout,
                });
            }
            return;
        }
        self.accept_pose(cx, *p);
    }

    /// Puts the robot's position of `tick` on its cell's key (the watch
    /// already moved to where it stands) if its policy says so, and keeps
    /// it for queries.
    fn publish_position(&mut self, cx: &mut Ctx<'_>, tick: u64, point: Vec2) {
        let msg = PositionMsg::new(self.id, tick, [point.x, point.y]);
        if !self.hood.make_position(msg) {
            return; // sent while it fetched the density
        }
        if !self.pace.publishes(self.id, tick) {
            return; // not its tick: queries still get it
        }
        if let Some(own) = self.hood.watch.own_topic(self.id) {
            self.hood.put_position(msg);
            cx.net(Net::Put(own, Message::Position(msg)));
        }
    }

    pub(super) fn accept_pose(&mut self, cx: &mut Ctx<'_>, p: PoseMsg) {
        if let Some((before, _)) = &self.pose {
            self.world.pose_gap(before.tick, p.tick);
        }
        self.pose = Some((p, cx.now));
        self.last_pose = Some(p.pose);
        self.world.took_pose(p.tick);
        self.timers.set_hello(None);
        self.density_short = p.density_version > self.density.version();
        // Poses only move forward (taken no later than its tick's time,
        // whatever the message says).
        self.density
            .forget_before(p.time.min(p.tick as f64 * self.fixed.dt));
        let point = self.point().unwrap_or_else(Vec2::zeros);
        let site = self.brain.project(point);
        let reach = self.hood.reach(site, self.tuning.keep_neighbours);
        let radius = self.hood.watch.radius.max(reach);
        self.update_watch(cx, [site.x, site.y], radius);
        if !self.keeps_stale() {
            self.hood.prune(p.tick, self.tuning.stale_ticks);
        }
        // Positions of this tick that arrived before the pose count too.
        self.recount(p.tick);
        self.publish_position(cx, p.tick, point);
        self.stage = Stage::Gathering(p.tick);
        self.timers.set_stage(None);
        let go = self.ask(cx.now, p.tick, |pace, look| pace.begin(p.tick, look));
        self.go(cx, p.tick, go);
    }

    /// The world's answer to the density query: take what is missing, in
    /// order (see [`super::density::Densities::sync`]), then the pose that
    /// was waiting for it.
    pub(super) fn synced(&mut self, cx: &mut Ctx<'_>, got: Vec<DensityMsg>) {
        let waiting = match &self.stage {
            Stage::Syncing(p) => Some(p.time.min(p.tick as f64 * self.fixed.dt)),
            _ => None,
        };
        let named = match &self.stage {
            Stage::Syncing(p) => Some((p.density_version, p.density_digest)),
            _ => None,
        };
        let (notices, refused) = self.density.sync(got, waiting, named);
        for n in notices {
            cx.notice(n);
        }
        for _ in 0..refused {
            cx.reject(Rejection::UnconfirmedDensity);
        }
        if let Stage::Syncing(p) = self.stage.clone() {
            let have = self.density.version();
            if have < p.density_version {
                cx.notice(RobotNotice::DensityBehind {
                    want: p.density_version,
                    have,
                });
            }
            self.accept_pose(cx, p);
        }
    }
}
