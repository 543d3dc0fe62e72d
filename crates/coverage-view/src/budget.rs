//! How many edits a page may send: a token bucket, so an operator's quick
//! clicks pass and a flood is held to one edit per [`EDIT_INTERVAL`].
//! Time is an argument: no clock inside.

use std::time::{Duration, Instant};

/// Edits a page may send at once, after a pause.
pub const EDIT_BURST: u32 = 5;
/// A page earns one more edit (up to [`EDIT_BURST`]) every this long: the
/// rate a flood is held to.
pub const EDIT_INTERVAL: Duration = Duration::from_millis(500);

/// Edits handed out and not yet taken by the world's side: the bound of the
/// channel [`crate::edit_channel`] makes. Every page's budget together is
/// far below it in normal use (the world side forwards an edit in
/// microseconds); it holds memory bounded if that side stalls.
pub const EDIT_QUEUE: usize = 64;

/// One page's edit budget.
#[derive(Debug, Clone)]
pub(crate) struct EditBudget {
    /// Edits in hand, in units of one edit (fractions accrue).
    tokens: f64,
    /// When `tokens` was last brought up to date.
    at: Instant,
}

impl EditBudget {
    /// A full budget at `now`.
    pub(crate) fn new(now: Instant) -> Self {
        Self {
            tokens: f64::from(EDIT_BURST),
            at: now,
        }
    }

    /// Whether an edit at `now` is within the budget; if so it is spent.
    pub(crate) fn take(&mut self, now: Instant) -> bool {
        let earned =
            now.saturating_duration_since(self.at).as_secs_f64() / EDIT_INTERVAL.as_secs_f64();
        self.tokens = (self.tokens + earned).min(f64::from(EDIT_BURST));
        self.at = self.at.max(now);
        if self.tokens >= 1.0 {
            self.tokens -= 1.0;
            true
        } else {
            false
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_burst_passes_then_one_edit_per_interval() {
        let t0 = Instant::now();
        let mut b = EditBudget::new(t0);
        for _ in 0..EDIT_BURST {
            assert!(b.take(t0));
        }
        assert!(!b.take(t0));
        assert!(!b.take(t0 + EDIT_INTERVAL / 2));
        assert!(b.take(t0 + EDIT_INTERVAL));
        assert!(!b.take(t0 + EDIT_INTERVAL));
        // A flood every 10 ms for 10 s gets one edit per interval.
        let mut taken = 0;
        for k in 1..=1000u32 {
            if b.take(t0 + EDIT_INTERVAL + Duration::from_millis(10) * k) {
                taken += 1;
            }
        }
        assert_eq!(taken, 20);
        // A long pause refills the burst, no more.
        let later = t0 + Duration::from_secs(3600);
        let n = (0..20).filter(|_| b.take(later)).count();
        assert_eq!(n, EDIT_BURST as usize);
    }

    #[test]
    fn a_clock_that_steps_back_earns_nothing() {
        let t0 = Instant::now() + Duration::from_secs(10);
        let mut b = EditBudget::new(t0);
        for _ in 0..EDIT_BURST {
            assert!(b.take(t0));
        }
        assert!(!b.take(t0 - Duration::from_secs(5)));
        assert!(!b.take(t0));
    }
}
