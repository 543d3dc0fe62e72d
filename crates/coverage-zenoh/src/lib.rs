//! Zenoh for the coverage swarm: the flags every Zenoh program takes
//! ([`ZenohArgs`]: `--config`, `--mode`, `--connect`, `--listen`,
//! `--no-multicast-scouting`), turned into a [`zenoh::Config`], and
//! [`Traffic`], which encodes and decodes the wire messages while counting
//! bytes and rejected payloads.

mod args;
mod close;
pub mod flags;
mod link;
mod scenario_file;
mod traffic;

pub use args::ZenohArgs;
pub use close::{close_session, CLOSE_WAIT};
pub use link::{Event, Link, EVENT_QUEUE, QUERY_CONGESTION, SWARM_PRIORITY};
pub use scenario_file::{parse_scenario, read_scenario, MAX_SCENARIO_BYTES};
pub use traffic::{subscribe, Traffic};
pub use zenoh;

/// How long a process may take to close its session after SIGTERM before
/// it exits anyway.
const TERMINATE_GRACE: std::time::Duration = std::time::Duration::from_secs(2);
/// The exit status after SIGTERM (128 + 15, as a shell reports it).
pub const TERMINATED_STATUS: i32 = 143;

/// The environment variable through which Zenoh lays out its own threads
/// (`ZENOH_RUNTIME`).
pub use zenoh_runtime::ZENOH_RUNTIME_ENV;
/// The layout [`default_zenoh_threads`] gives Zenoh when
/// [`ZENOH_RUNTIME_ENV`] is unset: all five of its runtimes (receive,
/// transmit, accept, network, application) on one thread, instead of six
/// threads by default. [`block_on`] runs the process's own loop there too.
///
/// A process here sends and receives a few small messages per tick, and a
/// swarm runs many processes on few cores, so what costs is waking threads,
/// not the work they do. On one thread, a message received reaches the loop,
/// and a message sent reaches the socket, without waking another thread.
/// BENCHMARKS.md measures it: a lockstep swarm of 6 robots runs about one
/// and a half times as many ticks per second as with Zenoh's default
/// layout and the loop on a thread of its own.
pub const ZENOH_THREADS: &str =
    "(rx: (handover: app), tx: (handover: app), acc: (handover: app), net: (handover: app), app: (worker_threads: 1))";

/// Gives Zenoh the thread layout [`ZENOH_THREADS`], unless the environment
/// already names one in [`ZENOH_RUNTIME_ENV`]. Zenoh reads the variable when
/// it first starts a runtime.
///
/// Call it first thing in `main`, before any other thread starts: it sets an
/// environment variable, which is not safe while another thread may read
/// the environment.
pub fn default_zenoh_threads() {
    if std::env::var_os(ZENOH_RUNTIME_ENV).is_none() {
        std::env::set_var(ZENOH_RUNTIME_ENV, ZENOH_THREADS);
    }
}

/// Zenoh's application runtime, started now, or why it cannot start (a
/// [`ZENOH_RUNTIME_ENV`] that Zenoh cannot read). Zenoh reports that by
/// panicking; the panic is caught here, and its message kept out of the
/// process's standard error.
fn zenoh_runtime() -> Result<&'static tokio::runtime::Handle, ProcessError> {
    let quiet = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let started = std::panic::catch_unwind(|| {
        let handle: &'static tokio::runtime::Handle = &zenoh_runtime::ZRuntime::Application;
        handle
    });
    std::panic::set_hook(quiet);
    started.map_err(|_| {
        let layout = std::env::var(ZENOH_RUNTIME_ENV).unwrap_or_default();
        ProcessError::BadInput(format!(
            "cannot start Zenoh's threads: {ZENOH_RUNTIME_ENV}={layout:?} is not a layout Zenoh reads"
        ))
    })
}

/// Runs `fut` to completion on Zenoh's application runtime, a multi-thread
/// tokio runtime (the synchronous Zenoh API panics on a current-thread one)
/// which, with [`ZENOH_THREADS`], is the one thread that also does all of
/// Zenoh's work. Zenoh's log goes to standard error (level from `RUST_LOG`,
/// errors only by default). SIGTERM ends it early with
/// [`ProcessError::Terminated`]: a process that is PID 1 in a container has
/// no default action for SIGTERM, so without this `docker stop` would wait
/// for its timeout and kill it.
///
/// # Errors
/// The future's own error, [`ProcessError::Terminated`], or why the runtime
/// cannot start.
pub fn block_on<F>(fut: F) -> Result<(), ProcessError>
where
    F: std::future::Future<Output = Result<(), ProcessError>> + Send + 'static,
{
    // Zenoh's own diagnostics, as in Zenoh's examples: RUST_LOG=debug etc.
    zenoh::init_log_from_env_or("error");
    zenoh_runtime()?.block_on(async {
        let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
            .map_err(|e| ProcessError::Failed(format!("cannot watch for SIGTERM: {e}")))?;
        let task = tokio::spawn(fut);
        let launcher = launcher_pid();
        tokio::select! {
            r = task => r.map_err(|e| ProcessError::Failed(format!("the main task failed: {e}")))?,
            pid = launcher_gone(launcher), if launcher.is_some() => {
                // Nobody waits for this process's outputs any more.
                std::thread::spawn(|| {
                    std::thread::sleep(LAUNCHER_GRACE);
                    std::process::exit(TERMINATED_STATUS);
                });
                Err(ProcessError::LauncherGone(pid))
            }
            _ = term.recv() => {
                // Closing the session normally takes milliseconds; never
                // let a stuck close keep a stopped container alive.
                std::thread::spawn(|| {
                    std::thread::sleep(TERMINATE_GRACE);
                    std::process::exit(TERMINATED_STATUS);
                });
                Err(ProcessError::Terminated)
            }
        }
    })
}

/// The environment variable a launcher (`swarm run`) sets to its own pid
/// for the processes it starts: each one ends when its parent is no longer
/// that process, however the launcher died (even by SIGKILL), so a run
/// leaves no orphan behind.
pub const LAUNCHER_PID_ENV: &str = "COVERAGE_LAUNCHER_PID";

/// How long an orphan may take to close its session before it exits.
const LAUNCHER_GRACE: std::time::Duration = std::time::Duration::from_millis(500);

/// How often a launched process looks at its parent.
const LAUNCHER_POLL: std::time::Duration = std::time::Duration::from_millis(100);

/// The launcher's pid from [`LAUNCHER_PID_ENV`], if set (and a number).
fn launcher_pid() -> Option<u32> {
    std::env::var(LAUNCHER_PID_ENV).ok()?.trim().parse().ok()
}

/// Resolves once this process's parent is no longer `launcher` (an orphan
/// is adopted by init or a subreaper); never without a launcher.
async fn launcher_gone(launcher: Option<u32>) -> u32 {
    let Some(pid) = launcher else {
        return std::future::pending().await;
    };
    loop {
        if std::os::unix::process::parent_id() != pid {
            return pid;
        }
        tokio::time::sleep(LAUNCHER_POLL).await;
    }
}

/// Why a process of the swarm stopped before its run was over.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ProcessError {
    /// SIGTERM (what `docker stop` and compose send).
    #[error("stopped by SIGTERM")]
    Terminated,
    /// The launcher that started it (pid) is gone ([`LAUNCHER_PID_ENV`]).
    #[error("stopped: the launcher (pid {0}) is gone")]
    LauncherGone(u32),
    /// The user's input: a flag, a file, an id already taken, an address
    /// that cannot be bound.
    #[error("{0}")]
    BadInput(String),
    /// Anything else.
    #[error("{0}")]
    Failed(String),
}

impl ProcessError {
    /// The process's exit status for this error: [`TERMINATED_STATUS`]
    /// after SIGTERM, 2 for bad input, 1 otherwise.
    pub fn exit_code(&self) -> i32 {
        match self {
            ProcessError::Terminated | ProcessError::LauncherGone(_) => TERMINATED_STATUS,
            ProcessError::BadInput(_) => 2,
            ProcessError::Failed(_) => 1,
        }
    }
}

/// A Zenoh error while running, as a failure.
pub fn failed(e: impl std::fmt::Display) -> ProcessError {
    ProcessError::Failed(e.to_string())
}

/// The exit status of a process whose run ended with `result`, after
/// saying why on standard error as `who: ...`.
pub fn exit_status(who: &str, result: Result<(), ProcessError>) -> i32 {
    match result {
        Ok(()) => 0,
        Err(e @ (ProcessError::Terminated | ProcessError::LauncherGone(_))) => {
            eprintln!("{who}: {e}");
            e.exit_code()
        }
        Err(e) => {
            eprintln!("{who}: error: {e}");
            e.exit_code()
        }
    }
}
