//! The ranges of the processes' numeric flags, as clap value parsers: a
//! value outside its range is refused at parse time with one line naming
//! the flag, the value and the range (exit status 2), never carried on to
//! a `Duration` that would overflow or a rate that would divide by zero.

/// The longest duration any flag takes: a day.
pub const MAX_SECONDS: f64 = 86_400.0;
/// The shortest positive timeout: a millisecond.
pub const MIN_TIMEOUT: f64 = 1e-3;
/// `--pace` and `--speed`: at most this many times real time, and at least
/// its inverse.
pub const MAX_RATE: f64 = 1e3;
/// `--hold-ticks`: at most this many ticks.
pub const MAX_HOLD_TICKS: u64 = 10_000;

/// A number (NaN and the infinities parse, and then fail every range).
fn number(s: &str) -> Result<f64, String> {
    s.trim()
        .parse()
        .map_err(|_| format!("expected a number, got {s:?}"))
}

fn within(v: f64, lo: f64, hi: f64, what: &str) -> Result<f64, String> {
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(format!("expected {what} from {lo} to {hi}, got {v}"))
    }
}

/// A timeout in seconds: from [`MIN_TIMEOUT`] to [`MAX_SECONDS`].
pub fn timeout_secs(s: &str) -> Result<f64, String> {
    within(number(s)?, MIN_TIMEOUT, MAX_SECONDS, "seconds")
}

/// A wait in seconds that may be zero: from 0 to [`MAX_SECONDS`].
pub fn wait_secs(s: &str) -> Result<f64, String> {
    within(number(s)?, 0.0, MAX_SECONDS, "seconds")
}

/// `--first-tick-wait`: from 0 (no wait) to [`MAX_FIRST_TICK_WAIT`]
/// seconds.
pub fn first_tick_wait(s: &str) -> Result<f64, String> {
    within(number(s)?, 0.0, MAX_FIRST_TICK_WAIT, "seconds")
}

/// The longest wait of a start tick: under a robot's silence timeout
/// (1 s), after which a robot waiting for the next tick would give the
/// world up for lost.
pub const MAX_FIRST_TICK_WAIT: f64 = 0.9;

/// `--start-ticks`: from 0 to [`MAX_START_TICKS`] ticks.
pub fn start_ticks(s: &str) -> Result<u64, String> {
    ticks_up_to(s, MAX_START_TICKS)
}

/// The most start ticks: a thousand (a start is a few ticks; each may
/// wait up to [`MAX_FIRST_TICK_WAIT`]).
pub const MAX_START_TICKS: u64 = 1000;

/// A multiple of real time: 0 (as fast as possible) or from 1/[`MAX_RATE`]
/// to [`MAX_RATE`].
pub fn pace(s: &str) -> Result<f64, String> {
    let v = number(s)?;
    if v == 0.0 {
        return Ok(0.0);
    }
    within(v, 1.0 / MAX_RATE, MAX_RATE, "0 or a multiple of real time")
}

/// A playback speed: from 1/[`MAX_RATE`] to [`MAX_RATE`] times real time.
pub fn speed(s: &str) -> Result<f64, String> {
    within(
        number(s)?,
        1.0 / MAX_RATE,
        MAX_RATE,
        "a multiple of real time",
    )
}

/// A fraction strictly between 0 and 1.
pub fn open_fraction(s: &str) -> Result<f64, String> {
    let v = number(s)?;
    if v > 0.0 && v < 1.0 {
        Ok(v)
    } else {
        Err(format!(
            "expected a fraction between 0 and 1 (exclusive), got {v}"
        ))
    }
}

/// `--position-every`: a whole number of ticks from 1 to
/// [`coverage_core::robot::MAX_POSITION_EVERY`].
pub fn position_every(s: &str) -> Result<u64, String> {
    ticks_in(s, 1, coverage_core::robot::MAX_POSITION_EVERY)
}

/// A count of ticks from 0 to [`MAX_HOLD_TICKS`].
pub fn hold_ticks(s: &str) -> Result<u64, String> {
    ticks_up_to(s, MAX_HOLD_TICKS)
}

/// A whole number of ticks from 0 to `max`.
fn ticks_up_to(s: &str, max: u64) -> Result<u64, String> {
    ticks_in(s, 0, max)
}

/// A whole number of ticks from `lo` to `hi`.
fn ticks_in(s: &str, lo: u64, hi: u64) -> Result<u64, String> {
    let v: u64 = s
        .trim()
        .parse()
        .map_err(|_| format!("expected a whole number of ticks, got {s:?}"))?;
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(format!("expected {lo} to {hi} ticks, got {v}"))
    }
}

/// A robot count from 0 to [`coverage_scenario::MAX_ROBOTS`].
pub fn robot_count(s: &str) -> Result<usize, String> {
    let max = coverage_scenario::MAX_ROBOTS;
    let v: usize = s
        .trim()
        .parse()
        .map_err(|_| format!("expected a whole number of robots, got {s:?}"))?;
    if v <= max {
        Ok(v)
    } else {
        Err(format!("expected 0 to {max} robots, got {v}"))
    }
}

/// A `HOST:PORT` to serve on: a port from 0 (any free one) to 65535.
pub fn host_port(s: &str) -> Result<String, String> {
    let (host, port) = s
        .rsplit_once(':')
        .ok_or_else(|| format!("expected HOST:PORT, got {s:?}"))?;
    if host.is_empty() {
        return Err(format!("expected HOST:PORT, got {s:?} (no host)"));
    }
    port.parse::<u16>()
        .map_err(|_| format!("expected a port from 0 to 65535, got {port:?}"))?;
    Ok(s.to_owned())
}

/// The longest `--prefix`, in bytes (a key carries it on every message).
pub const MAX_PREFIX_BYTES: usize = 200;

/// `--prefix`: one or more key chunks separated by `/` (`coverage`,
/// `lab/run-3`), none empty, none holding a wildcard or a character Zenoh
/// reserves (`*`, `$`, `?`, `#`): a prefix that matched other runs' keys
/// (`**`) would let one world hear every swarm on its router.
pub fn key_prefix(s: &str) -> Result<String, String> {
    let expected = "expected one or more key chunks separated by `/`, like `coverage` or \
                    `lab/run-3`, none empty and without `*`, `$`, `?` or `#`";
    if s.is_empty() {
        return Err(format!("{expected}; got an empty prefix"));
    }
    if s.len() > MAX_PREFIX_BYTES {
        return Err(format!(
            "expected at most {MAX_PREFIX_BYTES} bytes, got {}",
            s.len()
        ));
    }
    if s.split('/').any(str::is_empty) {
        return Err(format!("{expected}; {s:?} has an empty chunk"));
    }
    if let Some(c) = s
        .chars()
        .find(|c| matches!(c, '*' | '$' | '?' | '#') || c.is_control())
    {
        return Err(format!("{expected}; {s:?} holds {c:?}"));
    }
    Ok(s.to_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_prefix_is_key_chunks_without_wildcards() {
        for good in ["coverage", "lab/run-3", "coverage/test-12-7447", "a.b_c"] {
            assert_eq!(key_prefix(good), Ok(good.to_owned()));
        }
        for bad in [
            "", "**", "a/*", "a//b", "/a", "a/", "a$b", "a?b", "a#b", "a\nb",
        ] {
            let e = key_prefix(bad).unwrap_err();
            assert!(e.contains("key chunks"), "{bad}: {e}");
        }
        assert!(key_prefix(&"x".repeat(201))
            .unwrap_err()
            .contains("200 bytes"));
    }

    #[test]
    fn every_absurd_value_is_refused_with_its_range() {
        for bad in ["NaN", "inf", "-inf", "1e300", "-1", "x", ""] {
            for parse in [
                timeout_secs,
                wait_secs,
                pace,
                speed,
                open_fraction,
                first_tick_wait,
            ] {
                assert!(parse(bad).is_err(), "{bad}");
            }
        }
        // Too small to be a timeout, a pace or a speed (a tiny fraction or
        // wait is only short).
        for parse in [timeout_secs, pace, speed] {
            assert!(parse("1e-300").is_err());
        }
        assert!(open_fraction("1").is_err());
        assert!(open_fraction("0").is_err());
        assert!(hold_ticks("10001").is_err());
        assert!(hold_ticks("-1").is_err());
        assert!(robot_count("100000").is_err());
        assert!(first_tick_wait("1").is_err());
        assert!(start_ticks("1001").is_err());
        assert!(start_ticks("-1").is_err());
        assert!(start_ticks("x").is_err());
        let e = timeout_secs("1e300").unwrap_err();
        assert!(e.contains("0.001") && e.contains("86400"), "{e}");
    }

    #[test]
    fn sensible_values_pass() {
        assert_eq!(timeout_secs("2"), Ok(2.0));
        assert_eq!(wait_secs("0"), Ok(0.0));
        assert_eq!(pace("0"), Ok(0.0));
        assert_eq!(pace("1"), Ok(1.0));
        assert_eq!(speed("0.5"), Ok(0.5));
        assert_eq!(open_fraction("0.35"), Ok(0.35));
        assert_eq!(hold_ticks("3"), Ok(3));
        assert_eq!(first_tick_wait("0"), Ok(0.0));
        assert_eq!(first_tick_wait("0.5"), Ok(0.5));
        assert_eq!(start_ticks("0"), Ok(0));
        assert_eq!(start_ticks("3"), Ok(3));
        assert_eq!(robot_count("6"), Ok(6));
        let most = coverage_core::robot::MAX_POSITION_EVERY;
        assert!(position_every("0").is_err());
        assert!(position_every(&(most + 1).to_string()).is_err());
        assert!((1..=most).all(|k| position_every(&k.to_string()) == Ok(k)));
        assert!(host_port("127.0.0.1:0").is_ok());
        assert!(host_port("[::1]:8080").is_ok());
        assert!(host_port("127.0.0.1:99999").is_err());
        assert!(host_port("127.0.0.1").is_err());
        assert!(host_port(":80").is_err());
    }
}
