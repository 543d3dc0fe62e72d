//! A time limit on a test that starts processes. A wait that never ends (on
//! a child, a Zenoh session, a put) would otherwise hold the whole suite
//! until CI's own limit, with nothing printed about which test hung: when
//! the limit passes, the watchdog says which test it was, stops every child
//! of the test binary and ends the binary with a failure status.

use std::io::Write;
use std::process::Command;
use std::sync::mpsc::{self, RecvTimeoutError, Sender};
use std::time::Duration;

/// How long a test that starts processes may take, whatever it waits on.
/// The slowest such test takes about a minute on a loaded 2-core machine;
/// this is ten times that.
pub const TEST_LIMIT: Duration = Duration::from_secs(600);

/// Armed while it lives; dropping it disarms it.
pub struct Watchdog {
    _disarm: Sender<()>,
}

impl Default for Watchdog {
    fn default() -> Self {
        Self::arm(TEST_LIMIT)
    }
}

impl Watchdog {
    pub fn arm(limit: Duration) -> Self {
        let (tx, rx) = mpsc::channel::<()>();
        let test = std::thread::current()
            .name()
            .unwrap_or("a test")
            .to_string();
        std::thread::spawn(move || {
            // A send never comes: the sender's drop ends the wait early.
            if let Err(RecvTimeoutError::Timeout) = rx.recv_timeout(limit) {
                expire(&test, limit);
            }
        });
        Self { _disarm: tx }
    }
}

fn expire(test: &str, limit: Duration) -> ! {
    // Straight to the descriptor: the test harness captures `eprintln!`
    // and would print it only once the test ends, which it will not.
    let _ = writeln!(
        std::io::stderr(),
        "\nwatchdog: {test} still running after {} s; stopping its processes and failing",
        limit.as_secs()
    );
    let children = children_of(std::process::id());
    signal(&children, "-TERM");
    std::thread::sleep(Duration::from_secs(3));
    signal(&children, "-KILL");
    std::process::exit(101);
}

fn signal(pids: &[u32], sig: &str) {
    for pid in pids {
        let _ = Command::new("kill").args([sig, &pid.to_string()]).status();
    }
}

/// Processes whose parent is `parent` (from /proc).
fn children_of(parent: u32) -> Vec<u32> {
    let Ok(dir) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    dir.flatten()
        .filter_map(|e| e.file_name().to_str()?.parse::<u32>().ok())
        .filter(|pid| {
            std::fs::read_to_string(format!("/proc/{pid}/stat"))
                .ok()
                .and_then(|s| {
                    // pid (comm) state ppid ...: comm may hold spaces.
                    let rest = &s[s.rfind(')')? + 1..];
                    rest.split_whitespace().nth(1)?.parse::<u32>().ok()
                })
                == Some(parent)
        })
        .collect()
}
