//! The robot's timers: the tick's stage and the hello it repeats until the
//! world answers. (The watchdog on the world is a deadline the robot works
//! out from when it last heard the world; see `Robot::watchdog`.)

use crate::time::Time;

/// What a robot has asked to be woken for.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct Timers {
    /// The stage of the tick under way: a deadline, a look again.
    stage: Option<Time>,
    /// The next hello, until the world answers.
    hello: Option<Time>,
}

impl Timers {
    /// Sets the stage's timer (`None`: none).
    pub fn set_stage(&mut self, at: Option<Time>) {
        self.stage = at;
    }

    /// The stage's timer.
    pub fn stage(&self) -> Option<Time> {
        self.stage
    }

    /// Whether the stage's timer is due at `now`; a due timer is spent.
    pub fn take_stage(&mut self, now: Time) -> bool {
        let due = self.stage.is_some_and(|t| t <= now);
        if due {
            self.stage = None;
        }
        due
    }

    /// Sets the hello's timer (`None`: none).
    pub fn set_hello(&mut self, at: Option<Time>) {
        self.hello = at;
    }

    /// Whether a hello may be said at `now`: none is pending, or it is due.
    pub fn may_hello(&self, now: Time) -> bool {
        self.hello.is_none_or(|t| t <= now)
    }

    /// Whether the hello is due at `now`.
    pub fn hello_due(&self, now: Time) -> bool {
        self.hello.is_some_and(|t| t <= now)
    }

    /// The earliest of the stage's timer, the hello's (while `greeting`)
    /// and `watchdog`.
    pub fn next(&self, greeting: bool, watchdog: Option<Time>) -> Option<Time> {
        let hello = self.hello.filter(|_| greeting);
        [self.stage, hello, watchdog].into_iter().flatten().min()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_earliest_timer_wakes_and_a_due_stage_is_spent() {
        let at = |ms: u64| Time::ZERO + std::time::Duration::from_millis(ms);
        let mut t = Timers::default();
        assert_eq!(t.next(true, None), None);
        t.set_stage(Some(at(30)));
        t.set_hello(Some(at(20)));
        assert_eq!(t.next(true, Some(at(50))), Some(at(20)));
        assert_eq!(t.next(false, Some(at(10))), Some(at(10)));
        assert_eq!(
            t.next(false, None),
            Some(at(30)),
            "no hello once a pose came"
        );
        assert!(!t.take_stage(at(29)));
        assert!(t.take_stage(at(30)));
        assert_eq!(t.stage(), None);
        assert!(t.hello_due(at(20)) && !t.hello_due(at(19)));
    }
}
