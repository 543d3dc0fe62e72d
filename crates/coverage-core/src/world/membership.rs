//! Who takes part: the robots alive (by their liveliness tokens), their
//! hellos, the ids granted to `--id auto` robots, and the members with
//! their poses.

use std::collections::{BTreeMap, BTreeSet};

use coverage_dynamics::Pose;
use coverage_geometry::{Rect, Vec2};
use coverage_wire::HelloMsg;

use crate::io::Rejection;
use crate::time::Time;

/// A granted id whose robot shows no liveliness token within this is given
/// back (a robot declares its token within a second of its claim).
pub(super) const CLAIM_TTL: std::time::Duration = std::time::Duration::from_secs(10);
/// Claims outstanding at most: past this a claim gets no answer (the robot
/// asks again) until older ones are taken up or expire.
pub(super) const MAX_PENDING_CLAIMS: usize = 1024;
/// Robots alive or said hello that the world keeps track of at most: the
/// largest scenario's robots twice over (a flood of ids goes no further).
const MAX_WAITING: usize = 2 * coverage_scenario::MAX_ROBOTS;
/// Ids beyond the scenario's robots that the world admits (and grants to
/// `--id auto` robots) at least: ids `0..N + max(N, SPARE_IDS)` take part,
/// any other is refused (a flood of made-up ids, or a certificate for an
/// id the swarm never issued, goes no further).
pub const SPARE_IDS: usize = 64;
/// A robot placed by the world starts on a point of this many by this many
/// over the arena.
const FREE_SPOT_GRID: usize = 32;

/// One robot taking part.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Member {
    pub pose: Pose,
    pub joined_at: u64,
}

/// The world's book of who takes part.
#[derive(Debug, Clone)]
pub(crate) struct Membership {
    members: BTreeMap<u32, Member>,
    hellos: BTreeMap<u32, HelloMsg>,
    alive: BTreeSet<u32>,
    /// Ids granted to `--id auto` robots, with when: released when the
    /// robot's token goes, or after [`CLAIM_TTL`] if it never showed one.
    claimed: BTreeMap<u32, Time>,
    /// Ids below this take part (see [`SPARE_IDS`]).
    id_limit: u32,
}

/// The ids a swarm of `robots` admits: `0..id_limit(robots)`.
pub fn id_limit(robots: usize) -> u32 {
    let n = robots.min(coverage_scenario::MAX_ROBOTS);
    u32::try_from(n + n.max(SPARE_IDS)).unwrap_or(u32::MAX)
}

impl Membership {
    /// The book of a swarm of `robots` (the scenario's).
    pub fn new(robots: usize) -> Self {
        Self {
            members: BTreeMap::new(),
            hellos: BTreeMap::new(),
            alive: BTreeSet::new(),
            claimed: BTreeMap::new(),
            id_limit: id_limit(robots),
        }
    }

    fn known(&self, id: u32) -> Result<(), Rejection> {
        if id < self.id_limit {
            Ok(())
        } else {
            Err(Rejection::UnknownId)
        }
    }

    /// A robot said hello; a pose outside `arena` is no place to start.
    ///
    /// # Errors
    /// [`Rejection::UnknownId`]: an id the swarm does not admit;
    /// [`Rejection::TooMany`]: hellos of ids with no token yet wait, but not
    /// without end.
    pub fn hello(&mut self, h: &HelloMsg, arena: &Rect) -> Result<(), Rejection> {
        self.known(h.id)?;
        if self.hellos.len() >= MAX_WAITING && !self.hellos.contains_key(&h.id) {
            return Err(Rejection::TooMany);
        }
        let mut h = *h;
        h.pose = h
            .pose
            .filter(|p| arena.contains(Vec2::new(p[0], p[1]), 0.0));
        self.hellos.insert(h.id, h);
        Ok(())
    }

    /// Robot `id`'s token came.
    ///
    /// # Errors
    /// [`Rejection::UnknownId`]: an id the swarm does not admit;
    /// [`Rejection::TooMany`]: past the most the world keeps track of.
    pub fn came(&mut self, id: u32) -> Result<(), Rejection> {
        self.known(id)?;
        if self.alive.len() >= MAX_WAITING && !self.members.contains_key(&id) {
            return Err(Rejection::TooMany);
        }
        self.alive.insert(id);
        Ok(())
    }

    /// Whether robot `id`'s token is alive, as seen.
    pub fn is_alive(&self, id: u32) -> bool {
        self.alive.contains(&id)
    }

    /// Robot `id`'s token went: its id is free again (a restarted robot may
    /// claim it back) and, back, it says hello again. Returns whether it
    /// was a member.
    pub fn went(&mut self, id: u32) -> bool {
        self.alive.remove(&id);
        self.claimed.remove(&id);
        self.hellos.remove(&id);
        self.members.remove(&id).is_some()
    }

    /// Member `id` is dropped for its silence while its token lives: to
    /// take part again it says hello again. Returns whether it was one.
    pub fn drop_member(&mut self, id: u32) -> bool {
        self.hellos.remove(&id);
        self.members.remove(&id).is_some()
    }

    /// Robots alive that said hello and are not members yet.
    pub fn ready(&self) -> impl Iterator<Item = u32> + '_ {
        self.alive
            .iter()
            .copied()
            .filter(|id| self.hellos.contains_key(id) && !self.members.contains_key(id))
    }

    /// Whether `expect` robots are ready. The count walks every robot: only
    /// once enough said hello and hold a token (otherwise starting a large
    /// swarm is quadratic).
    pub fn enough(&self, expect: usize) -> bool {
        self.alive.len() >= expect && self.hellos.len() >= expect && self.ready().count() >= expect
    }

    /// A claim for an id at `now`: the lowest free one, unless too many are
    /// outstanding. A claim whose robot never showed up is given back.
    pub fn claim(&mut self, now: Time) -> Option<u32> {
        let alive = &self.alive;
        self.claimed
            .retain(|id, at| alive.contains(id) || now.since(*at) < CLAIM_TTL);
        if self.claimed.len() >= MAX_PENDING_CLAIMS {
            return None;
        }
        let id = self.free_id()?;
        self.claimed.insert(id, now);
        Some(id)
    }

    /// The lowest id the swarm admits that nobody holds, was granted, or
    /// announced itself with: the scenario's poses are used in order, and
    /// no id is granted twice.
    fn free_id(&self) -> Option<u32> {
        (0..self.id_limit).find(|id| {
            !self.claimed.contains_key(id)
                && !self.alive.contains(id)
                && !self.members.contains_key(id)
                && !self.hellos.contains_key(id)
        })
    }

    /// Robots that are ready join from `tick`, at their own pose, else
    /// `scenario_pose(id)`, else the spot of `arena` farthest from every
    /// member. Returns the ids admitted.
    pub fn admit(
        &mut self,
        tick: u64,
        arena: &Rect,
        scenario_pose: impl Fn(u32) -> Option<[f64; 3]>,
    ) -> Vec<u32> {
        let ready: Vec<u32> = self.ready().collect();
        for &id in &ready {
            let pose = self.hellos[&id]
                .pose
                .or_else(|| scenario_pose(id))
                .unwrap_or_else(|| self.free_spot(arena));
            self.members.insert(
                id,
                Member {
                    pose: Pose::from_array(pose),
                    joined_at: tick,
                },
            );
        }
        ready
    }

    /// Where a robot that brings no pose and has none in the scenario
    /// starts: the point of a fixed grid over the arena farthest from
    /// every member (ties to the first, row by row), so that robots
    /// admitted together never share a spot.
    fn free_spot(&self, r: &Rect) -> [f64; 3] {
        let taken: Vec<Vec2> = self
            .members
            .values()
            .map(|m| Vec2::new(m.pose.x, m.pose.y))
            .collect();
        if taken.is_empty() {
            let c = r.center();
            return [c.x, c.y, 0.0];
        }
        let mut best = (r.center(), f64::NEG_INFINITY);
        for i in 0..FREE_SPOT_GRID {
            for j in 0..FREE_SPOT_GRID {
                let f = |k: usize| (k as f64 + 0.5) / FREE_SPOT_GRID as f64;
                let p = Vec2::new(
                    r.min.x + f(j) * (r.max.x - r.min.x),
                    r.min.y + f(i) * (r.max.y - r.min.y),
                );
                let gap = taken
                    .iter()
                    .map(|q| (p - q).norm_squared())
                    .fold(f64::INFINITY, f64::min);
                if gap > best.1 {
                    best = (p, gap);
                }
            }
        }
        [best.0.x, best.0.y, 0.0]
    }

    /// Whether `id` is a member.
    pub fn is_member(&self, id: u32) -> bool {
        self.members.contains_key(&id)
    }

    /// The members, ascending by id.
    pub fn iter(&self) -> impl Iterator<Item = (u32, &Member)> {
        self.members.iter().map(|(id, m)| (*id, m))
    }

    /// The members' ids, ascending.
    pub fn ids(&self) -> impl Iterator<Item = u32> + '_ {
        self.members.keys().copied()
    }

    /// Member `id`.
    pub fn get(&self, id: u32) -> Option<&Member> {
        self.members.get(&id)
    }

    /// Member `id`, to move it.
    pub fn get_mut(&mut self, id: u32) -> Option<&mut Member> {
        self.members.get_mut(&id)
    }

    /// How many members there are.
    pub fn len(&self) -> usize {
        self.members.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arena() -> Rect {
        Rect::new([0.0, 3.0], [0.0, 1.0]).unwrap()
    }

    #[test]
    fn a_robot_is_ready_once_alive_and_greeted_then_admitted_where_it_says() {
        let mut m = Membership::new(6);
        m.came(4).unwrap();
        assert!(!m.enough(1), "no hello yet");
        m.hello(&HelloMsg::new(4, Some([1.0, 0.5, 0.0])), &arena())
            .unwrap();
        m.hello(&HelloMsg::new(5, Some([9.0, 9.0, 0.0])), &arena())
            .unwrap();
        assert!(m.enough(1) && !m.enough(2));
        assert_eq!(m.admit(3, &arena(), |_| None), vec![4]);
        assert_eq!(m.get(4).map(|r| (r.pose.x, r.joined_at)), Some((1.0, 3)));
        m.came(5).unwrap();
        assert_eq!(m.admit(4, &arena(), |_| Some([2.0, 0.5, 0.0])), vec![5]);
        assert_eq!(
            m.get(5).map(|r| r.pose.x),
            Some(2.0),
            "outside the arena: the scenario's"
        );
        assert!(m.went(4));
        assert!(!m.went(4));
        assert_eq!(m.ids().collect::<Vec<_>>(), vec![5]);
    }

    #[test]
    fn claims_grant_the_lowest_free_id_once_and_expire() {
        let mut m = Membership::new(6);
        let t = |s: f64| Time::from_secs_f64(s);
        m.came(0).unwrap();
        assert_eq!(m.claim(t(0.0)), Some(1));
        assert_eq!(m.claim(t(1.0)), Some(2));
        // Robot 1 never showed its token: its id comes back.
        assert_eq!(m.claim(t(11.0)), Some(1));
    }

    #[test]
    fn robots_placed_by_the_world_never_share_a_spot() {
        let mut m = Membership::new(6);
        for id in 0..3 {
            m.came(id).unwrap();
            m.hello(&HelloMsg::new(id, None), &arena()).unwrap();
            m.admit(0, &arena(), |_| None);
        }
        let mut xs: Vec<(i64, i64)> = m
            .iter()
            .map(|(_, r)| ((r.pose.x * 1e6) as i64, (r.pose.y * 1e6) as i64))
            .collect();
        xs.dedup();
        assert_eq!(xs.len(), 3);
    }
}
