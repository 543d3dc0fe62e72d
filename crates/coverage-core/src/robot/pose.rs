//! The world's poses: which to take (plausible ticks, confirmed jumps,
//! the density version they name), what taking one does (the watch, the
//! staleness window, the position sent), and losing the world.

use coverage_dynamics::Pose;
use coverage_geometry::Vec2;
use coverage_wire::{Message, Pattern, PoseMsg, PositionMsg, Topic};

use super::plausible::{self, PoseTick};
use super::run::{Pending, Robot, Stage};
use super::timing::Timing;
use super::tuning::{HELLO_PERIOD, STALE_TICKS, WORLD_TIMEOUT};
use super::{Ctx, RobotNotice};
use crate::io::{Net, Rejection};

impl Robot {
    /// How far the watch must reach from `site` to keep hearing the last
    /// cell's Delaunay neighbours ([`super::tuning::KEEP_NEIGHBOURS`] times
    /// the farthest, by its last position heard).
    pub(super) fn neighbour_reach(&self, site: Vec2) -> f64 {
        self.neighbours
            .iter()
            .filter_map(|j| self.positions.get(j))
            .map(|m| (Vec2::new(m.point[0], m.point[1]) - site).norm())
            .fold(0.0, f64::max)
            * super::tuning::KEEP_NEIGHBOURS
    }

    /// Without a pose: whether a pose of tick `sent` may be taken. One far
    /// beyond the last tick the robot held (a forged one, or a world that
    /// ran on while this robot was away) waits for the next pose to confirm
    /// it: a world sends one every tick, a single forged packet does not.
    pub(super) fn confirmed(&mut self, sent: u64) -> bool {
        let Some(last) = self.last_tick else {
            return true;
        };
        if sent <= last.saturating_add(self.max_pose_jump) {
            return true;
        }
        let follows = self
            .far_pose
            .is_some_and(|t| sent > t && sent <= t.saturating_add(STALE_TICKS));
        if !follows {
            self.far_pose = Some(sent);
        }
        follows
    }

    /// A real robot must not drive blind: if the world falls silent, the
    /// robot drops its pose (sending nothing: it commands no motion), forgets
    /// its neighbours and the density updates (a world that comes back
    /// starts its own clock, from the scenario's density; one that was only
    /// stalled names its versions again, and the robot fetches them) and
    /// says hello again, with its last pose, until a world answers.
    pub(super) fn world_lost(&mut self, cx: &mut Ctx<'_>) {
        if let Some((p, _)) = self.pose.take() {
            cx.notice(RobotNotice::WorldLost {
                after: WORLD_TIMEOUT,
                tick: p.tick,
            });
            self.last_pose = Some(p.pose);
            self.stage = Stage::Idle;
            self.stage_wake = None;
            self.positions.clear();
            self.ws.clear();
            self.members = plausible::Members::default();
            self.latest = None;
            self.published = None;
            self.density.clone_from(&self.scenario_density);
            self.hello_wake = Some(cx.now + HELLO_PERIOD);
            // With no neighbour left, its next tick is a first one.
            if let Timing::Realtime(rt) = &mut self.timing {
                rt.first_tick = None;
                rt.first_cell_until = None;
            }
        }
    }

    pub(super) fn on_pose(&mut self, cx: &mut Ctx<'_>, p: &PoseMsg) {
        let waiting = match &self.stage {
            Stage::Syncing(q) => Some(q.tick),
            _ => None,
        };
        let own = self.tick().max(waiting);
        // No genuine pose lies beyond the run's last tick.
        if p.tick > self.steps {
            cx.reject(Rejection::FutureTick);
            return;
        }
        match plausible::pose_tick(own, p.tick, self.max_pose_jump) {
            PoseTick::Next if own.is_none() && !self.confirmed(p.tick) => {
                cx.reject(Rejection::FutureTick);
                return;
            }
            PoseTick::Next => {}
            PoseTick::Old => {
                self.last_world = cx.now; // a duplicate: the world is there
                return;
            }
            PoseTick::Implausible(Rejection::StaleTick)
                if self.pose.is_some() && cx.now.since(self.last_world) >= WORLD_TIMEOUT =>
            {
                // The world has sent only poses far behind the robot's own
                // tick for a second: its tick is the wrong one (a forged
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
        self.last_world = cx.now;
        // The world announces an update before the first pose that names
        // its version; one still in flight is fetched before computing.
        if p.density_version > self.density.latest_version() {
            self.stage = Stage::Syncing(*p);
            self.stage_wake = None;
            // Its neighbours need its position whatever the density: sent
            // now, they compute their cells with it while it fetches.
            let point = Pose::from_array(p.pose).controlled_point(&self.dynamics);
            let site = self.brain.project(point);
            self.update_watch(cx, [site.x, site.y], self.watch.radius);
            self.publish_position(cx, p.tick, point);
            if !self
                .queries
                .values()
                .any(|q| matches!(q, Pending::Density(_)))
            {
                let query = cx.query_id();
                self.queries.insert(query, Pending::Density(Vec::new()));
                cx.net(Net::Query {
                    query,
                    target: Pattern::Exact(Topic::Density),
                    timeout: super::tuning::QUERY_TIMEOUT,
                });
            }
            return;
        }
        self.accept_pose(cx, *p);
    }

    /// Puts the robot's position of `tick` on its cell's key (the watch
    /// already moved to where it stands), and keeps it for queries.
    fn publish_position(&mut self, cx: &mut Ctx<'_>, tick: u64, point: Vec2) {
        let msg = PositionMsg::new(self.id, tick, [point.x, point.y]);
        if self.latest == Some(msg) {
            return; // sent while it fetched the density
        }
        self.latest = Some(msg);
        if let Timing::Realtime(rt) = &self.timing {
            if !rt.publishes(self.id, tick, self.position_every) {
                return; // not its tick: queries still get it
            }
        }
        if let Some(own) = self.watch.own_topic(self.id) {
            self.published = Some(msg);
            cx.net(Net::Put(own, Message::Position(msg)));
        }
    }

    /// Counts the positions held of `tick` afresh (the tick's pose came, or
    /// a clock's members pruned what was held).
    pub(super) fn count_tick(&mut self, tick: u64) {
        self.heard_in.clear();
        self.block_missing = None;
        self.positions_this_tick = 0;
        let positions = std::mem::take(&mut self.positions);
        for m in positions.values().filter(|m| m.tick == tick) {
            self.count_heard(m);
        }
        self.positions = positions;
    }

    pub(super) fn accept_pose(&mut self, cx: &mut Ctx<'_>, p: PoseMsg) {
        self.pose = Some((p, cx.now));
        self.last_pose = Some(p.pose);
        self.last_tick = Some(p.tick);
        self.far_pose = None;
        self.hello_wake = None;
        self.finish_heard = false;
        self.density_short = p.density_version > self.density.latest_version();
        // Poses only move forward, so no later computation needs what was
        // over by this one's time (taken no later than its tick's, whatever
        // the message says): the history stays bounded.
        self.density
            .forget_before(p.time.min(p.tick as f64 * self.dt));
        let point = self.point().unwrap_or_else(Vec2::zeros);
        let site = self.brain.project(point);
        let radius = self.watch.radius.max(self.neighbour_reach(site));
        self.update_watch(cx, [site.x, site.y], radius);
        // Nothing older than the staleness window can count again.
        if !self.keeps_stale() {
            let oldest = p.tick.saturating_sub(STALE_TICKS);
            let newest = p.tick.saturating_add(plausible::AHEAD_TICKS);
            // Taken before the robot had a tick to judge them by, some may
            // lie beyond what a genuine neighbour sends.
            let near = |t: u64| (oldest..=newest).contains(&t);
            self.positions.retain(|_, m| near(m.tick));
            self.ws.retain(|_, m| near(m.0));
        }
        // Positions of this tick that arrived before the pose count too.
        self.count_tick(p.tick);
        if let Timing::Realtime(rt) = &mut self.timing {
            // Everyone heard for the ticks before (as many as a position
            // may be apart), even after this robot computed them: a
            // neighbour back from an outage, whose first positions come
            // late, is waited for from then on (taken at compute time, it
            // was left out tick after tick).
            let previous = p.tick.saturating_sub(self.position_every);
            rt.heard_last.clear();
            rt.heard_last.extend(
                self.positions
                    .values()
                    .filter(|m| m.tick >= previous)
                    .map(|m| m.id),
            );
        }
        self.publish_position(cx, p.tick, point);
        self.stage = Stage::Gathering(p.tick);
        self.stage_wake = None;
        match &self.timing {
            Timing::Lockstep(_) => self.start_completing(cx, p.tick),
            // Everyone it waits for may have sent already: on a tick none
            // of them is due ([`super::tuning::POSITION_EVERY`]), or ahead
            // of the pose.
            Timing::Realtime(_) if self.heard_all_again(p.tick) => {
                self.compute(cx, p.tick, self.watch.radius);
            }
            Timing::Realtime(_) => self.stage_wake = Some(cx.now + self.realtime_wait),
        }
    }
}
