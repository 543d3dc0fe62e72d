//! Time as the cores see it: an argument, never read from a clock.

use std::ops::Add;
use std::time::Duration;

/// A point in time: the time elapsed since an origin the driver chose (the
/// process's start, or 0 of a simulation). Monotonic, and only ever passed
/// in; a core never reads a clock.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Time(Duration);

impl Time {
    /// The origin.
    pub const ZERO: Time = Time(Duration::ZERO);
    /// Later than any time a run reaches: "never".
    pub const NEVER: Time = Time(Duration::MAX);

    /// `d` after the origin.
    pub const fn from_duration(d: Duration) -> Self {
        Time(d)
    }

    /// `secs` seconds after the origin (negative and NaN give the origin,
    /// too large gives [`Time::NEVER`]).
    pub fn from_secs_f64(secs: f64) -> Self {
        Time(
            Duration::try_from_secs_f64(secs.max(0.0)).unwrap_or(if secs.is_nan() {
                Duration::ZERO
            } else {
                Duration::MAX
            }),
        )
    }

    /// The time since the origin.
    pub const fn since_origin(self) -> Duration {
        self.0
    }

    /// Seconds since the origin.
    pub fn as_secs_f64(self) -> f64 {
        self.0.as_secs_f64()
    }

    /// How long after `earlier` this is (zero if it is not later).
    pub fn since(self, earlier: Time) -> Duration {
        self.0.saturating_sub(earlier.0)
    }
}

impl Add<Duration> for Time {
    type Output = Time;
    /// Saturates at [`Time::NEVER`].
    fn add(self, d: Duration) -> Time {
        Time(self.0.saturating_add(d))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_saturates_instead_of_overflowing() {
        assert_eq!(Time::NEVER + Duration::from_secs(1), Time::NEVER);
        assert_eq!(Time::ZERO.since(Time::from_secs_f64(1.0)), Duration::ZERO);
        assert_eq!(Time::from_secs_f64(-3.0), Time::ZERO);
        assert_eq!(Time::from_secs_f64(f64::NAN), Time::ZERO);
        assert_eq!(Time::from_secs_f64(1e300), Time::NEVER);
        let t = Time::from_secs_f64(2.5);
        assert_eq!((t + Duration::from_millis(500)).as_secs_f64(), 3.0);
    }
}
