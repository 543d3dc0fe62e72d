//! The view's HTTP side on axum (hyper underneath): the page, its script,
//! `state.json`, and the WebSocket at `/ws` that streams frames and takes
//! edits. This file owns the connection limits; [`crate::page`] what one
//! page is sent.

use std::sync::Arc;
use std::time::Duration;

use axum::extract::ws::WebSocketUpgrade;
use axum::extract::{Request, State};
use axum::http::header::{CACHE_CONTROL, CONTENT_TYPE, HOST, ORIGIN};
use axum::http::{HeaderMap, HeaderValue, Method, StatusCode, Uri};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::{Extension, Router};
use hyper_util::rt::{TokioIo, TokioTimer};
use hyper_util::service::TowerToHyperService;
use tokio::io::AsyncWriteExt;
use tokio::net::{TcpListener, TcpStream};

use crate::access::{query_value, Access};
use crate::hub::Hub;
use crate::page;
use crate::slots::{Pool, Slot, Slots, BUSY, KEPT_HEAD_TIMEOUT};

/// The page and its script, shipped in the binary.
const INDEX: &str = include_str!("../assets/index.html");
const SCRIPT: &str = include_str!("../assets/view.js");
/// Largest request head accepted (hyper's read buffer; a larger head is
/// answered 431).
const MAX_HEAD: usize = 16 * 1024;
/// A client that sends no complete request head in this time is dropped.
const HEAD_TIMEOUT: Duration = Duration::from_secs(10);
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
/// A page's read buffer to begin with (it grows to a message of up to
/// [`MAX_PAGE_MESSAGE`] if one comes): pages send little, and the library's
/// default, 128 KB per page, made 200 idle pages cost 27 MB more.
const READ_BUFFER: usize = 4 * 1024;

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
                    () = serve(listener, router(hub, access)) => {}
                    _ = rx => {}
                }
            });
        })?;
    Ok(Stop(Some(tx)))
}

/// What the handlers share.
#[derive(Clone)]
struct App {
    hub: Arc<Hub>,
    access: Arc<Access>,
}

/// The routes, behind the host, origin and method checks.
fn router(hub: Arc<Hub>, access: Arc<Access>) -> Router {
    let app = App { hub, access };
    Router::new()
        .route("/", get(index))
        .route("/index.html", get(index))
        .route("/view.js", get(script))
        .route("/state.json", get(state))
        .route("/ws", get(socket))
        .fallback(not_found)
        .layer(middleware::from_fn_with_state(app.clone(), guard))
        .with_state(app)
}

/// Accepts connections until the listener fails, each on a slot of
/// [`crate::slots`] and served by hyper (HTTP/1.1, one request per
/// connection, a bounded head read in bounded time).
async fn serve(listener: TcpListener, router: Router) {
    let slots = Slots::new();
    loop {
        let Ok((stream, peer)) = listener.accept().await else {
            tokio::time::sleep(Duration::from_millis(50)).await;
            continue;
        };
        let Some(slot) = slots.admit(peer.ip()) else {
            tokio::spawn(busy(stream));
            continue;
        };
        tokio::spawn(connection(stream, router.clone(), slot));
    }
}

/// Tells a connection beyond the cap that the view is busy.
async fn busy(mut stream: TcpStream) {
    let body = BUSY;
    let reply = format!(
        "HTTP/1.1 503 Service Unavailable\r\nContent-Type: text/plain\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    );
    let write = async {
        stream.write_all(reply.as_bytes()).await?;
        stream.shutdown().await
    };
    let _ = tokio::time::timeout(Duration::from_secs(1), write).await;
}

async fn connection(stream: TcpStream, router: Router, slot: Slot) {
    // A client that connects and sends nothing is dropped as one that
    // sends its head too slowly (hyper times the head once it begins).
    // One on a kept slot must be quick: it holds the operator's room.
    let head_timeout = match slot.pool {
        Pool::Reader => HEAD_TIMEOUT,
        Pool::Kept => KEPT_HEAD_TIMEOUT,
    };
    let mut first = [0u8; 1];
    if !matches!(
        tokio::time::timeout(head_timeout, stream.peek(&mut first)).await,
        Ok(Ok(1..))
    ) {
        return;
    }
    let service = TowerToHyperService::new(router.layer(Extension(slot)));
    let served = hyper::server::conn::http1::Builder::new()
        .timer(TokioTimer::new())
        .header_read_timeout(head_timeout)
        .max_buf_size(MAX_HEAD)
        .keep_alive(false)
        .serve_connection(TokioIo::new(stream), service)
        .with_upgrades();
    let _ = served.await;
}

/// Every request: its `Host` must be the view's (no DNS rebinding), a
/// WebSocket's `Origin` the view's own page (no cross-site hijacking) or,
/// without one, the request must carry the token; the method GET; and a
/// request on a kept slot the operator's. Nothing the view serves may be
/// cached.
async fn guard(State(app): State<App>, req: Request, next: Next) -> Response {
    let refusal = refusal(&app.access, &req);
    let mut response = match refusal {
        Some((status, why)) => (status, why).into_response(),
        None => next.run(req).await,
    };
    response
        .headers_mut()
        .insert(CACHE_CONTROL, HeaderValue::from_static("no-store"));
    response
}

/// Why a request is refused, if it is.
fn refusal(access: &Access, req: &Request) -> Option<(StatusCode, &'static str)> {
    let header = |name| req.headers().get(name).and_then(|v| v.to_str().ok());
    let host = header(HOST);
    let given = req.uri().path_and_query().map_or("", |p| p.as_str());
    let operator = access.may_edit(query_value(given, "token"));
    let slot = req.extensions().get::<Slot>();
    if slot.is_some_and(|s| s.pool == Pool::Kept) {
        if !operator {
            return Some((
                StatusCode::SERVICE_UNAVAILABLE,
                "busy: the view's free slots are kept for its operator\n",
            ));
        }
        if let Some(s) = slot {
            s.vouched();
        }
    }
    if !access.host_allowed(host) {
        Some((
            StatusCode::FORBIDDEN,
            "forbidden: the Host is not this view's\n",
        ))
    } else if req.uri().path() == "/ws"
        && !access.origin_allowed(header(ORIGIN), host.unwrap_or(""))
    {
        Some((
            StatusCode::FORBIDDEN,
            "forbidden: a page of another origin\n",
        ))
    } else if req.uri().path() == "/ws" && header(ORIGIN).is_none() && !operator {
        Some((
            StatusCode::FORBIDDEN,
            "forbidden: a WebSocket without an Origin needs the operator's token\n",
        ))
    } else if req.method() != Method::GET && req.method() != Method::HEAD {
        Some((StatusCode::METHOD_NOT_ALLOWED, "only GET\n"))
    } else {
        None
    }
}

fn typed(kind: &'static str, body: impl IntoResponse) -> Response {
    let mut headers = HeaderMap::new();
    headers.insert(CONTENT_TYPE, HeaderValue::from_static(kind));
    (headers, body).into_response()
}

/// The page with its script inline: one request opens it, so the
/// operator's `/?token=...` on a kept slot is the whole page (the script's
/// own request would carry no token).
static PAGE: std::sync::LazyLock<String> =
    std::sync::LazyLock::new(|| INDEX.replace(SCRIPT_TAG, &format!("<script>\n{SCRIPT}</script>")));
/// Where the page names its script.
const SCRIPT_TAG: &str = "<script src=\"view.js\"></script>";

async fn index() -> Response {
    typed("text/html; charset=utf-8", PAGE.as_str())
}

async fn script() -> Response {
    typed("text/javascript; charset=utf-8", SCRIPT)
}

async fn state(State(app): State<App>) -> Response {
    typed("application/json", app.hub.state_json())
}

async fn not_found() -> Response {
    (StatusCode::NOT_FOUND, "not found\n").into_response()
}

/// The WebSocket: an editor is a page that presented the operator's token.
async fn socket(
    State(app): State<App>,
    Extension(slot): Extension<Slot>,
    uri: Uri,
    upgrade: WebSocketUpgrade,
) -> Response {
    let given = uri.path_and_query().map_or("", |p| p.as_str());
    let editor = app.access.may_edit(query_value(given, "token"));
    upgrade
        .read_buffer_size(READ_BUFFER)
        .write_buffer_size(0) // each frame goes out whole, at once
        .max_message_size(MAX_PAGE_MESSAGE)
        .max_frame_size(MAX_PAGE_MESSAGE)
        .max_write_buffer_size(MAX_WRITE_BUFFER)
        .on_upgrade(move |ws| async move {
            page::stream(ws, app.hub, editor).await;
            drop(slot);
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_page_carries_its_script_whole() {
        assert_eq!(INDEX.matches(SCRIPT_TAG).count(), 1);
        assert!(!SCRIPT.contains("</script"), "the script would end early");
        assert!(PAGE.contains(SCRIPT) && !PAGE.contains(SCRIPT_TAG));
    }
}
