//! Zenoh for the coverage swarm: the flags every Zenoh program takes
//! ([`ZenohArgs`]: `--config`, `--mode`, `--connect`, `--listen`,
//! `--no-multicast-scouting`), turned into a [`zenoh::Config`], and
//! [`Traffic`], which encodes and decodes the wire messages while counting
//! bytes and rejected payloads.

mod args;
mod traffic;

pub use args::ZenohArgs;
pub use traffic::Traffic;
pub use zenoh;

/// Runs `fut` to completion on the runtime a Zenoh process needs: a
/// multi-thread tokio runtime (the synchronous Zenoh API panics on a
/// current-thread one) with one worker.
///
/// # Errors
/// The future's own error, or a message if the runtime cannot start.
pub fn block_on<F>(fut: F) -> Result<(), String>
where
    F: std::future::Future<Output = Result<(), String>>,
{
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()
        .map_err(|e| format!("cannot start the runtime: {e}"))?
        .block_on(fut)
}
