//! `swarm router`: a Zenoh router and nothing else — Zenoh's own router
//! mode in a session of this project's binary, so that a container image or
//! a host needs no second program. It routes between its clients and the
//! routers it connects to (`--connect`), with every setting a Zenoh
//! configuration file gives (`--config`: TLS, access control) — see
//! `docker-compose.yml` and `configs/zenoh/`.

use coverage_cli::ZenohArgs;
use coverage_zenoh::zenoh;

use crate::ProcessError;

/// `swarm router [--listen ENDPOINT] [--connect ENDPOINT] [--config FILE]`
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Zenoh settings (default mode: router; default listen endpoint: Zenoh's,
    /// `tcp/[::]:7447`).
    #[command(flatten)]
    pub zenoh: ZenohArgs,
}

/// Runs the router until SIGINT or SIGTERM.
///
/// # Errors
/// Bad input for a configuration Zenoh rejects; a failure if the session
/// cannot open (e.g. the port is taken).
pub fn run(args: &Args) -> Result<(), ProcessError> {
    let config =
        coverage_zenoh::zenoh_config(&args.zenoh, "router").map_err(ProcessError::input)?;
    let listen = config
        .get_json("listen/endpoints")
        .unwrap_or_else(|_| "Zenoh's default".into());
    let connect = config
        .get_json("connect/endpoints")
        .unwrap_or_else(|_| "[]".into());
    let served = coverage_zenoh::block_on(async move {
        let session = zenoh::open(config)
            .await
            .map_err(|e| coverage_zenoh::failed(format!("cannot open the router: {e}")))?;
        say_line!(
            "swarm router {} listening on {listen}, connecting to {connect}",
            session.zid()
        );
        tokio::signal::ctrl_c()
            .await
            .map_err(|e| coverage_zenoh::failed(format!("cannot wait for Ctrl-C: {e}")))?;
        coverage_zenoh::close_session(session, coverage_zenoh::CLOSE_WAIT)
            .await
            .map_err(coverage_zenoh::failed)
    });
    match served {
        Ok(()) | Err(ProcessError::Terminated) => Ok(()),
        Err(e) => Err(e),
    }
}
