//! Zenoh for the coverage swarm, and the only crate that links it:
//! [`zenoh_config`] turns the usual flags ([`coverage_cli::ZenohArgs`])
//! into a session's configuration, [`Link`] carries out a core's network
//! actions on a session and turns what arrives into the core's inputs,
//! [`Traffic`] encodes and decodes the wire messages while counting bytes
//! and rejected payloads, and [`block_on`] runs a process's loop on Zenoh's
//! own runtime.

mod close;
mod config;
mod link;
mod senders;
mod traffic;

pub use close::{close_session, CLOSE_WAIT};
pub use config::{has_best_effort_link, links_of, presence_config, zenoh_config};
pub use coverage_cli::{failed, ProcessError};
pub use link::{Link, EVENT_QUEUE, QUERY_CONGESTION, SWARM_PRIORITY};
pub use traffic::{subscribe, Traffic};
pub use zenoh;

/// How long a process may take to close its session after SIGTERM before
/// it exits anyway.
const TERMINATE_GRACE: std::time::Duration = std::time::Duration::from_secs(2);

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
/// docs/bench-log.md, "One thread per process", measures it: a lockstep
/// swarm of 6 robots runs about one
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
        let launcher = coverage_cli::launcher_pid();
        let gone = async move {
            match launcher {
                Some(pid) => coverage_cli::launcher_gone(pid).await,
                None => std::future::pending().await,
            }
        };
        tokio::select! {
            r = task => r.map_err(|e| ProcessError::Failed(format!("the main task failed: {e}")))?,
            pid = gone, if launcher.is_some() => {
                // Nobody waits for this process's outputs any more.
                std::thread::spawn(|| {
                    std::thread::sleep(coverage_cli::LAUNCHER_GRACE);
                    std::process::exit(coverage_cli::TERMINATED_STATUS);
                });
                Err(ProcessError::LauncherGone(pid))
            }
            _ = term.recv() => {
                // Closing the session normally takes milliseconds; never
                // let a stuck close keep a stopped container alive.
                std::thread::spawn(|| {
                    std::thread::sleep(TERMINATE_GRACE);
                    std::process::exit(coverage_cli::TERMINATED_STATUS);
                });
                Err(ProcessError::Terminated)
            }
        }
    })
}
