//! The view's limits: one edit per interval from a page, no oversized
//! message, a capped number of connections with slots kept for the
//! operator, and the server on a thread of
//! its own (a caller's runtime that never yields does not stop it).

mod common;

use std::time::Duration;

use common::{host_port, info};
use coverage_density::Density;
use coverage_view::{
    generate_token, Access, View, EDIT_BURST, EDIT_INTERVAL, KEPT_HEAD_TIMEOUT, KEPT_PER_PEER,
    MAX_CONNECTIONS, MAX_PAGE_MESSAGE, MAX_PER_PEER,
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

/// A connection to `addr` from the loopback address `127.0.0.k`: distinct
/// peers on one host.
async fn connect_from(addr: &str, k: u8) -> TcpStream {
    let socket = tokio::net::TcpSocket::new_v4().unwrap();
    socket
        .bind(std::net::SocketAddr::from(([127, 0, 0, k], 0)))
        .unwrap();
    socket.connect(addr.parse().unwrap()).await.unwrap()
}

/// The status line and body the view answers a GET of `path` with, from
/// `127.0.0.k`.
async fn get_from(addr: &str, k: u8, path: &str) -> (String, String) {
    let mut s = connect_from(addr, k).await;
    let req = format!("GET {path} HTTP/1.1\r\nHost: {addr}\r\n\r\n");
    let _ = s.write_all(req.as_bytes()).await;
    let mut buf = Vec::new();
    let _ = tokio::time::timeout(Duration::from_secs(5), s.read_to_end(&mut buf)).await;
    let text = String::from_utf8_lossy(&buf).into_owned();
    let line = text.lines().next().unwrap_or("").to_owned();
    (line, text)
}

async fn status(addr: &str) -> String {
    get_from(addr, 1, "/state.json").await.0
}

/// The status of `path` from `127.0.0.k` once it is `want`, polled while
/// the server takes the connections before it in order.
async fn eventually(addr: &str, k: u8, path: &str, want: &str) -> String {
    let mut got = String::new();
    for _ in 0..100 {
        got = get_from(addr, k, path).await.1;
        if got.lines().next().unwrap_or("").contains(want) {
            break;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    got
}

/// A read-only page's WebSocket from `127.0.0.k`.
async fn reader_from(addr: &str, k: u8) -> Ws {
    let mut req = format!("ws://{addr}/ws").into_client_request().unwrap();
    req.headers_mut()
        .insert("Origin", format!("http://{addr}").parse().unwrap());
    let stream = connect_from(addr, k).await;
    tokio_tungstenite::client_async(req, stream)
        .await
        .unwrap()
        .0
}

#[tokio::test]
async fn one_address_holds_its_share_and_no_more() {
    let (_view, addr, token, _rx) = live().await;
    // Idle connections that never send a request: one address's share.
    let mut idle = Vec::new();
    for _ in 0..MAX_PER_PEER {
        idle.push(connect_from(&addr, 2).await);
    }
    // Its next connection is on a kept slot: only the operator is served.
    let kept = eventually(&addr, 2, "/state.json", "503").await;
    assert!(kept.contains("kept for its operator"), "{kept}");
    // Another address is served; so is the operator from the first one.
    assert!(get_from(&addr, 3, "/state.json").await.0.contains("200"));
    let with = format!("/state.json?token={token}");
    assert!(get_from(&addr, 2, &with).await.0.contains("200"));
    // A share given back is a share to use.
    idle.pop();
    let freed = eventually(&addr, 2, "/state.json", "200").await;
    assert!(freed.starts_with("HTTP/1.1 200"), "{freed}");
}

#[tokio::test]
async fn readers_filling_the_view_leave_the_operator_its_page_and_socket() {
    let (_view, addr, token, mut rx) = live().await;
    // Read-only pages from several addresses hold every reader's slot.
    let per_address = MAX_PER_PEER;
    let mut readers = Vec::new();
    for i in 0..MAX_CONNECTIONS {
        let k = 10 + u8::try_from(i / per_address).unwrap();
        readers.push(reader_from(&addr, k).await);
    }
    let busy = eventually(&addr, 60, "/state.json", "503").await;
    assert!(busy.contains("kept for its operator"), "{busy}");
    // The operator, even from a reader's address: the page (one request,
    // its script inline), the state and an editing WebSocket.
    let (line, page) = get_from(&addr, 10, &format!("/?token={token}")).await;
    assert!(line.contains("200"), "{line}");
    assert!(page.contains("new WebSocket("), "the page lacks its script");
    let state = get_from(&addr, 60, &format!("/state.json?token={token}")).await;
    assert!(state.0.contains("200"), "{}", state.0);
    let mut page = operator(&addr, &token).await;
    assert_eq!(
        next_json(&mut page, "hello").await.unwrap()["editable"],
        true
    );
    page.send(Message::text(EDIT)).await.unwrap();
    assert!(next_json(&mut page, "ack").await.is_some());
    assert!(rx.recv().await.is_some());
    // Idle sockets on the kept slots are closed quickly, and one address
    // holds at most its share of them.
    let mut idle = Vec::new();
    for _ in 0..KEPT_PER_PEER {
        idle.push(connect_from(&addr, 61).await);
    }
    let refused = eventually(&addr, 61, "/state.json", "503").await;
    assert!(refused.contains("too many connections"), "{refused}");
    for mut s in idle {
        let mut byte = [0u8; 1];
        let closed = tokio::time::timeout(KEPT_HEAD_TIMEOUT * 3, s.read(&mut byte)).await;
        assert!(matches!(closed, Ok(Ok(0) | Err(_))), "{closed:?}");
    }
    // A reader's slot given back is served to anyone.
    readers.pop();
    let freed = eventually(&addr, 60, "/state.json", "200").await;
    assert!(freed.starts_with("HTTP/1.1 200"), "{freed}");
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
