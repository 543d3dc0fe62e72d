//! Closing a session at the end of a run, in bounded time.
//!
//! Zenoh 1.10 can deadlock while a router closes a session that still has
//! many transports: each closing link calls Zenoh's own admin-space
//! callback, which waits for the transport table that the closing session
//! holds, on a thread of a blocking pool the 200 links exhaust. A sim-world
//! of 200 robots hung so after writing its files, in 2 of about 35 runs
//! (docs/bench-log.md, "A world that hung at exit"). Dropping the last handle of a session
//! closes it the same way, synchronously, and hangs there for good (the
//! blocked thread is the one that drives Zenoh's timers); so a process
//! closes its session here instead, and goes on without it should the
//! close not end in time.

use std::time::Duration;

use zenoh::Session;

/// How long a process waits for Zenoh to close its session at the end: it
/// takes milliseconds; the robots have been told the run is over, and the
/// run's files are written before.
pub const CLOSE_WAIT: Duration = Duration::from_secs(3);

/// Closes `session`, which should be the process's last handle on it (drop
/// the [`crate::Link`] and subscribers first), waiting at most `within`.
///
/// # Errors
/// Zenoh's error, or that the close did not end within `within`. Then the
/// session is left as it is (not dropped: its drop would close it again and
/// could wait for good); the process is about to exit, which closes its
/// sockets.
pub async fn close_session(session: Session, within: Duration) -> Result<(), String> {
    let closed = bounded(session.close(), within).await;
    if closed.is_err() {
        std::mem::forget(session);
    }
    closed
}

/// Awaits `close` for at most `within`.
async fn bounded<E: std::fmt::Display>(
    close: impl std::future::IntoFuture<Output = Result<(), E>>,
    within: Duration,
) -> Result<(), String> {
    match tokio::time::timeout(within, close.into_future()).await {
        Ok(Ok(())) => Ok(()),
        Ok(Err(e)) => Err(format!("Zenoh could not close the session: {e}")),
        Err(_) => Err(format!(
            "Zenoh did not close the session within {} s; exiting without it",
            within.as_secs_f64()
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lone_peer() -> zenoh::Config {
        let mut c = zenoh::Config::default();
        for (k, v) in [
            ("mode", r#""peer""#),
            ("listen/endpoints", "[]"),
            ("scouting/multicast/enabled", "false"),
        ] {
            c.insert_json5(k, v).expect("a valid config value");
        }
        c
    }

    #[test]
    fn a_session_closes_within_the_wait() {
        let r = crate::block_on(async {
            let s = zenoh::open(lone_peer()).await.map_err(crate::failed)?;
            close_session(s, CLOSE_WAIT).await.map_err(crate::failed)
        });
        assert_eq!(r, Ok(()));
    }

    #[test]
    fn a_close_that_never_ends_is_left_after_the_wait() {
        let r = crate::block_on(async {
            let started = std::time::Instant::now();
            let never = std::future::pending::<Result<(), String>>();
            let e = bounded(never, Duration::from_millis(50)).await.unwrap_err();
            assert!(e.contains("within 0.05 s; exiting without it"), "{e}");
            assert!(started.elapsed() < CLOSE_WAIT, "{:?}", started.elapsed());
            Ok(())
        });
        assert_eq!(r, Ok(()));
    }

    #[test]
    fn a_close_that_fails_says_why() {
        let r = crate::block_on(async {
            let failing = async { Err::<(), _>("the transport is gone") };
            let e = bounded(failing, CLOSE_WAIT).await.unwrap_err();
            assert_eq!(
                e,
                "Zenoh could not close the session: the transport is gone"
            );
            Ok(())
        });
        assert_eq!(r, Ok(()));
    }
}
