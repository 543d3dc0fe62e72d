//! A small HTTP/1.1 server: the page, its script, `state.json`, and the
//! WebSocket at `/ws` that streams frames and takes edits.

use std::sync::Arc;
use std::time::Duration;

use futures_util::{SinkExt, StreamExt};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio_tungstenite::tungstenite::handshake::derive_accept_key;
use tokio_tungstenite::tungstenite::protocol::Role;
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::WebSocketStream;

use crate::access::{query_value, Access};
use crate::hub::Hub;

/// The page and its script, shipped in the binary.
const INDEX: &str = include_str!("../assets/index.html");
const SCRIPT: &str = include_str!("../assets/view.js");
/// Largest request head accepted.
const MAX_HEAD: usize = 16 * 1024;
/// Shortest interval between two frames sent to one page (at most 20/s).
const FRAME_INTERVAL: Duration = Duration::from_millis(50);
/// A client that sends no complete request head in this time is dropped.
const HEAD_TIMEOUT: Duration = Duration::from_secs(10);

/// Accepts connections until the listener fails.
pub(crate) async fn serve(listener: TcpListener, hub: Arc<Hub>, access: Arc<Access>) {
    loop {
        let Ok((stream, _)) = listener.accept().await else {
            tokio::time::sleep(Duration::from_millis(50)).await;
            continue;
        };
        let (hub, access) = (hub.clone(), access.clone());
        tokio::spawn(async move {
            let _ = connection(stream, hub, &access).await;
        });
    }
}

struct Request {
    method: String,
    path: String,
    websocket_key: Option<String>,
    host: Option<String>,
    origin: Option<String>,
}

async fn read_head(stream: &mut TcpStream) -> Result<Request, String> {
    let mut buf = Vec::with_capacity(1024);
    let mut chunk = [0u8; 1024];
    loop {
        let n = stream.read(&mut chunk).await.map_err(|e| e.to_string())?;
        if n == 0 {
            return Err("closed".into());
        }
        buf.extend_from_slice(&chunk[..n]);
        let mut headers = [httparse::EMPTY_HEADER; 48];
        let mut req = httparse::Request::new(&mut headers);
        match req.parse(&buf) {
            Ok(httparse::Status::Complete(_)) => {
                let header = |name: &str| {
                    req.headers
                        .iter()
                        .find(|h| h.name.eq_ignore_ascii_case(name))
                        .map(|h| String::from_utf8_lossy(h.value).into_owned())
                };
                return Ok(Request {
                    method: req.method.unwrap_or("GET").to_owned(),
                    path: req.path.unwrap_or("/").to_owned(),
                    websocket_key: header("sec-websocket-key"),
                    host: header("host"),
                    origin: header("origin"),
                });
            }
            Ok(httparse::Status::Partial) if buf.len() < MAX_HEAD => {}
            Ok(httparse::Status::Partial) => return Err("request head too large".into()),
            Err(e) => return Err(e.to_string()),
        }
    }
}

async fn respond(
    stream: &mut TcpStream,
    status: &str,
    kind: &str,
    body: &[u8],
) -> std::io::Result<()> {
    let head = format!(
        "HTTP/1.1 {status}\r\nContent-Type: {kind}\r\nContent-Length: {}\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n",
        body.len()
    );
    stream.write_all(head.as_bytes()).await?;
    stream.write_all(body).await?;
    stream.shutdown().await
}

async fn connection(mut stream: TcpStream, hub: Arc<Hub>, access: &Access) -> std::io::Result<()> {
    let req = match tokio::time::timeout(HEAD_TIMEOUT, read_head(&mut stream)).await {
        Ok(Ok(r)) => r,
        Ok(Err(e)) => {
            let body = format!("bad request: {e}\n");
            return respond(
                &mut stream,
                "400 Bad Request",
                "text/plain",
                body.as_bytes(),
            )
            .await;
        }
        Err(_) => return Ok(()),
    };
    let path = req.path.split('?').next().unwrap_or("/");
    let refused = if !access.host_allowed(req.host.as_deref()) {
        Some("forbidden: the Host is not this view's\n")
    } else if path == "/ws"
        && !access.origin_allowed(req.origin.as_deref(), req.host.as_deref().unwrap_or(""))
    {
        Some("forbidden: a page of another origin\n")
    } else {
        None
    };
    if let Some(why) = refused {
        return respond(&mut stream, "403 Forbidden", "text/plain", why.as_bytes()).await;
    }
    if req.method != "GET" {
        return respond(
            &mut stream,
            "405 Method Not Allowed",
            "text/plain",
            b"only GET\n",
        )
        .await;
    }
    match (path, req.websocket_key) {
        ("/ws", Some(key)) => {
            let head = format!(
                "HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Accept: {}\r\n\r\n",
                derive_accept_key(key.trim().as_bytes())
            );
            stream.write_all(head.as_bytes()).await?;
            let ws = WebSocketStream::from_raw_socket(stream, Role::Server, None).await;
            let editor = access.may_edit(query_value(&req.path, "token"));
            stream_to_page(ws, hub, editor).await;
            Ok(())
        }
        ("/" | "/index.html", _) => {
            respond(
                &mut stream,
                "200 OK",
                "text/html; charset=utf-8",
                INDEX.as_bytes(),
            )
            .await
        }
        ("/view.js", _) => {
            respond(
                &mut stream,
                "200 OK",
                "text/javascript; charset=utf-8",
                SCRIPT.as_bytes(),
            )
            .await
        }
        ("/state.json", _) => {
            let body = hub.state_json();
            respond(&mut stream, "200 OK", "application/json", body.as_bytes()).await
        }
        _ => respond(&mut stream, "404 Not Found", "text/plain", b"not found\n").await,
    }
}

/// Sends `hello`, then the density whenever its version changes and the
/// latest frame at most every [`FRAME_INTERVAL`]; answers the page's edits
/// (taken only from an `editor`, a page that presented the token).
async fn stream_to_page(mut ws: WebSocketStream<TcpStream>, hub: Arc<Hub>, editor: bool) {
    let mut changes = hub.subscribe();
    if ws
        .send(Message::text(hub.hello_json(editor)))
        .await
        .is_err()
    {
        return;
    }
    let mut sent_density: Option<u32> = None;
    let mut sent_tick: Option<u64> = None;
    let mut last_send = tokio::time::Instant::now() - FRAME_INTERVAL;
    loop {
        if sent_density != Some(hub.density_version()) {
            let (version, density) = hub.density_json();
            if ws.send(Message::text(density)).await.is_err() {
                return;
            }
            sent_density = Some(version);
        }
        let latest = hub.latest_tick();
        if latest.is_some() && latest != sent_tick {
            let wait =
                (last_send + FRAME_INTERVAL).saturating_duration_since(tokio::time::Instant::now());
            tokio::time::sleep(wait).await;
            // The newest frame, built (with its heat map) only now.
            if let Some((tick, frame)) = hub.frame_json() {
                if ws.send(Message::text(frame)).await.is_err() {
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
            incoming = ws.next() => match incoming {
                Some(Ok(Message::Text(text))) => {
                    let reply = hub.from_page(&text, editor);
                    if ws.send(Message::text(reply)).await.is_err() {
                        return;
                    }
                }
                Some(Ok(Message::Close(_))) | None | Some(Err(_)) => return,
                Some(Ok(_)) => {}
            },
        }
    }
}
