//! Zenoh for the coverage swarm: the flags every Zenoh program takes
//! ([`ZenohArgs`]: `--config`, `--mode`, `--connect`, `--listen`,
//! `--no-multicast-scouting`), turned into a [`zenoh::Config`], and
//! [`Traffic`], which encodes and decodes the wire messages while counting
//! bytes and rejected payloads.

mod args;
mod traffic;

pub use args::ZenohArgs;
pub use traffic::{subscribe, Traffic};
pub use zenoh;

/// The error [`block_on`] returns when the process was asked to stop with
/// SIGTERM (what `docker stop` and compose send).
pub const TERMINATED: &str = "stopped by SIGTERM";
/// How long a process may take to close its session after SIGTERM before
/// it exits anyway.
const TERMINATE_GRACE: std::time::Duration = std::time::Duration::from_secs(2);
/// The exit status for [`TERMINATED`] (128 + 15, as a shell reports it).
pub const TERMINATED_STATUS: i32 = 143;

/// Runs `fut` to completion on the runtime a Zenoh process needs: a
/// multi-thread tokio runtime (the synchronous Zenoh API panics on a
/// current-thread one) with one worker, with Zenoh's log on standard error
/// (level from `RUST_LOG`, errors only by default). SIGTERM ends it early with
/// [`TERMINATED`]: a process that is PID 1 in a container has no default
/// action for SIGTERM, so without this `docker stop` would wait for its
/// timeout and kill it.
///
/// # Errors
/// The future's own error, [`TERMINATED`], or a message if the runtime
/// cannot start.
pub fn block_on<F>(fut: F) -> Result<(), String>
where
    F: std::future::Future<Output = Result<(), String>>,
{
    // Zenoh's own diagnostics, as in Zenoh's examples: RUST_LOG=debug etc.
    zenoh::init_log_from_env_or("error");
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()
        .map_err(|e| format!("cannot start the runtime: {e}"))?
        .block_on(async {
            let mut term =
                tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
                    .map_err(|e| format!("cannot watch for SIGTERM: {e}"))?;
            tokio::select! {
                r = fut => r,
                _ = term.recv() => {
                    // Closing the session normally takes milliseconds; never
                    // let a stuck close keep a stopped container alive.
                    std::thread::spawn(|| {
                        std::thread::sleep(TERMINATE_GRACE);
                        std::process::exit(TERMINATED_STATUS);
                    });
                    Err(TERMINATED.to_owned())
                }
            }
        })
}

/// The exit status of a process whose run ended with `result`, after
/// saying why on standard error as `who: ...`: 0 when it finished,
/// [`TERMINATED_STATUS`] after SIGTERM, 2 when `bad_input` says the error
/// was the user's input, 1 otherwise.
pub fn exit_status(who: &str, result: Result<(), String>, bad_input: impl Fn(&str) -> bool) -> i32 {
    match result {
        Ok(()) => 0,
        Err(msg) if msg == TERMINATED => {
            eprintln!("{who}: {msg}");
            TERMINATED_STATUS
        }
        Err(msg) => {
            eprintln!("{who}: error: {msg}");
            if bad_input(&msg) {
                2
            } else {
                1
            }
        }
    }
}
