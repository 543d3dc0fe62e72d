//! What one page is sent over its WebSocket, and what is done with what it
//! sends.

use std::sync::Arc;
use std::time::Duration;

use axum::extract::ws::{Message, WebSocket};

use crate::budget::{EditBudget, EDIT_BURST, EDIT_INTERVAL};
use crate::hub::Hub;
use crate::server::SEND_TIMEOUT;

/// Shortest interval between two frames sent to one page (at most 20/s).
const FRAME_INTERVAL: Duration = Duration::from_millis(50);

/// Sends one message; `false` if the page is gone or took longer than
/// [`SEND_TIMEOUT`] (it is then dropped).
async fn send(ws: &mut WebSocket, text: String) -> bool {
    matches!(
        tokio::time::timeout(SEND_TIMEOUT, ws.send(Message::text(text))).await,
        Ok(Ok(()))
    )
}

/// Sends `hello`, then the density whenever its version changes and the
/// latest frame at most every [`FRAME_INTERVAL`]; answers the page's edits
/// (taken only from an `editor`, a page that presented the token, and
/// within its budget: [`EDIT_BURST`] at once, then one every
/// [`EDIT_INTERVAL`]). A page that does not read is dropped
/// after [`SEND_TIMEOUT`].
pub(crate) async fn stream(mut ws: WebSocket, hub: Arc<Hub>, editor: bool) {
    let mut changes = hub.subscribe();
    if !send(&mut ws, hub.hello_json(editor)).await {
        return;
    }
    let mut sent_density: Option<u32> = None;
    let mut sent_tick: Option<u64> = None;
    let mut last_send = tokio::time::Instant::now() - FRAME_INTERVAL;
    let mut budget = EditBudget::new(std::time::Instant::now());
    loop {
        if sent_density != Some(hub.density_version()) {
            let (version, density) = hub.density_json();
            if !send(&mut ws, density).await {
                return;
            }
            sent_density = Some(version);
        }
        let latest = hub.latest_tick();
        if latest.is_some() && latest != sent_tick {
            let wait =
                (last_send + FRAME_INTERVAL).saturating_duration_since(tokio::time::Instant::now());
            tokio::time::sleep(wait).await;
            // The newest frame (built once for every page).
            if let Some((tick, frame)) = hub.frame_json() {
                if !send(&mut ws, frame).await {
                    return;
                }
                sent_tick = Some(tick);
                last_send = tokio::time::Instant::now();
            }
            continue;
        }
        tokio::select! {
            changed = changes.changed() => {
                if changed.is_err() {
                    return;
                }
            }
            incoming = ws.recv() => match incoming {
                Some(Ok(Message::Text(text))) => {
                    let reply = if budget.take(std::time::Instant::now()) {
                        hub.from_page(text.as_str(), editor)
                    } else {
                        hub.too_soon(EDIT_BURST, EDIT_INTERVAL)
                    };
                    if !send(&mut ws, reply).await {
                        return;
                    }
                }
                Some(Ok(Message::Close(_))) | None | Some(Err(_)) => return,
                Some(Ok(_)) => {}
            },
        }
    }
}
