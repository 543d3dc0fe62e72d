//! The robot's link to the world: when it last heard it, the world's
//! liveliness tokens, a `Finished` clock held back, and the last tick it
//! held (against which a far pose waits for confirmation).

use std::time::Duration;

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

    /// The robot took a pose of `tick`.
    pub fn took_pose(&mut self, tick: u64) {
        self.last_tick = Some(tick);
        self.far_pose = None;
        self.finish_heard = false;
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
