//! Shared by the console's end-to-end tests: `anacomp console` started as
//! the user starts it (a child process, its URL read from its output), a
//! bare HTTP GET, and WebSocket clients that say exactly which Origin they
//! come from.

#![allow(dead_code)]

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use futures_util::{SinkExt, StreamExt};
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::http::HeaderValue;
use tokio_tungstenite::tungstenite::Message;

pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

pub fn anacomp() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_anacomp"));
    c.current_dir(root());
    c
}

/// A running `anacomp console`, stopped with Ctrl-C (SIGINT) when dropped.
pub struct ConsoleProcess {
    child: Child,
    pub port: u16,
    pub token: String,
    pub output: Arc<Mutex<Vec<String>>>,
}

impl ConsoleProcess {
    pub fn start(patch: &Path, extra: &[&str]) -> ConsoleProcess {
        let mut child = anacomp()
            .arg("console")
            .arg(patch)
            .args(["--port", "0"])
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start anacomp console");
        let output = Arc::new(Mutex::new(Vec::new()));
        let (tx, rx) = std::sync::mpsc::channel();
        let stdout = child.stdout.take().unwrap();
        let out = output.clone();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines().map_while(Result::ok) {
                if let Some(url) = line.trim().strip_prefix("open ") {
                    let _ = tx.send(url.to_string());
                }
                out.lock().unwrap().push(line);
            }
        });
        let stderr = child.stderr.take().unwrap();
        let err = output.clone();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                err.lock().unwrap().push(format!("stderr: {line}"));
            }
        });
        let url = match rx.recv_timeout(Duration::from_secs(60)) {
            Ok(u) => u,
            Err(_) => {
                let _ = child.kill();
                panic!(
                    "anacomp console printed no URL within 60 s:\n{}",
                    output.lock().unwrap().join("\n")
                );
            }
        };
        let rest = url
            .strip_prefix("http://127.0.0.1:")
            .expect("the URL is on 127.0.0.1");
        let (port, token) = rest.split_once("/?token=").expect("URL with a token");
        ConsoleProcess {
            child,
            port: port.parse().unwrap(),
            token: token.to_string(),
            output,
        }
    }

    pub fn url(&self) -> String {
        format!("http://127.0.0.1:{}/?token={}", self.port, self.token)
    }

    pub fn origin(&self) -> String {
        format!("http://127.0.0.1:{}", self.port)
    }

    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    pub fn alive(&mut self) -> bool {
        matches!(self.child.try_wait(), Ok(None))
    }

    /// Resident memory of the server, KiB.
    pub fn rss_kib(&self) -> u64 {
        let s = std::fs::read_to_string(format!("/proc/{}/status", self.pid())).unwrap_or_default();
        s.lines()
            .find_map(|l| l.strip_prefix("VmRSS:"))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
            .unwrap_or(0)
    }

    /// Ctrl-C, as at the terminal; waits up to 10 s for the exit.
    pub fn interrupt(&mut self) -> Option<ExitStatus> {
        // SAFETY: sending a signal to our own child process.
        unsafe {
            libc::kill(self.child.id() as i32, libc::SIGINT);
        }
        let t = Instant::now();
        while t.elapsed() < Duration::from_secs(10) {
            if let Ok(Some(s)) = self.child.try_wait() {
                return Some(s);
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        None
    }

    pub fn output_text(&self) -> String {
        self.output.lock().unwrap().join("\n")
    }
}

impl Drop for ConsoleProcess {
    fn drop(&mut self) {
        if self.alive() && self.interrupt().is_none() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// A plain HTTP/1.1 GET on 127.0.0.1: (status, headers and body as text).
pub fn http_get(port: u16, target: &str, headers: &[(&str, &str)]) -> (u16, String) {
    let mut s = TcpStream::connect(("127.0.0.1", port)).expect("connect");
    s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
    let mut req = format!("GET {target} HTTP/1.1\r\nConnection: close\r\n");
    if !headers.iter().any(|(k, _)| k.eq_ignore_ascii_case("host")) {
        req.push_str(&format!("Host: 127.0.0.1:{port}\r\n"));
    }
    for (k, v) in headers {
        req.push_str(&format!("{k}: {v}\r\n"));
    }
    req.push_str("\r\n");
    s.write_all(req.as_bytes()).unwrap();
    let mut buf = Vec::new();
    let _ = s.read_to_end(&mut buf);
    let text = String::from_utf8_lossy(&buf).into_owned();
    let status = text
        .split_whitespace()
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or(0);
    (status, text)
}

pub type Ws =
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

/// A WebSocket to the console with this Origin (None: no Origin header).
pub async fn ws_connect(
    port: u16,
    token: &str,
    origin: Option<&str>,
) -> Result<Ws, tokio_tungstenite::tungstenite::Error> {
    let mut req = format!("ws://127.0.0.1:{port}/ws?token={token}")
        .into_client_request()
        .unwrap();
    if let Some(o) = origin {
        req.headers_mut()
            .insert("Origin", HeaderValue::from_str(o).unwrap());
    }
    tokio_tungstenite::connect_async(req).await.map(|(s, _)| s)
}

pub async fn send(ws: &mut Ws, v: serde_json::Value) {
    ws.send(Message::Text(v.to_string().into())).await.unwrap();
}

/// The next text message that is not a repetition, statistics or event
/// (those stream all the time), within `secs`.
pub async fn next_reply(ws: &mut Ws, secs: u64) -> serde_json::Value {
    let deadline = Instant::now() + Duration::from_secs(secs);
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        let m = tokio::time::timeout(left, ws.next())
            .await
            .expect("a reply in time")
            .expect("the connection is open")
            .expect("a message");
        match m {
            Message::Text(t) => {
                let v: serde_json::Value = serde_json::from_str(&t).unwrap();
                match v["type"].as_str() {
                    Some("rep" | "stats" | "pot" | "state" | "lamps") => continue,
                    _ => return v,
                }
            }
            Message::Close(c) => {
                return serde_json::json!({"type": "close", "code": c.map(|c| u16::from(c.code))})
            }
            _ => continue,
        }
    }
}

/// The reply to request `seq`: replies come in request order, but a frame
/// the test waited for may have overtaken the reply before it, so the
/// replies to earlier requests are skipped here.
pub async fn reply_to(ws: &mut Ws, seq: u64, secs: u64) -> serde_json::Value {
    loop {
        let v = next_reply(ws, secs).await;
        if v["seq"] == seq || v["type"] == "close" {
            return v;
        }
        assert!(
            v["seq"].as_u64().is_some_and(|s| s < seq),
            "a reply out of order while waiting for {seq}: {v}"
        );
    }
}

/// Connects and says hello; returns the socket and the welcome.
pub async fn open(p: &ConsoleProcess) -> (Ws, serde_json::Value) {
    let mut ws = ws_connect(p.port, &p.token, Some(&p.origin()))
        .await
        .expect("WebSocket from the console's own origin");
    send(&mut ws, serde_json::json!({"type": "hello", "protocol": 1})).await;
    let w = next_reply(&mut ws, 20).await;
    assert_eq!(w["type"], "welcome", "{w}");
    (ws, w)
}

/// A copy of a shipped patch in a fresh folder (saves land beside it).
pub fn patch_copy(name: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let to = dir.path().join(name);
    std::fs::copy(root().join("patchboards").join(name), &to).unwrap();
    (dir, to)
}
