//! The view's HTTP side refuses what is not a request for it: garbage, an
//! oversized head, a method other than GET, and a client too slow to send
//! its head (or that sends nothing) is dropped.

mod common;

use std::time::{Duration, Instant};

use coverage_density::Density;
use coverage_view::{Access, View};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

async fn view() -> (View, String) {
    let view = View::bind(
        "127.0.0.1:0",
        common::info("replay"),
        Density::paper(),
        None,
        Access::default(),
    )
    .await
    .unwrap();
    let addr = common::host_port(&view);
    (view, addr)
}

/// What the view answers `bytes` with, whole (it closes the connection).
async fn answer(addr: &str, bytes: &[u8]) -> String {
    let mut s = TcpStream::connect(addr).await.unwrap();
    s.write_all(bytes).await.unwrap();
    let mut buf = Vec::new();
    let read = tokio::time::timeout(Duration::from_secs(5), s.read_to_end(&mut buf)).await;
    assert!(read.is_ok(), "the view kept the connection open");
    String::from_utf8_lossy(&buf).into_owned()
}

fn status_line(answer: &str) -> &str {
    answer.lines().next().unwrap_or("")
}

#[tokio::test]
async fn pages_are_served_uncached_and_what_is_not_a_get_for_the_view_is_refused() {
    let (_view, addr) = view().await;
    let get = |path: &str| format!("GET {path} HTTP/1.1\r\nHost: {addr}\r\n\r\n");

    let page = answer(&addr, get("/").as_bytes()).await;
    assert!(status_line(&page).contains("200"), "{page}");
    let lower = page.to_ascii_lowercase();
    assert!(lower.contains("cache-control: no-store"), "{page}");
    assert!(lower.contains("content-type: text/html"), "{page}");
    let script = answer(&addr, get("/view.js").as_bytes()).await;
    assert!(status_line(&script).contains("200"), "{script}");
    let state = answer(&addr, get("/state.json").as_bytes()).await;
    assert!(status_line(&state).contains("200"), "{state}");
    let missing = answer(&addr, get("/nothing").as_bytes()).await;
    assert!(status_line(&missing).contains("404"), "{missing}");

    // A HEAD is a GET without the body; `/ws` without the upgrade is no
    // WebSocket.
    let head = format!("HEAD / HTTP/1.1\r\nHost: {addr}\r\n\r\n");
    let head = answer(&addr, head.as_bytes()).await;
    assert!(status_line(&head).contains("200"), "{head}");
    let plain = answer(&addr, get("/ws").as_bytes()).await;
    let line = status_line(&plain);
    assert!(line.contains(" 4"), "a plain GET of /ws: {plain}");

    let post = format!("POST /state.json HTTP/1.1\r\nHost: {addr}\r\nContent-Length: 0\r\n\r\n");
    let post = answer(&addr, post.as_bytes()).await;
    assert!(status_line(&post).contains("405"), "{post}");

    let garbage = answer(&addr, b"\x16\x03\x01\x02\x00 not http at all\r\n\r\n").await;
    assert!(status_line(&garbage).contains(" 400"), "{garbage}");

    // A head of 64 KB: refused with a 4xx, never read to its end.
    let huge = format!(
        "GET / HTTP/1.1\r\nHost: {addr}\r\nX-Pad: {}\r\n\r\n",
        "x".repeat(64 * 1024)
    );
    let mut s = TcpStream::connect(&addr).await.unwrap();
    let _ = s.write_all(huge.as_bytes()).await; // the view may close first
    let mut buf = Vec::new();
    let _ = tokio::time::timeout(Duration::from_secs(5), s.read_to_end(&mut buf)).await;
    let huge = String::from_utf8_lossy(&buf);
    let line = status_line(&huge);
    assert!(line.contains(" 431") || line.contains(" 400"), "{huge}");
}

/// A client that sends half a head, or nothing, is dropped after the head
/// timeout (10 s), not held for ever.
#[tokio::test]
async fn a_slow_or_silent_client_is_dropped() {
    let (_view, addr) = view().await;
    let start = Instant::now();
    let mut slow = TcpStream::connect(&addr).await.unwrap();
    slow.write_all(b"GET / HTTP/1.1\r\nHost: ").await.unwrap();
    let mut silent = TcpStream::connect(&addr).await.unwrap();
    let limit = Duration::from_secs(30);
    for s in [&mut slow, &mut silent] {
        let mut buf = Vec::new();
        let closed = tokio::time::timeout(limit, s.read_to_end(&mut buf)).await;
        assert!(closed.is_ok(), "a client was held for {limit:?}");
    }
    assert!(
        start.elapsed() >= Duration::from_secs(9),
        "dropped too soon"
    );
}
