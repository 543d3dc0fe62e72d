//! The live view of a coverage swarm, in the browser.
//!
//! A [`View`] serves a static page (shipped in the binary: no build step,
//! no CDN) and a WebSocket at `/ws` that streams the world's frames — the
//! density as a heat map at the frame's time, the clipped cells, each
//! robot's pose, centroid and density version, J and the cumulative effort
//! — and takes the operator's edits of the density's bumps.
//!
//! The crate knows no transport: its host feeds it frames
//! ([`View::frame`]) and the density ([`View::density`]) and forwards the
//! edits it hands out. `sim-world` feeds it from a Zenoh subscriber of the
//! world's frames, `swarm replay` from a recording.

pub mod access;
mod budget;
mod hub;
mod page;
mod server;
mod slots;

use std::sync::Arc;

use coverage_density::Density;
use coverage_wire::{EditMsg, ViewMsg};
use tokio::sync::mpsc;

pub use access::{check_token, generate_token, Access};
pub use budget::{EDIT_BURST, EDIT_INTERVAL, EDIT_QUEUE};
pub use hub::{Hub, ViewInfo, HEAT_SAMPLES, HISTORY_POINTS, TRANSITION_RANGE};
pub use server::{MAX_PAGE_MESSAGE, SEND_TIMEOUT};
pub use slots::{KEPT_HEAD_TIMEOUT, KEPT_PER_PEER, MAX_CONNECTIONS, MAX_PER_PEER, OPERATOR_SLOTS};

/// The environment variable that gives the view's operator token (as
/// `--view-token` does).
pub const TOKEN_ENV: &str = "COVERAGE_VIEW_TOKEN";

/// The channel the view hands the operator's edits out on, bounded by
/// [`EDIT_QUEUE`].
pub fn edit_channel() -> (mpsc::Sender<EditMsg>, mpsc::Receiver<EditMsg>) {
    mpsc::channel(EDIT_QUEUE)
}

/// The address users get when they ask for the view without one.
pub const DEFAULT_ADDR: &str = "127.0.0.1:8080";

/// Why the view could not start.
#[derive(Debug, thiserror::Error)]
pub enum ViewError {
    /// The address is not `HOST:PORT`.
    #[error("--view {addr}: expected HOST:PORT (e.g. {DEFAULT_ADDR}): {message}")]
    Address {
        /// What was given.
        addr: String,
        /// Why it failed.
        message: String,
    },
}

/// A running view server.
#[derive(Debug, Clone)]
pub struct View {
    hub: Arc<Hub>,
    url: String,
    /// Stops the server's thread when the last clone goes.
    _stop: Arc<server::Stop>,
}

impl View {
    /// Binds `addr` and serves it on a thread of its own (with its own
    /// single-threaded Tokio runtime), so that pages take no time from the
    /// caller's loop; the server stops when the last clone of the `View`
    /// is dropped. `edits` receives the operator's edits (`None`: a
    /// read-only replay), taken only from pages that present `access`'s
    /// token; make it with [`edit_channel`] (or any bounded channel: an
    /// edit that finds it full is refused, and the page told).
    ///
    /// # Errors
    /// [`ViewError::Address`] if `addr` cannot be bound.
    pub async fn bind(
        addr: &str,
        info: ViewInfo,
        density: Density,
        edits: Option<mpsc::Sender<EditMsg>>,
        access: Access,
    ) -> Result<Self, ViewError> {
        let bad = |message: String| ViewError::Address {
            addr: addr.to_owned(),
            message,
        };
        let listener = server::listen(addr).await.map_err(|e| bad(e.to_string()))?;
        let local = listener.local_addr().map_err(|e| bad(e.to_string()))?;
        let host = if local.ip().is_unspecified() {
            "127.0.0.1".to_owned()
        } else {
            local.ip().to_string()
        };
        let host = if host.contains(':') {
            format!("[{host}]")
        } else {
            host
        };
        // The operator's URL carries the token, as Jupyter's does.
        let url = match (&access.token, &edits) {
            (Some(t), Some(_)) => format!("http://{host}:{}/?token={t}", local.port()),
            _ => format!("http://{host}:{}/", local.port()),
        };
        let hub = Hub::new(info, density, edits);
        let stop = server::spawn(listener, hub.clone(), Arc::new(access))
            .map_err(|e| bad(e.to_string()))?;
        Ok(Self {
            hub,
            url,
            _stop: Arc::new(stop),
        })
    }

    /// Where to point a browser (with the operator's token, if edits are
    /// taken).
    pub fn url(&self) -> &str {
        &self.url
    }

    /// A new frame.
    pub fn frame(&self, frame: ViewMsg) {
        self.hub.frame(frame);
    }

    /// The density with every update known so far.
    pub fn density(&self, density: Density) {
        self.hub.density(density);
    }

    /// The shared state (for tests and hosts).
    pub fn hub(&self) -> &Arc<Hub> {
        &self.hub
    }
}
