//! The operator's console: a local web page at which the machine is
//! operated as it was in the lab. It sits beside the CLI at the end of the
//! pipeline and drives the engine through the public crates only: the
//! patch is loaded and validated (`anacomp-patch`, `anacomp-netlist`), each
//! repetition compiled and run (`anacomp-program`, `anacomp-run`), the live
//! statistics computed by `anacomp-stats` and the recorder's paper drawn by
//! `anacomp-recorder`.
//!
//! The parts (docs/console.md draws them):
//! - [`machine`]: the one shared machine state every tab operates;
//! - [`repop`]: the rep-op engine driver, on its own thread;
//! - [`live`]: the statistics worker, on its own thread;
//! - [`optimise`]: the "optimise" button's search (`anacomp-optimize`), on its own thread;
//! - [`server`]: axum on tokio, the page and the WebSocket;
//! - [`protocol`]: the versioned JSON messages;
//! - [`save`] and [`variants`]: "Save settings" as a text edit of the patch.

pub mod chart;
pub mod live;
pub mod machine;
pub mod optimise;
pub mod panel;
pub mod protocol;
pub mod repop;
pub mod save;
pub mod server;
pub mod variants;

use std::io::Write;
use std::path::PathBuf;

pub use machine::{Console, OpenError, Setup};

/// The console as the command line asks for it.
pub struct Options {
    pub patch: PathBuf,
    pub variant: Option<String>,
    /// `None`: the first free port from [`DEFAULT_PORT`]; `Some(0)`: any free port.
    pub port: Option<u16>,
    pub rate: f64,
    pub input: Option<String>,
    pub outputs: Vec<String>,
    pub intensity: Option<f64>,
}

/// The first port tried when none is given, and how many after it.
pub const DEFAULT_PORT: u16 = 8765;
const PORTS_TRIED: u16 = 10;

/// Target repetitions per second when none is given.
pub const DEFAULT_RATE: f64 = 60.0;

#[derive(Debug, thiserror::Error)]
pub enum ConsoleError {
    #[error(transparent)]
    Open(#[from] OpenError),
    #[error("cannot listen on 127.0.0.1:{port}: {source}{hint}")]
    Bind {
        port: u16,
        source: std::io::Error,
        hint: &'static str,
    },
    #[error("the console's server failed: {0}")]
    Io(#[from] std::io::Error),
}

async fn bind(port: Option<u16>) -> Result<tokio::net::TcpListener, ConsoleError> {
    let try_one = |p: u16| tokio::net::TcpListener::bind(("127.0.0.1", p));
    match port {
        Some(p) => try_one(p).await.map_err(|source| ConsoleError::Bind {
            port: p,
            source,
            hint: "; --port 0 picks a free port",
        }),
        None => {
            let mut last = None;
            for p in DEFAULT_PORT..DEFAULT_PORT + PORTS_TRIED {
                match try_one(p).await {
                    Ok(l) => return Ok(l),
                    Err(e) => last = Some(e),
                }
            }
            Err(ConsoleError::Bind {
                port: DEFAULT_PORT + PORTS_TRIED - 1,
                source: last.expect("tried at least one port"),
                hint:
                    "; every port from 8765 is taken: give --port N, or --port 0 for any free one",
            })
        }
    }
}

/// Opens the console, prints its URL on `out` and serves until Ctrl-C (or
/// SIGTERM); then closes every tab, stops the workers and returns.
pub fn run(opts: Options, out: &mut dyn Write) -> Result<(), ConsoleError> {
    let console = Console::open(Setup {
        patch: opts.patch.clone(),
        variant: opts.variant,
        rate: opts.rate,
        input: opts.input,
        outputs: opts.outputs,
        intensity: opts.intensity,
    })?;
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .thread_name("console-io")
        .build()?;
    let workers = [
        {
            let c = console.clone();
            std::thread::Builder::new()
                .name("rep-op".into())
                .spawn(move || repop::driver(c))?
        },
        {
            let c = console.clone();
            std::thread::Builder::new()
                .name("statistics".into())
                .spawn(move || live::worker(c))?
        },
    ];
    let result = rt.block_on(async {
        let listener = bind(opts.port).await?;
        let port = listener.local_addr()?.port();
        let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
        let app = server::App::new(console.clone(), port, stop_rx.clone());
        let _ = writeln!(out, "anacomp console: {}", console.title());
        let _ = writeln!(out, "  patch {}", opts.patch.display());
        let _ = writeln!(out, "  open {}", app.url());
        let _ = writeln!(
            out,
            "  (listening on 127.0.0.1 only; the token in the URL is required; Ctrl-C stops the console)"
        );
        let _ = out.flush();
        tokio::spawn(async move {
            stop_signal().await;
            let _ = stop_tx.send(true);
        });
        server::serve(listener, app, stop_rx).await?;
        Ok::<(), ConsoleError>(())
    });
    console.shutdown();
    for w in workers {
        let _ = w.join();
    }
    console.join_optimiser();
    rt.shutdown_timeout(std::time::Duration::from_secs(2));
    let _ = writeln!(out, "anacomp console: stopped");
    let _ = out.flush();
    result
}

/// Ctrl-C, or SIGTERM where there is one.
async fn stop_signal() {
    #[cfg(unix)]
    {
        let mut term =
            match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
                Ok(s) => s,
                Err(_) => {
                    let _ = tokio::signal::ctrl_c().await;
                    return;
                }
            };
        tokio::select! {
            _ = tokio::signal::ctrl_c() => {}
            _ = term.recv() => {}
        }
    }
    #[cfg(not(unix))]
    {
        let _ = tokio::signal::ctrl_c().await;
    }
}
