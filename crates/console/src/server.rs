//! The HTTP and WebSocket server: axum on tokio, bound to 127.0.0.1 only.
//!
//! Every request must carry the console's token (`?token=…`, as the URL
//! printed at start-up does) and a `Host` of this console, or it gets 403:
//! another page in the browser, or a name that resolves to 127.0.0.1, can
//! neither read the panel nor turn a pot. The WebSocket also needs the
//! `Origin` of the console's own page. Per connection, messages are capped
//! in size and rate, requests are answered in the order they came, and a
//! tab that stops reading is closed rather than buffered for.

use std::net::SocketAddr;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Instant;

use axum::extract::ws::{CloseFrame, Message, Utf8Bytes, WebSocket, WebSocketUpgrade};
use axum::extract::{FromRequestParts, Request, State};
use axum::http::{header, HeaderMap, HeaderValue, StatusCode, Uri};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use futures_util::{SinkExt, StreamExt};
use serde_json::json;
use tokio::sync::{broadcast, mpsc, watch};

use crate::machine::{Console, Refused};
use crate::protocol::{
    ClientMsg, Refusal, MAX_CLIENTS, MAX_FRAME_BYTES, MAX_MESSAGE_BYTES, PROTOCOL, RATE_BURST,
    RATE_PER_SECOND,
};

const PAGE: &str = include_str!("../assets/index.html");
const SCRIPT: &str = include_str!("../assets/console.js");
const STYLE: &str = include_str!("../assets/console.css");

/// Replies queued for one tab before it counts as not reading.
const QUEUE: usize = 512;

#[derive(Clone)]
pub struct App {
    pub console: Arc<Console>,
    token: Arc<str>,
    port: u16,
    nonce: Arc<str>,
    page: Arc<str>,
    clients: Arc<AtomicUsize>,
    shutdown: watch::Receiver<bool>,
}

/// A fresh random token, hex: 128 bits from the operating system.
pub fn random_hex(bytes: usize) -> String {
    let mut b = vec![0u8; bytes];
    getrandom::fill(&mut b).expect("the operating system's random source");
    b.iter().map(|x| format!("{x:02x}")).collect()
}

/// Compares without an early exit, so the time taken says nothing about
/// how much of a guessed token was right.
fn same(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

fn query_param<'a>(uri: &'a Uri, key: &str) -> Option<&'a str> {
    uri.query()?.split('&').find_map(|kv| {
        let (k, v) = kv.split_once('=')?;
        (k == key).then_some(v)
    })
}

impl App {
    pub fn new(console: Arc<Console>, port: u16, shutdown: watch::Receiver<bool>) -> App {
        let nonce = random_hex(16);
        let page = PAGE
            .replace("{{NONCE}}", &nonce)
            .replace("/*{{STYLE}}*/", STYLE)
            .replace("/*{{SCRIPT}}*/", SCRIPT)
            .replace("{{PROTOCOL}}", &PROTOCOL.to_string());
        App {
            console,
            token: Arc::from(random_hex(16)),
            port,
            nonce: Arc::from(nonce),
            page: Arc::from(page),
            clients: Arc::new(AtomicUsize::new(0)),
            shutdown,
        }
    }

    pub fn token(&self) -> &str {
        &self.token
    }

    pub fn url(&self) -> String {
        format!("http://127.0.0.1:{}/?token={}", self.port, self.token)
    }

    fn allowed_host(&self, host: &str) -> bool {
        host == format!("127.0.0.1:{}", self.port) || host == format!("localhost:{}", self.port)
    }

    fn allowed_origin(&self, origin: &str) -> bool {
        origin == format!("http://127.0.0.1:{}", self.port)
            || origin == format!("http://localhost:{}", self.port)
    }

    pub fn router(self) -> Router {
        Router::new()
            .route("/", get(page))
            .route("/ws", get(ws))
            .route("/recorder/strip.png", get(strip_png))
            .route("/recorder/xy.png", get(xy_png))
            .layer(middleware::from_fn_with_state(self.clone(), guard))
            .with_state(self)
    }
}

fn refuse(status: StatusCode, why: &str) -> Response {
    (
        status,
        [(header::CONTENT_TYPE, "text/plain; charset=utf-8")],
        format!(
            "{} {}: {why}\n",
            status.as_u16(),
            status.canonical_reason().unwrap_or("")
        ),
    )
        .into_response()
}

/// The token and the Host, on every request.
async fn guard(State(app): State<App>, req: Request, next: Next) -> Response {
    let token_ok =
        query_param(req.uri(), "token").is_some_and(|t| same(t.as_bytes(), app.token.as_bytes()));
    if !token_ok {
        return refuse(
            StatusCode::FORBIDDEN,
            "this console needs the token of the URL `anacomp console` printed when it started",
        );
    }
    let host = req
        .headers()
        .get(header::HOST)
        .and_then(|h| h.to_str().ok())
        .unwrap_or("");
    if !app.allowed_host(host) {
        return refuse(
            StatusCode::FORBIDDEN,
            "the console answers only to 127.0.0.1 and localhost on its own port",
        );
    }
    next.run(req).await
}

async fn page(State(app): State<App>) -> Response {
    let csp = format!(
        "default-src 'none'; script-src 'nonce-{n}'; style-src 'nonce-{n}'; img-src 'self' data:; \
         connect-src ws://127.0.0.1:{p} ws://localhost:{p}; base-uri 'none'; form-action 'none'; frame-ancestors 'none'",
        n = app.nonce,
        p = app.port
    );
    let mut r = (
        [(header::CONTENT_TYPE, "text/html; charset=utf-8")],
        app.page.to_string(),
    )
        .into_response();
    let h = r.headers_mut();
    if let Ok(v) = HeaderValue::from_str(&csp) {
        h.insert(header::CONTENT_SECURITY_POLICY, v);
    }
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    h.insert(
        header::REFERRER_POLICY,
        HeaderValue::from_static("no-referrer"),
    );
    h.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    r
}

fn png_response(r: Result<Vec<u8>, String>) -> Response {
    match r {
        Ok(bytes) => (
            [
                (header::CONTENT_TYPE, "image/png"),
                (header::CACHE_CONTROL, "no-store"),
            ],
            bytes,
        )
            .into_response(),
        Err(m) => refuse(StatusCode::NOT_FOUND, &m),
    }
}

async fn strip_png(State(app): State<App>) -> Response {
    let c = app.console.clone();
    png_response(
        tokio::task::spawn_blocking(move || crate::chart::strip_chart(&c))
            .await
            .unwrap_or_else(|e| Err(e.to_string())),
    )
}

async fn xy_png(State(app): State<App>, uri: Uri) -> Response {
    let n: usize = query_param(&uri, "n")
        .and_then(|v| v.parse().ok())
        .unwrap_or(0);
    let c = app.console.clone();
    png_response(
        tokio::task::spawn_blocking(move || crate::chart::xy_sheet(&c, n))
            .await
            .unwrap_or_else(|e| Err(e.to_string())),
    )
}

/// Counts a connection for as long as it lives.
struct Slot(Arc<AtomicUsize>);

impl Drop for Slot {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::SeqCst);
    }
}

async fn ws(State(app): State<App>, headers: HeaderMap, req: Request) -> Response {
    let origin = headers
        .get(header::ORIGIN)
        .and_then(|h| h.to_str().ok())
        .unwrap_or("");
    if !app.allowed_origin(origin) {
        return refuse(
            StatusCode::FORBIDDEN,
            &format!(
                "a WebSocket to the console must come from its own page (Origin http://127.0.0.1:{}), not {}",
                app.port,
                if origin.is_empty() { "none" } else { origin }
            ),
        );
    }
    let (mut parts, _body) = req.into_parts();
    let upgrade = match WebSocketUpgrade::from_request_parts(&mut parts, &()).await {
        Ok(u) => u,
        Err(e) => return e.into_response(),
    };
    if app.clients.fetch_add(1, Ordering::SeqCst) >= MAX_CLIENTS {
        app.clients.fetch_sub(1, Ordering::SeqCst);
        return refuse(
            StatusCode::SERVICE_UNAVAILABLE,
            &format!("{MAX_CLIENTS} tabs are open on this console already"),
        );
    }
    let slot = Slot(app.clients.clone());
    upgrade
        .max_message_size(MAX_FRAME_BYTES)
        .max_frame_size(MAX_FRAME_BYTES)
        .on_upgrade(move |socket| async move {
            client(socket, app).await;
            drop(slot);
        })
}

/// A per-connection token bucket.
struct Bucket {
    level: f64,
    at: Instant,
}

impl Bucket {
    fn new() -> Self {
        Bucket {
            level: RATE_BURST,
            at: Instant::now(),
        }
    }

    fn take(&mut self) -> bool {
        let now = Instant::now();
        self.level = (self.level + now.duration_since(self.at).as_secs_f64() * RATE_PER_SECOND)
            .min(RATE_BURST);
        self.at = now;
        if self.level >= 1.0 {
            self.level -= 1.0;
            true
        } else {
            false
        }
    }
}

enum Out {
    Text(String),
    Close(u16, String),
}

fn refused(seq: Option<u64>, r: &Refused) -> String {
    json!({"type": "refused", "seq": seq, "code": r.code, "message": r.message}).to_string()
}

fn close(code: u16, reason: &str) -> Message {
    Message::Close(Some(CloseFrame {
        code,
        reason: Utf8Bytes::from(reason),
    }))
}

/// One tab: the `hello`/`welcome` handshake, then a reader (this task) and a
/// writer that merges the replies, events, repetitions and statistics.
async fn client(socket: WebSocket, app: App) {
    let (mut sink, mut stream) = socket.split();
    let console = app.console.clone();
    // The handshake: the first message must be this protocol's hello.
    let first = match tokio::time::timeout(std::time::Duration::from_secs(10), stream.next()).await
    {
        Ok(Some(Ok(Message::Text(t)))) => t,
        _ => {
            let _ = sink.send(close(1002, "expected hello within 10 s")).await;
            return;
        }
    };
    match serde_json::from_str::<ClientMsg>(&first) {
        Ok(ClientMsg::Hello { protocol }) if protocol == PROTOCOL => {}
        other => {
            let why = match other {
                Ok(ClientMsg::Hello { protocol }) => format!(
                    "this console speaks protocol {PROTOCOL}, the page {protocol}: reload the page"
                ),
                _ => format!(
                    "the first message must be {{\"type\":\"hello\",\"protocol\":{PROTOCOL}}}"
                ),
            };
            let r = Refused::new(Refusal::Protocol, why);
            let _ = sink.send(Message::Text(refused(None, &r).into())).await;
            let _ = sink.send(close(1002, "protocol")).await;
            return;
        }
    }
    let (mut frames, mut stats, mut events) = console.subscribe();
    if sink
        .send(Message::Text(console.welcome().into()))
        .await
        .is_err()
    {
        return;
    }
    console.connect();
    frames.mark_changed();
    stats.mark_changed();
    let (tx, mut rx) = mpsc::channel::<Out>(QUEUE);
    let mut shutdown = app.shutdown.clone();
    let writer_console = console.clone();
    let writer = tokio::spawn(async move {
        loop {
            let msg = tokio::select! {
                biased;
                m = rx.recv() => match m {
                    Some(Out::Text(t)) => Message::Text(t.into()),
                    Some(Out::Close(code, why)) => {
                        let _ = sink.send(close(code, &why)).await;
                        break;
                    }
                    None => break,
                },
                _ = shutdown.changed() => {
                    let _ = sink.send(close(1001, "the console is stopping")).await;
                    break;
                }
                e = events.recv() => match e {
                    Ok(t) => Message::Text(Utf8Bytes::from(&*t)),
                    // Events are changes of state: a tab that fell behind gets the whole state.
                    Err(broadcast::error::RecvError::Lagged(_)) => {
                        let st = writer_console.lock();
                        Message::Text(json!({"type": "state", "state": st.view()}).to_string().into())
                    }
                    Err(broadcast::error::RecvError::Closed) => break,
                },
                // The statistics before the frames: a few a second against 60,
                // and the operator is waiting for them after a pot change.
                r = stats.changed() => {
                    if r.is_err() { break; }
                    let f = stats.borrow_and_update().clone();
                    match f { Some(f) => Message::Text(Utf8Bytes::from(&*f)), None => continue }
                }
                r = frames.changed() => {
                    if r.is_err() { break; }
                    let f = frames.borrow_and_update().clone();
                    match f { Some(f) => Message::Text(Utf8Bytes::from(&*f)), None => continue }
                }
            };
            if sink.send(msg).await.is_err() {
                break;
            }
        }
        let _ = sink.close().await;
    });

    let mut bucket = Bucket::new();
    let mut last_seq: Option<u64> = None;
    let mut shutdown = app.shutdown.clone();
    let send = |tx: &mpsc::Sender<Out>, o: Out| -> bool { tx.try_send(o).is_ok() };
    loop {
        let next = tokio::select! {
            m = stream.next() => m,
            _ = shutdown.changed() => {
                let _ = tx.try_send(Out::Close(1001, "the console is stopping".into()));
                break;
            }
        };
        let text = match next {
            Some(Ok(Message::Text(t))) => t,
            Some(Ok(Message::Binary(_))) => {
                let r = Refused::new(Refusal::BadMessage, "messages are JSON text, not binary");
                if !send(&tx, Out::Text(refused(None, &r))) {
                    break;
                }
                continue;
            }
            Some(Ok(Message::Close(_))) | None => break,
            Some(Ok(_)) => continue,
            Some(Err(e)) => {
                // Past the WebSocket layer's own bound: say why before the connection goes.
                let _ = tx.try_send(Out::Close(1009, format!("refused: {e}")));
                break;
            }
        };
        if text.len() > MAX_MESSAGE_BYTES {
            let r = Refused::new(
                Refusal::TooLarge,
                format!(
                    "a message of {} bytes is over the limit of {MAX_MESSAGE_BYTES}",
                    text.len()
                ),
            );
            let _ = tx.try_send(Out::Text(refused(None, &r)));
            let _ = tx.try_send(Out::Close(1009, "message too large".into()));
            break;
        }
        // Every message whose number can be read is answered under it, and
        // numbers must increase: a client can match each reply to its request.
        let seq = serde_json::from_str::<serde_json::Value>(&text)
            .ok()
            .and_then(|v| v.get("seq").and_then(|s| s.as_u64()));
        if let Some(s) = seq {
            if last_seq.is_some_and(|l| s <= l) {
                let r = Refused::new(
                    Refusal::Sequence,
                    format!("seq {s} does not follow {}", last_seq.unwrap_or(0)),
                );
                if !send(&tx, Out::Text(refused(seq, &r))) {
                    break;
                }
                continue;
            }
            last_seq = Some(s);
        }
        if !bucket.take() {
            let r = Refused::new(
                Refusal::RateLimited,
                format!("over {RATE_PER_SECOND} messages a second: this one was not carried out"),
            );
            if !send(&tx, Out::Text(refused(seq, &r))) {
                break;
            }
            continue;
        }
        let msg = match serde_json::from_str::<ClientMsg>(&text) {
            Ok(m) if m.seq().is_some() => m,
            Ok(_) => {
                let r = Refused::new(Refusal::Protocol, "hello is sent once, first");
                if !send(&tx, Out::Text(refused(seq, &r))) {
                    break;
                }
                continue;
            }
            Err(e) => {
                let r = Refused::new(
                    Refusal::BadMessage,
                    format!("not a message of protocol {PROTOCOL}: {e}"),
                );
                if !send(&tx, Out::Text(refused(seq, &r))) {
                    break;
                }
                continue;
            }
        };
        let slow = matches!(msg, ClientMsg::Save { .. } | ClientMsg::Variant { .. });
        let result = if slow {
            let c = console.clone();
            tokio::task::spawn_blocking(move || c.handle(msg))
                .await
                .unwrap_or_else(|e| Err(Refused::new(Refusal::Io, e.to_string())))
        } else {
            console.handle(msg)
        };
        let reply = match result {
            Ok(ack) => {
                let mut v =
                    json!({"type": "ack", "seq": seq, "rep": ack.rep, "settings": ack.settings});
                if let Some(p) = ack.saved {
                    v["saved"] = json!(p);
                }
                if let Some(r) = ack.optimize {
                    v["optimize"] = json!(r);
                }
                v.to_string()
            }
            Err(r) => refused(seq, &r),
        };
        if !send(&tx, Out::Text(reply)) {
            // The tab stopped reading its replies: close it rather than buffer.
            let _ = tx.try_send(Out::Close(1008, "the page stopped reading".into()));
            break;
        }
    }
    console.disconnect();
    drop(tx);
    let _ = writer.await;
}

/// Serves until `shutdown` turns true.
pub async fn serve(
    listener: tokio::net::TcpListener,
    app: App,
    mut shutdown: watch::Receiver<bool>,
) -> std::io::Result<()> {
    let clients = app.clients.clone();
    let router = app.router();
    axum::serve(
        listener,
        router.into_make_service_with_connect_info::<SocketAddr>(),
    )
    .with_graceful_shutdown(async move {
        let _ = shutdown.changed().await;
    })
    .await?;
    // Upgraded connections outlive the HTTP server: give them a moment to
    // send their close frames.
    let t = Instant::now();
    while clients.load(Ordering::SeqCst) > 0 && t.elapsed().as_secs_f64() < 2.0 {
        tokio::time::sleep(std::time::Duration::from_millis(20)).await;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_are_random_hex_and_compared_whole() {
        let a = random_hex(16);
        assert_eq!(a.len(), 32);
        assert!(a.chars().all(|c| c.is_ascii_hexdigit()));
        assert_ne!(a, random_hex(16));
        assert!(same(b"abc", b"abc"));
        assert!(!same(b"abc", b"abd"));
        assert!(!same(b"abc", b"ab"));
    }

    #[test]
    fn the_token_is_read_from_the_query() {
        let u: Uri = "/ws?x=1&token=abc".parse().unwrap();
        assert_eq!(query_param(&u, "token"), Some("abc"));
        let u: Uri = "/".parse().unwrap();
        assert_eq!(query_param(&u, "token"), None);
    }

    #[test]
    fn the_page_has_its_script_and_style_inline() {
        assert!(PAGE.contains("/*{{SCRIPT}}*/") && PAGE.contains("/*{{STYLE}}*/"));
        assert!(PAGE.contains("nonce=\"{{NONCE}}\""));
        // Nothing is fetched from elsewhere.
        for s in [PAGE, SCRIPT, STYLE] {
            assert!(
                !s.contains("http://") && !s.contains("https://"),
                "an outside URL in the page"
            );
        }
    }
}
