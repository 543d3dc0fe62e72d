//! The live view, fed over Zenoh like any other observer: it subscribes to
//! the world's frames and density updates; the operator's edits go straight
//! into the world's own queue of inputs (as `Input::OperatorEdit`), so the
//! world needs no subscription to the network's edit key for them.

use coverage_density::Density;
use coverage_view::{View, ViewInfo};
use coverage_wire::{Keys, Message};
use coverage_zenoh::zenoh::Session;
use coverage_zenoh::{subscribe, ProcessError, Traffic};

/// The view's Zenoh side; dropping it stops the feeding.
pub(crate) struct ViewLink {
    pub view: View,
    _subscribers: Vec<coverage_zenoh::zenoh::pubsub::Subscriber<()>>,
}

/// Starts the view at `addr` on `session` (any session of the run will do).
pub(crate) async fn start(
    addr: &str,
    session: &Session,
    keys: &Keys,
    info: ViewInfo,
    density: Density,
    access: coverage_view::Access,
    inputs: tokio::sync::mpsc::Sender<coverage_core::Input>,
) -> Result<ViewLink, ProcessError> {
    let (edits_tx, mut edits_rx) = coverage_view::edit_channel();
    let view = View::bind(addr, info, density.clone(), Some(edits_tx), access)
        .await
        .map_err(|e| ProcessError::BadInput(format!("--view {addr}: {e}")))?;
    let traffic = Traffic::default();
    tokio::spawn(async move {
        while let Some(edit) = edits_rx.recv().await {
            if inputs
                .send(coverage_core::Input::OperatorEdit(edit))
                .await
                .is_err()
            {
                break; // the world's loop is over
            }
        }
    });
    let v1 = view.clone();
    let frames = subscribe(session, keys.view(), &traffic, move |m| match m {
        Message::View(f) => {
            v1.frame(f);
            true
        }
        _ => false,
    })
    .await
    .map_err(ProcessError::Failed)?;
    let v2 = view.clone();
    let known = std::sync::Mutex::new(density);
    let updates = subscribe(session, keys.density(), &traffic, move |m| {
        let Message::Density(d) = m else {
            return false;
        };
        let mut known = known.lock().unwrap_or_else(|e| e.into_inner());
        if d.version == known.latest_version() + 1 && known.push_update(d.to_update()).is_ok() {
            v2.density(known.clone());
        }
        true
    })
    .await
    .map_err(ProcessError::Failed)?;
    Ok(ViewLink {
        view,
        _subscribers: vec![frames, updates],
    })
}
