//! The watch on the launcher: a process `swarm run` started ends when its
//! parent is no longer the launcher, however the launcher died (even by
//! SIGKILL), so a run leaves no orphan behind.

use std::time::Duration;

/// The environment variable a launcher (`swarm run`) sets to its own pid
/// for the processes it starts.
pub const LAUNCHER_PID_ENV: &str = "COVERAGE_LAUNCHER_PID";

/// How long an orphan may take to close its session before it exits.
pub const LAUNCHER_GRACE: Duration = Duration::from_millis(500);

/// How often a launched process looks at its parent.
const LAUNCHER_POLL: Duration = Duration::from_millis(100);

/// The launcher's pid from [`LAUNCHER_PID_ENV`], if set (and a number).
pub fn launcher_pid() -> Option<u32> {
    std::env::var(LAUNCHER_PID_ENV).ok()?.trim().parse().ok()
}

/// Resolves, with the launcher's pid, once this process's parent is no
/// longer `launcher` (an orphan is adopted by init or a subreaper). Polls
/// on the caller's runtime: no thread of its own.
pub async fn launcher_gone(launcher: u32) -> u32 {
    while std::os::unix::process::parent_id() == launcher {
        tokio::time::sleep(LAUNCHER_POLL).await;
    }
    launcher
}
