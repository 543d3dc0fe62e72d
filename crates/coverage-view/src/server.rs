//! A small HTTP/1.1 server: the page, its script, `state.json`, and the
//! WebSocket at `/ws` that streams frames and takes edits.

use std::sync::Arc;
use std::time::Duration;

use futures_util::{SinkExt, StreamExt};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio_tungstenite::tungstenite::handshake::derive_accept_key;
use tokio_tungstenite::tungstenite::protocol::{Role, WebSocketConfig};
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::WebSocketStream;

use crate::access::{query_value, Access};
use crate::budget::{EditBudget, EDIT_BURST, EDIT_INTERVAL};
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
/// Connections served at once (pages, requests, handshakes); more are
/// answered 503 and closed.
pub const MAX_CONNECTIONS: usize = 256;
/// A page that takes no frame for this long (it does not read) is dropped.
pub const SEND_TIMEOUT: Duration = Duration::from_secs(5);
/// The kernel's send buffer of each connection: what a page that does not
/// read can hold up.
const SEND_BUFFER: u32 = 256 * 1024;
/// The largest message a page may send (an edit of `MAX_BUMPS` bumps is
/// about 10 KB of JSON).
pub const MAX_PAGE_MESSAGE: usize = 64 * 1024;
/// What the WebSocket layer may buffer for one page beyond the kernel's.
const MAX_WRITE_BUFFER: usize = 8 * 1024 * 1024;

/// Binds `addr` with a small send buffer (inherited by every connection).
pub(crate) async fn listen(addr: &str) -> std::io::Result<std::net::TcpListener> {
    let mut last = None;
    for a in tokio::net::lookup_host(addr).await? {
        let socket = if a.is_ipv4() {
            tokio::net::TcpSocket::new_v4()?
        } else {
            tokio::net::TcpSocket::new_v6()?
        };
        socket.set_reuseaddr(true)?;
        socket.set_send_buffer_size(SEND_BUFFER)?;
        if let Err(e) = socket.bind(a) {
            last = Some(e);
            continue;
        }
        return socket.listen(1024)?.into_std();
    }
    Err(last.unwrap_or_else(|| {
        std::io::Error::new(std::io::ErrorKind::InvalidInput, "no address to bind")
    }))
}

/// Stops the server's thread when dropped.
#[derive(Debug)]
pub(crate) struct Stop(Option<tokio::sync::oneshot::Sender<()>>);

impl Drop for Stop {
    fn drop(&mut self) {
        if let Some(tx) = self.0.take() {
            let _ = tx.send(());
        }
    }
}

/// Serves `listener` on a thread of its own, with its own runtime.
pub(crate) fn spawn(
    listener: std::net::TcpListener,
    hub: Arc<Hub>,
    access: Arc<Access>,
) -> std::io::Result<Stop> {
    listener.set_nonblocking(true)?;
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    let (tx, rx) = tokio::sync::oneshot::channel();
    std::thread::Builder::new()
        .name("coverage-view".into())
        .spawn(move || {
            runtime.block_on(async move {
                let Ok(listener) = TcpListener::from_std(listener) else {
                    return;
                };
                tokio::select! {
                    () = serve(listener, hub, access) => {}
                    _ = rx => {}
                }
            });
        })?;
    Ok(Stop(Some(tx)))
}

/// Accepts connections until the listener fails, at most
/// [`MAX_CONNECTIONS`] at once.
async fn serve(listener: TcpListener, hub: Arc<Hub>, access: Arc<Access>) {
    let slots = Arc::new(tokio::sync::Semaphore::new(MAX_CONNECTIONS));
    loop {
        let Ok((mut stream, _)) = listener.accept().await else {
            tokio::time::sleep(Duration::from_millis(50)).await;
            continue;
        };
        let Ok(slot) = slots.clone().try_acquire_owned() else {
            tokio::spawn(async move {
                let busy = respond(
                    &mut stream,
                    "503 Service Unavailable",
                    "text/plain",
                    b"busy: too many connections to this view\n",
                );
                let _ = tokio::time::timeout(Duration::from_secs(1), busy).await;
            });
            continue;
        };
        let (hub, access) = (hub.clone(), access.clone());
        tokio::spawn(async move {
            let _ = connection(stream, hub, &access).await;
            drop(slot);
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
            let config = WebSocketConfig {
                max_message_size: Some(MAX_PAGE_MESSAGE),
                max_frame_size: Some(MAX_PAGE_MESSAGE),
                max_write_buffer_size: MAX_WRITE_BUFFER,
                ..WebSocketConfig::default()
            };
            let ws = WebSocketStream::from_raw_socket(stream, Role::Server, Some(config)).await;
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

/// Sends one message; `false` if the page is gone or took longer than
/// [`SEND_TIMEOUT`] (it is then dropped).
async fn send(ws: &mut WebSocketStream<TcpStream>, text: String) -> bool {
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
async fn stream_to_page(mut ws: WebSocketStream<TcpStream>, hub: Arc<Hub>, editor: bool) {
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
            incoming = ws.next() => match incoming {
                Some(Ok(Message::Text(text))) => {
                    let reply = if budget.take(std::time::Instant::now()) {
                        hub.from_page(&text, editor)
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
