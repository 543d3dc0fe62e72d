//! The view's server refuses foreign hosts and foreign pages, and takes an
//! edit only from a connection that presented the operator's token.

mod common;

use common::{host_port, info};
use coverage_density::Density;
use coverage_view::{generate_token, Access, View};
use futures_util::{SinkExt, StreamExt};
use serde_json::Value;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::Message;

/// The status line of a plain GET with this `Host`.
async fn status(addr: &str, host: &str) -> String {
    let mut s = TcpStream::connect(addr).await.unwrap();
    let req = format!("GET / HTTP/1.1\r\nHost: {host}\r\n\r\n");
    s.write_all(req.as_bytes()).await.unwrap();
    let mut buf = Vec::new();
    s.read_to_end(&mut buf).await.unwrap();
    let text = String::from_utf8_lossy(&buf).into_owned();
    text.lines().next().unwrap_or("").to_owned()
}

type Ws = tokio_tungstenite::WebSocketStream<TcpStream>;

/// A WebSocket to `/ws` (with `query`) from a page of `origin`.
async fn socket(addr: &str, origin: &str, query: &str) -> Result<Ws, String> {
    let mut req = format!("ws://{addr}/ws{query}")
        .into_client_request()
        .unwrap();
    req.headers_mut().insert("Origin", origin.parse().unwrap());
    let stream = TcpStream::connect(addr).await.unwrap();
    tokio_tungstenite::client_async(req, stream)
        .await
        .map(|(ws, _)| ws)
        .map_err(|e| e.to_string())
}

/// A WebSocket to `/ws` (with `query`) from a client that sends no
/// `Origin`: a tool, not a page.
async fn bare_socket(addr: &str, query: &str) -> Result<Ws, String> {
    let stream = TcpStream::connect(addr).await.unwrap();
    tokio_tungstenite::client_async(format!("ws://{addr}/ws{query}"), stream)
        .await
        .map(|(ws, _)| ws)
        .map_err(|e| e.to_string())
}

async fn next_json(ws: &mut Ws, kind: &str) -> Value {
    loop {
        let m = ws.next().await.unwrap().unwrap();
        if let Message::Text(t) = m {
            let v: Value = serde_json::from_str(&t).unwrap();
            if v["type"] == kind {
                return v;
            }
        }
    }
}

const EDIT: &str = r#"{"type":"edit","based_on":0,"bumps":[{"center":[0.5,0.5],"width":0.1,"weight":{"mean":200}}]}"#;

#[tokio::test]
async fn only_the_views_own_pages_connect_and_only_the_token_edits() {
    let token = generate_token().unwrap();
    let (tx, mut rx) = coverage_view::edit_channel();
    let view = View::bind(
        "127.0.0.1:0",
        info("live"),
        Density::paper(),
        Some(tx),
        Access::with_token(token.clone()),
    )
    .await
    .unwrap();
    let url = view.url().to_owned();
    assert!(url.ends_with(&format!("?token={token}")), "{url}");
    let addr = host_port(&view);
    let port = addr.rsplit(':').next().unwrap();

    // Hosts: the view's own, not a name rebound to it.
    assert!(status(&addr, &addr).await.contains("200"));
    assert!(status(&addr, &format!("localhost:{port}"))
        .await
        .contains("200"));
    let rebound = status(&addr, &format!("evil.example:{port}")).await;
    assert!(rebound.contains("403"), "{rebound}");

    // A foreign page is refused before the handshake completes.
    let Err(err) = socket(&addr, "http://evil.example", &format!("?token={token}")).await else {
        panic!("a foreign origin got a WebSocket");
    };
    assert!(err.contains("403"), "{err}");

    // A client that sends no Origin is not a page: only with the token.
    let Err(err) = bare_socket(&addr, "").await else {
        panic!("a WebSocket without Origin or token was served");
    };
    assert!(err.contains("403"), "{err}");
    let mut tool = bare_socket(&addr, &format!("?token={token}"))
        .await
        .unwrap();
    assert_eq!(next_json(&mut tool, "hello").await["editable"], true);
    drop(tool);

    // The view's own page without the token: read-only.
    let own = format!("http://{addr}");
    let mut reader = socket(&addr, &own, "").await.unwrap();
    assert_eq!(next_json(&mut reader, "hello").await["editable"], false);
    reader.send(Message::text(EDIT)).await.unwrap();
    let v = next_json(&mut reader, "error").await;
    assert!(v["message"].as_str().unwrap().contains("read-only"), "{v}");
    // A wrong token is no token.
    let mut guess = socket(&addr, &own, "?token=0123456789abcdef0123456789abcdef")
        .await
        .unwrap();
    assert_eq!(next_json(&mut guess, "hello").await["editable"], false);
    assert!(
        rx.try_recv().is_err(),
        "an edit without the token went through"
    );

    // With the token: the edit is forwarded.
    let mut operator = socket(&addr, &own, &format!("?token={token}"))
        .await
        .unwrap();
    assert_eq!(next_json(&mut operator, "hello").await["editable"], true);
    operator.send(Message::text(EDIT)).await.unwrap();
    assert_eq!(next_json(&mut operator, "ack").await["type"], "ack");
    assert!(rx.recv().await.is_some());
}
