//! The robot's link to the world: when it last heard it, the world's
//! liveliness tokens, a `Finished` clock held back, and the last tick it
//! held (against which a far pose waits for confirmation).

use std::time::Duration;

use coverage_wire::{Losses, PoseMsg};

use super::neighbourhood::MAX_COUNTED_GAP;

use crate::time::Time;

/// What a robot knows of the world's presence.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct WorldLink {
    /// When the world was last heard (a pose or a clock taken).
    last_heard: Time,
    /// The tick of the last pose the robot held (kept when it loses the
    /// world): a pose far beyond it is taken only once the next confirms it.
    last_tick: Option<u64>,
    /// A far pose's tick waiting for that confirmation.
    far_pose: Option<u64>,
    /// The world's liveliness tokens present, as seen: a restarted world's
    /// may be seen to come before the old one's is seen to go.
    tokens: u32,
    /// The world's liveliness token was seen to go (and none is left).
    gone: bool,
    /// A `Finished` clock came that was not plausible yet: it ends the run
    /// once the world's token is gone.
    finish_heard: bool,
    /// The latest tick of a clock the robot took.
    clock_tick: Option<u64>,
    /// The policy of the last clock taken since the world was last lost
    /// (`true`: lockstep), and that of the world followed before it.
    policy: Option<bool>,
    followed: Option<bool>,
    /// Clocks of both policies came since the world was last lost (the
    /// one before counting): one of them is forged, and a pose alone does
    /// not tell which.
    mixed: bool,
    /// The world's clocking policy is settled until the world is lost: a
    /// clock of it taken while the robot held a pose, or a pose taken
    /// after clocks of one policy alone. A forged clock of the other
    /// policy that came first (before the robot's first pose, or between
    /// two worlds) would otherwise settle it, and the robot would refuse
    /// every genuine clock after.
    policy_settled: bool,
    /// A pose ahead of that clock, held until a clock names its tick (the
    /// world puts a tick's clock before its poses): taken at once, a forged
    /// pose of a tick ahead would make every genuine one after it old.
    held: Option<PoseMsg>,
    /// The latest tick whose clock named this robot a member: the world
    /// waits for its command of that tick.
    named: Option<u64>,
    /// A pose after the tick the robot still computes, while the world
    /// waits for its command (in lockstep): held until the command is out
    /// or a clock says the world moved on, so that a forged pose of the
    /// next tick does not cost the robot the tick it is computing.
    next: Option<PoseMsg>,
    /// The world's messages of a tick the robot never took.
    losses: Losses,
}

impl WorldLink {
    /// The world was heard at `now`.
    pub fn heard(&mut self, now: Time) {
        self.last_heard = now;
    }

    /// When the world was last heard.
    pub fn last_heard(&self) -> Time {
        self.last_heard
    }

    /// How long the world has been silent at `now`.
    pub fn silent_for(&self, now: Time) -> Duration {
        now.since(self.last_heard)
    }

    /// Whether the world's token was seen to go, none being left.
    pub fn is_gone(&self) -> bool {
        self.gone
    }

    /// A world's liveliness token came (`alive`) or went. Returns whether
    /// the run ends now: the world is gone after a `Finished` clock it held.
    pub fn token(&mut self, alive: bool) -> bool {
        if alive {
            self.tokens += 1;
        } else {
            self.tokens = self.tokens.saturating_sub(1);
        }
        self.gone = !alive && self.tokens == 0;
        self.gone && self.finish_heard
    }

    /// A `Finished` clock that cannot end the run yet: it does once the
    /// world's token is gone.
    pub fn hold_finish(&mut self) {
        self.finish_heard = true;
    }

    /// Whether the world's clocking policy is settled, since the robot
    /// last lost the world: a clock of the other policy is then forged.
    pub fn policy_settled(&self) -> bool {
        self.policy_settled
    }

    /// The robot took a clock of `lockstep`'s policy, holding a pose or
    /// not.
    pub fn took_policy(&mut self, lockstep: bool, holding_pose: bool) {
        let before = self.policy.or(self.followed);
        self.mixed |= before.is_some_and(|b| b != lockstep);
        self.policy = Some(lockstep);
        self.policy_settled |= holding_pose;
    }

    /// The robot took a clock of `tick`: a pose held of that tick or an
    /// earlier one, to take now.
    pub fn took_clock(&mut self, tick: u64) -> Option<PoseMsg> {
        if let Some(before) = self.clock_tick {
            add_gap(&mut self.losses.clock, before, tick);
        }
        self.clock_tick = Some(self.clock_tick.map_or(tick, |t| t.max(tick)));
        self.held.take_if(|p| p.tick <= tick)
    }

    /// The robot, holding the pose of tick `before`, takes one of `tick`:
    /// the poses between never reached it, or came too late.
    pub fn pose_gap(&mut self, before: u64, tick: u64) {
        add_gap(&mut self.losses.pose, before, tick);
    }

    /// The world's messages of a tick the robot never took, so far (the
    /// neighbours' positions are the neighbourhood's).
    pub fn losses(&self) -> Losses {
        self.losses
    }

    /// Whether pose `p` lies beyond the tick after the latest clock taken:
    /// then it is held (the latest such), not taken. The tick after the
    /// clock's is never held, so one lost clock costs nothing; a forged
    /// pose of that tick costs the robot that tick, and a chain of forged
    /// poses, each the next, stops there.
    pub fn hold_if_ahead(&mut self, p: &PoseMsg) -> bool {
        let ahead = self
            .clock_tick
            .is_some_and(|t| p.tick > t.saturating_add(1));
        if ahead && self.held.is_none_or(|h| p.tick > h.tick) {
            if self.held.is_some() {
                self.replaced();
            }
            self.held = Some(*p);
        }
        ahead
    }

    /// The world was lost: its clock's tick no longer judges poses.
    pub fn forget_clock(&mut self) {
        self.clock_tick = None;
        self.followed = self.policy.or(self.followed);
        self.policy = None;
        self.mixed = false;
        self.policy_settled = false;
        self.held = None;
        self.named = None;
        self.next = None;
    }

    /// A clock of `tick` named this robot a member. Returns a pose held
    /// while the world waited for an earlier tick's command: the world
    /// moved on, so it is taken now.
    pub fn named(&mut self, tick: u64) -> Option<PoseMsg> {
        let before = self.named;
        self.named = Some(before.map_or(tick, |t| t.max(tick)));
        if before.is_some_and(|b| tick <= b) {
            return None; // a repeat: the robot still computes
        }
        // The world moved on: a pose held of its tick (or before) is taken
        // now, one of a later tick goes (it waits for its own clock).
        self.next.take().filter(|p| p.tick <= tick)
    }

    /// Whether pose `p` comes while the robot computes tick `k`, whose
    /// clock named it: the world waits for that command before it sends
    /// another tick, so `p` is held (the first of the earliest tick) until
    /// [`Self::command_out`].
    pub fn hold_while_computing(&mut self, k: u64, p: &PoseMsg) -> bool {
        if p.tick <= k || self.named != Some(k) {
            return false;
        }
        if self.next.is_none_or(|n| p.tick < n.tick) {
            self.next = Some(*p);
        }
        true
    }

    /// The robot's command for its tick is out: the pose held meanwhile,
    /// to take now.
    pub fn command_out(&mut self) -> Option<PoseMsg> {
        self.next.take()
    }

    /// The robot took a pose of `tick`.
    pub fn took_pose(&mut self, tick: u64) {
        self.last_tick = Some(tick);
        self.policy_settled |= self.policy.is_some() && !self.mixed;
        if self.held.is_some_and(|h| h.tick <= tick) {
            self.replaced();
        }
        self.held = self.held.filter(|h| h.tick > tick);
        // Held for the tick the robot computed: a pose taken ends that.
        self.next = None;
        self.far_pose = None;
        self.finish_heard = false;
    }

    /// A pose that came was replaced by a newer one before it was taken.
    fn replaced(&mut self) {
        self.losses.pose_replaced = self.losses.pose_replaced.saturating_add(1);
    }

    /// Without a pose: whether a pose of tick `sent` may be taken. One far
    /// beyond the last tick the robot held (more than `max_jump` ahead: a
    /// forged one, or a world that ran on while this robot was away) waits
    /// for the next pose to confirm it, within `stale` ticks after it: a
    /// world sends one every tick, a single forged packet does not.
    pub fn confirmed(&mut self, sent: u64, max_jump: u64, stale: u64) -> bool {
        let Some(last) = self.last_tick else {
            return true;
        };
        if sent <= last.saturating_add(max_jump) {
            return true;
        }
        let follows = self
            .far_pose
            .is_some_and(|t| sent > t && sent <= t.saturating_add(stale));
        if !follows {
            self.far_pose = Some(sent);
        }
        follows
    }
}

/// Adds to `count` the ticks strictly between `before` and `tick`, unless
/// the gap is an outage ([`MAX_COUNTED_GAP`]).
fn add_gap(count: &mut u32, before: u64, tick: u64) {
    let gap = tick.saturating_sub(before);
    if (2..=MAX_COUNTED_GAP).contains(&gap) {
        *count = count.saturating_add((gap - 1) as u32);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_held_finish_ends_the_run_once_the_last_token_goes() {
        let mut w = WorldLink::default();
        assert!(!w.token(true));
        assert!(!w.token(true), "a restarted world's token first");
        w.hold_finish();
        assert!(!w.token(false), "one token left");
        assert!(!w.is_gone());
        assert!(w.token(false));
        assert!(w.is_gone());
        w.took_pose(3);
        assert!(!w.token(false), "a pose forgets the held finish");
    }

    #[test]
    fn a_far_pose_waits_for_the_next_to_confirm_it() {
        let mut w = WorldLink::default();
        assert!(w.confirmed(u64::MAX, 61, 3), "no tick held: any");
        w.took_pose(10);
        assert!(w.confirmed(71, 61, 3));
        assert!(!w.confirmed(500, 61, 3));
        assert!(!w.confirmed(504, 61, 3), "too far after it");
        assert!(w.confirmed(505, 61, 3), "within three ticks of 504");
    }

    #[test]
    fn a_pose_that_skips_ahead_of_the_clock_is_held_until_a_clock_names_it() {
        let mut w = WorldLink::default();
        w.took_clock(10);
        let p = |t| PoseMsg::new(t, 0.0, [0.0; 3], 0);
        assert!(!w.hold_if_ahead(&p(11)), "the clock's next tick: never");
        assert!(w.hold_if_ahead(&p(12)), "a chain of next ticks stops");
        assert!(w.hold_if_ahead(&p(65)));
        assert!(!w.hold_if_ahead(&p(10)), "of a clock taken");
        assert_eq!(w.took_clock(11), None);
        assert_eq!(w.took_clock(65).map(|p| p.tick), Some(65));
        assert!(w.hold_if_ahead(&p(70)));
        w.forget_clock();
        assert_eq!(w.took_clock(80), None, "the world lost: nothing held");
    }

    #[test]
    fn a_pose_while_the_world_waits_for_the_command_is_held_until_it_is_out() {
        let mut w = WorldLink::default();
        let p = |t, x| PoseMsg::new(t, 0.0, [x, 0.0, 0.0], 0);
        assert!(!w.hold_while_computing(4, &p(5, 0.0)), "not named: taken");
        assert_eq!(w.named(4), None);
        assert!(!w.hold_while_computing(4, &p(4, 0.0)), "its own tick");
        assert!(w.hold_while_computing(4, &p(6, 1.0)));
        assert!(
            w.hold_while_computing(4, &p(5, 2.0)),
            "an earlier tick wins"
        );
        assert!(w.hold_while_computing(4, &p(5, 3.0)), "the first of a tick");
        assert_eq!(w.command_out(), Some(p(5, 2.0)));
        assert_eq!(w.command_out(), None);
        // A clock that names the robot later: the world moved on.
        assert!(w.hold_while_computing(4, &p(5, 2.0)));
        assert_eq!(w.named(4), None, "a repeat of the tick's clock");
        assert_eq!(w.named(5), Some(p(5, 2.0)));
        assert!(!w.hold_while_computing(4, &p(6, 0.0)), "named at 5, not 4");
        // A pose two ahead, held, goes when the next clock names the robot.
        assert!(w.hold_while_computing(5, &p(7, 0.0)));
        assert_eq!(w.named(6), None);
        assert_eq!(w.command_out(), None);
        w.forget_clock();
        assert!(!w.hold_while_computing(5, &p(6, 0.0)));
    }

    #[test]
    fn silence_counts_from_the_last_word() {
        let mut w = WorldLink::default();
        w.heard(Time::from_secs_f64(2.0));
        assert_eq!(w.last_heard(), Time::from_secs_f64(2.0));
        assert_eq!(
            w.silent_for(Time::from_secs_f64(2.5)),
            Duration::from_millis(500)
        );
        assert_eq!(w.silent_for(Time::from_secs_f64(1.0)), Duration::ZERO);
    }
}
