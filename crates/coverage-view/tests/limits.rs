//! The view's limits: one edit per interval from a page, no oversized
//! message, a capped number of connections, and the server on a thread of
//! its own (a caller's runtime that never yields does not stop it).

mod common;

use std::time::Duration;

use common::{host_port, info};
use coverage_density::Density;
use coverage_view::{
    generate_token, Access, View, EDIT_BURST, EDIT_INTERVAL, MAX_CONNECTIONS, MAX_PAGE_MESSAGE,
};
use futures_util::{SinkExt, StreamExt};
use serde_json::Value;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;
use tokio::sync::mpsc;
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::Message;

type Ws = tokio_tungstenite::WebSocketStream<TcpStream>;

const EDIT: &str = r#"{"type":"edit","based_on":0,"bumps":[{"center":[0.5,0.5],"width":0.1,"weight":{"mean":200}}]}"#;

/// A live view taking edits with a fresh token: the view, its address, the
/// token and where its edits go.
async fn live() -> (View, String, String, mpsc::Receiver<coverage_wire::EditMsg>) {
    let token = generate_token().unwrap();
    let (tx, rx) = coverage_view::edit_channel();
    let view = View::bind(
        "127.0.0.1:0",
        info("live"),
        Density::paper(),
        Some(tx),
        Access::with_token(token.clone()),
    )
    .await
    .unwrap();
    let addr = host_port(&view);
    (view, addr, token, rx)
}

async fn operator(addr: &str, token: &str) -> Ws {
    let mut req = format!("ws://{addr}/ws?token={token}")
        .into_client_request()
        .unwrap();
    req.headers_mut()
        .insert("Origin", format!("http://{addr}").parse().unwrap());
    let stream = TcpStream::connect(addr).await.unwrap();
    tokio_tungstenite::client_async(req, stream)
        .await
        .unwrap()
        .0
}

/// The next message of `kind`, or `None` once the page is closed.
async fn next_json(ws: &mut Ws, kind: &str) -> Option<Value> {
    while let Some(Ok(m)) = ws.next().await {
        if let Message::Text(t) = m {
            let v: Value = serde_json::from_str(&t).unwrap();
            if v["type"] == kind {
                return Some(v);
            }
        }
    }
    None
}

#[tokio::test]
async fn a_page_gets_a_burst_of_edits_then_one_per_interval_and_no_oversized_message() {
    let (_view, addr, token, mut rx) = live().await;
    let mut page = operator(&addr, &token).await;
    // A burst passes (an operator's quick clicks) ...
    for _ in 0..EDIT_BURST {
        page.send(Message::text(EDIT)).await.unwrap();
        assert!(next_json(&mut page, "ack").await.is_some());
        assert!(rx.recv().await.is_some());
    }
    // ... and the next edit at once does not.
    page.send(Message::text(EDIT)).await.unwrap();
    let v = next_json(&mut page, "error").await.unwrap();
    assert!(
        v["message"].as_str().unwrap().contains("too many edits"),
        "{v}"
    );
    assert!(
        rx.try_recv().is_err(),
        "an edit beyond the burst reached the world"
    );
    // After the interval, the page may edit again.
    tokio::time::sleep(EDIT_INTERVAL + Duration::from_millis(100)).await;
    page.send(Message::text(EDIT)).await.unwrap();
    assert!(next_json(&mut page, "ack").await.is_some());
    assert!(rx.recv().await.is_some());

    // A message beyond the cap closes the page; nothing reaches the world.
    tokio::time::sleep(EDIT_INTERVAL + Duration::from_millis(100)).await;
    let huge = format!(
        "{{\"type\":\"edit\",\"pad\":\"{}\"}}",
        "x".repeat(MAX_PAGE_MESSAGE)
    );
    let _ = page.send(Message::text(huge)).await;
    assert!(next_json(&mut page, "ack").await.is_none());
    assert!(rx.try_recv().is_err());
}

/// The status line the view answers a GET with.
async fn status(addr: &str) -> String {
    let mut s = TcpStream::connect(addr).await.unwrap();
    let req = format!("GET /state.json HTTP/1.1\r\nHost: {addr}\r\n\r\n");
    s.write_all(req.as_bytes()).await.unwrap();
    let mut buf = Vec::new();
    let _ = tokio::time::timeout(Duration::from_secs(5), s.read_to_end(&mut buf)).await;
    String::from_utf8_lossy(&buf)
        .lines()
        .next()
        .unwrap_or("")
        .to_owned()
}

#[tokio::test]
async fn connections_beyond_the_cap_are_told_busy_and_the_rest_still_served() {
    let (_view, addr, _, _rx) = live().await;
    // Idle connections that never send a request hold every slot.
    let mut idle = Vec::new();
    for _ in 0..MAX_CONNECTIONS {
        idle.push(TcpStream::connect(&addr).await.unwrap());
    }
    // The server takes them in order; wait until the last is held.
    let mut busy = String::new();
    for _ in 0..50 {
        busy = status(&addr).await;
        if busy.contains("503") {
            break;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    assert!(busy.contains("503"), "{busy}");
    // A slot freed is a slot served.
    idle.truncate(MAX_CONNECTIONS - 1);
    let mut ok = String::new();
    for _ in 0..50 {
        ok = status(&addr).await;
        if ok.contains("200") {
            break;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    assert!(ok.contains("200"), "{ok}");
}

/// The server has a thread of its own: a caller whose runtime is blocked
/// (one thread, busy) still has its pages served.
#[test]
fn a_blocked_caller_does_not_stop_the_view() {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    let (view, addr, _, _rx) = rt.block_on(live());
    let (done_tx, done_rx) = std::sync::mpsc::channel();
    let probe = std::thread::spawn(move || {
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .unwrap();
        let line = rt.block_on(status(&addr));
        let _ = done_tx.send(line);
    });
    // The caller's only thread is busy with something else.
    let line = done_rx
        .recv_timeout(Duration::from_secs(10))
        .expect("the view did not answer while its caller was blocked");
    assert!(line.contains("200"), "{line}");
    probe.join().unwrap();
    drop(view);
}
