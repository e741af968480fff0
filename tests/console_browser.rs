//! The operator's console in a real browser: headless Chromium driven
//! through WebDriver (chromedriver, started and stopped by this test) with
//! fantoccini. On Figure 16 it checks the pot sheet, moves pot 23 and
//! compares the 3σ panel with `anacomp stats`, overloads an amplifier and
//! watches its lamp latch until reset, holds the machine and sees the
//! traces freeze, saves a variant that `anacomp check` accepts, and takes
//! the screenshot docs/figures/console.png.
//!
//! `.ci/run` installs Chromium and chromedriver when they are missing.
//! Without them this test says so on its output and, under CI, fails.

mod console_support;

use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use console_support::*;
use fantoccini::{Client, ClientBuilder, Locator};
use serde_json::{json, Value};

fn find(names: &[&str]) -> Option<PathBuf> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    for dir in std::env::split_paths(&path).chain(["/usr/bin".into(), "/usr/lib/chromium".into()]) {
        for n in names {
            let p = dir.join(n);
            if p.is_file() {
                return Some(p);
            }
        }
    }
    None
}

/// Says why the test cannot run, where a passing test's output is not
/// swallowed; under CI that is a failure, as .ci/run installs the browser.
fn missing(what: &str) {
    use std::io::Write;
    let msg = format!(
        "console_browser: {what} not found: the browser test of the console did NOT run \
         (install Debian's `chromium` and `chromium-driver`; .ci/run does)"
    );
    let _ = writeln!(std::io::stderr(), "{msg}");
    if std::env::var_os("CI").is_some() {
        panic!("{msg}");
    }
}

/// chromedriver on a free port, killed (by its pid) when dropped.
struct Driver {
    child: Child,
    port: u16,
}

impl Driver {
    fn start(bin: &Path) -> Driver {
        let port = TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let child = Command::new(bin)
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("start chromedriver");
        Driver { child, port }
    }
}

impl Drop for Driver {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

async fn session(driver: &Driver, chromium: &Path) -> Client {
    let mut caps = serde_json::Map::new();
    caps.insert(
        "goog:chromeOptions".into(),
        json!({
            "binary": chromium,
            "args": ["--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1640,2000",
                     "--force-device-scale-factor=1", "--hide-scrollbars"],
        }),
    );
    let url = format!("http://127.0.0.1:{}", driver.port);
    let t = Instant::now();
    loop {
        let c = ClientBuilder::new(hyper_util::client::legacy::connect::HttpConnector::new())
            .capabilities(caps.clone())
            .connect(&url)
            .await;
        match c {
            Ok(c) => return c,
            Err(e) if t.elapsed() < Duration::from_secs(30) => {
                let _ = e;
                tokio::time::sleep(Duration::from_millis(200)).await;
            }
            Err(e) => panic!("no WebDriver session from chromedriver: {e}"),
        }
    }
}

async fn js(c: &Client, script: &str) -> Value {
    c.execute(script, vec![]).await.expect(script)
}

/// Polls `script` until it returns something truthy (or fails after `secs`).
async fn until(c: &Client, secs: u64, what: &str, script: &str) -> Value {
    let t = Instant::now();
    loop {
        let v = js(c, script).await;
        let truthy = match &v {
            Value::Null => false,
            Value::Bool(b) => *b,
            Value::Number(n) => n.as_f64() != Some(0.0),
            Value::String(s) => !s.is_empty(),
            _ => true,
        };
        if truthy {
            return v;
        }
        if t.elapsed() > Duration::from_secs(secs) {
            panic!("waited {secs} s for {what}; last {v}");
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

async fn set_pot_by_typing(c: &Client, pot: &str, value: &str) -> u64 {
    let input = c
        .find(Locator::Css(&format!(
            "#pots tr[data-pot='{pot}'] input.setting"
        )))
        .await
        .unwrap();
    input.clear().await.unwrap();
    input.send_keys(&format!("{value}\u{E007}")).await.unwrap(); // Enter
    let script = format!(
        "const r = document.querySelector(\"#pots tr[data-pot='{pot}']\"); \
         const p = window.anacomp.panel.pots.findIndex(x => x.id === '{pot}'); \
         return window.anacomp.state.settings[p] === {value} && !window.anacomp.pending.size ? Number(r.dataset.settings) : 0;"
    );
    until(c, 20, &format!("the ack of {pot} = {value}"), &script)
        .await
        .as_u64()
        .unwrap()
}

/// The panel's 3σ of each output once the statistics include settings `v`.
async fn three_sigma_at(c: &Client, v: u64) -> (String, Vec<(String, f64)>) {
    let script = format!(
        "const t = document.querySelector('#stats'); \
         if (Number(t.dataset.settings) < {v}) return null; \
         const rows = [...t.querySelectorAll('tbody tr')].map(r => [r.dataset.output, Number(r.dataset.threeSigma)]); \
         return rows.length && rows.every(r => r[1] > 0) ? [t.dataset.estimator, rows] : null;"
    );
    let r = until(c, 60, "the statistics of the new setting", &script).await;
    let est = r[0].as_str().unwrap().to_string();
    let rows = r[1]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| (x[0].as_str().unwrap().to_string(), x[1].as_f64().unwrap()))
        .collect();
    (est, rows)
}

fn stats_cli(patch: &Path, method: &str) -> Vec<(String, f64)> {
    let o = anacomp()
        .arg("stats")
        .arg(patch)
        .args(["--input", "I", "--output", "Yd", "--output", "BM"])
        .args([
            "--intensity",
            "3.141592653589793",
            "--method",
            method,
            "--json",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    v["results"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            (
                r["output"].as_str().unwrap().to_string(),
                r["three_sigma"].as_f64().unwrap(),
            )
        })
        .collect()
}

/// The patch text with one pot's setting replaced (found under its id).
fn with_setting(text: &str, pot: &str, old: &str, new: &str) -> String {
    let at = text.find(&format!("  - id: {pot}\n")).unwrap();
    let s = at + text[at..].find(&format!("setting: {old}")).unwrap();
    format!("{}setting: {new}{}", &text[..s], &text[s + 9 + old.len()..])
}

async fn scope_png(c: &Client) -> String {
    js(c, "return document.getElementById('scope').toDataURL();")
        .await
        .as_str()
        .unwrap()
        .to_string()
}

async fn rep_no(c: &Client) -> u64 {
    js(c, "return window.anacomp.rep ? window.anacomp.rep.rep : 0;")
        .await
        .as_u64()
        .unwrap()
}

#[test]
fn the_console_works_in_chromium() {
    let (Some(chromium), Some(chromedriver)) = (
        find(&["chromium", "chromium-browser", "google-chrome"]),
        find(&["chromedriver"]),
    ) else {
        missing("chromium or chromedriver");
        return;
    };
    let (dir, patch) = patch_copy("er1193-fig16.yaml");
    let original = std::fs::read_to_string(&patch).unwrap();
    let file = anacomp_patch::load_str("p.yaml", &original).unwrap().file;
    let pots: Vec<(String, Option<u32>)> = file
        .elements
        .value
        .iter()
        .filter(|e| e.value.kind.value == "pot")
        .map(|e| {
            (
                e.value.id.value.clone(),
                e.value.number.as_ref().map(|n| n.value),
            )
        })
        .collect();
    let console = ConsoleProcess::start(&patch, &[]);
    let driver = Driver::start(&chromedriver);
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    rt.block_on(async {
        let c = session(&driver, &chromium).await;
        // Whatever happens, the browser is closed before chromedriver is stopped.
        let body = std::panic::AssertUnwindSafe(async {
        c.goto(&console.url()).await.unwrap();

        // Every pot of the sheet, with its number.
        until(&c, 30, "the pot sheet", &format!(
            "return document.querySelectorAll('#pots tbody tr').length === {};", pots.len()
        )).await;
        let shown = js(&c, "return [...document.querySelectorAll('#pots tbody tr')].map(r => [r.dataset.pot, r.querySelector('td.num').textContent, r.querySelector('input.setting').value]);").await;
        let shown = shown.as_array().unwrap();
        for (id, number) in &pots {
            let row = shown.iter().find(|r| r[0] == *id).unwrap_or_else(|| panic!("pot {id} is not on the sheet"));
            let want = number.map(|n| n.to_string()).unwrap_or_default();
            assert_eq!(row[1].as_str().unwrap(), want, "pot {id}'s number");
        }
        assert!(pots.iter().any(|(id, n)| id == "P23" && *n == Some(23)));

        // Rep-op runs; the first statistics arrive.
        until(&c, 30, "repetitions", "return window.anacomp.rep && window.anacomp.rep.rep > 3;").await;
        three_sigma_at(&c, 1).await;

        // Pot 23: the fine and coarse steps, then an exact typed setting.
        let step = |sel: &'static str| {
            let c = c.clone();
            async move {
                c.find(Locator::Css(&format!("#pots tr[data-pot='P23'] button[data-step='{sel}']")))
                    .await
                    .unwrap()
                    .click()
                    .await
                    .unwrap();
            }
        };
        step("0.0001").await;
        until(&c, 10, "a fine step", "return document.querySelector(\"#pots tr[data-pot='P23'] input.setting\").value === '0.5141';").await;
        step("-0.01").await;
        until(&c, 10, "a coarse step", "return document.querySelector(\"#pots tr[data-pot='P23'] input.setting\").value === '0.5041';").await;
        let v = set_pot_by_typing(&c, "P23", "0.45").await;
        let (estimator, panel) = three_sigma_at(&c, v).await;
        let moved = dir.path().join("p23.yaml");
        std::fs::write(&moved, with_setting(&original, "P23", "0.514", "0.45")).unwrap();
        let cli = stats_cli(&moved, &estimator);
        assert_eq!(panel.len(), 2, "{panel:?}");
        for ((po, ps), (co, cs)) in panel.iter().zip(&cli) {
            assert_eq!(po, co);
            let rel = (ps - cs).abs() / cs.abs();
            assert!(rel <= 1e-6, "3σ {po}: panel {ps} against `anacomp stats` {cs} (rel {rel:e}, tol 1e-6)");
        }
        let nominal = stats_cli(&patch, &estimator);
        assert!((nominal[1].1 - cli[1].1).abs() > 1e-6 * nominal[1].1, "pot 23 moves 3σ BM");

        // An overload: pot 6 at 0.6 (10 × its nominal 0.06) drives Ẏ past
        // reference; the lamp latches.
        let lamp = "return document.querySelector(\"#lamps [data-element='Yd']\").classList.contains('lit');";
        assert_eq!(js(&c, lamp).await, json!(false), "Yd is not overloaded at the nominal settings");
        let v = set_pot_by_typing(&c, "P6", "0.6").await;
        until(&c, 20, "the Yd lamp", lamp).await;
        let v2 = set_pot_by_typing(&c, "P6", "0.06").await;
        assert!(v2 > v);
        // Repetitions without the overload, and the lamp stays lit.
        until(&c, 20, "a repetition at the nominal P6", &format!(
            "const r = window.anacomp.rep; return r && r.settings >= {v2} && r.overloads.length === 0 && r.rep;"
        )).await;
        let r0 = rep_no(&c).await;
        until(&c, 20, "more repetitions", &format!("return window.anacomp.rep.rep > {r0} + 5;")).await;
        assert_eq!(js(&c, lamp).await, json!(true), "the lamp latches until it is reset");
        c.find(Locator::Css("#btn-reset-lamps")).await.unwrap().click().await.unwrap();
        until(&c, 10, "the lamp going out", &lamp.replace("return ", "return !")).await;
        let r0 = rep_no(&c).await;
        until(&c, 20, "more repetitions", &format!("return window.anacomp.rep.rep > {r0} + 5;")).await;
        assert_eq!(js(&c, lamp).await, json!(false), "reset, and it stays out");

        // HOLD: the traces freeze, even when a pot moves; OP brings them back.
        c.find(Locator::Css("#btn-hold")).await.unwrap().click().await.unwrap();
        until(&c, 10, "the HOLD lamp", "return document.getElementById('mode-lamp').textContent === 'HOLD';").await;
        tokio::time::sleep(Duration::from_millis(300)).await;
        let (held_rep, held_png) = (rep_no(&c).await, scope_png(&c).await);
        set_pot_by_typing(&c, "P23", "0.3").await;
        tokio::time::sleep(Duration::from_millis(1500)).await;
        assert_eq!(rep_no(&c).await, held_rep, "no repetition in HOLD");
        assert_eq!(scope_png(&c).await, held_png, "the traces are frozen in HOLD");
        c.find(Locator::Css("#btn-op")).await.unwrap().click().await.unwrap();
        until(&c, 20, "repetitions again", &format!("return window.anacomp.rep.rep > {held_rep} + 3;")).await;
        assert_ne!(scope_png(&c).await, held_png, "in OP the new pot setting shows");

        // A single run, its strip chart, then the screenshot of the panel.
        set_pot_by_typing(&c, "P23", "0.45").await;
        for v in ["0.40", "0.35", "0.5", "0.55", "0.514"] {
            let s = set_pot_by_typing(&c, "P23", v).await;
            three_sigma_at(&c, s).await;
        }
        c.find(Locator::Css("#btn-single")).await.unwrap().click().await.unwrap();
        until(&c, 30, "the strip chart", "const i = document.getElementById('strip'); return i && i.complete && i.naturalWidth > 0;").await;
        until(&c, 10, "HOLD after the single run", "return document.getElementById('mode-lamp').textContent === 'HOLD';").await;
        js(&c, "window.scrollTo(0, 0); return 1;").await;
        tokio::time::sleep(Duration::from_millis(300)).await;
        let png = c.screenshot().await.unwrap();
        assert!(png.starts_with(b"\x89PNG"), "a PNG screenshot");
        let figures = root().join("docs/figures");
        let tmp = figures.join(format!(".console.png.{}.tmp", std::process::id()));
        std::fs::write(&tmp, &png).unwrap();
        std::fs::rename(&tmp, figures.join("console.png")).unwrap();

        // Save the settings as a variant; `anacomp check` accepts the new file.
        set_pot_by_typing(&c, "P23", "0.45").await;
        c.find(Locator::Css("#save-name")).await.unwrap().send_keys("p23-045").await.unwrap();
        c.find(Locator::Css("#save-description")).await.unwrap().send_keys("g2 lowered: pot 23 at 0.45").await.unwrap();
        c.find(Locator::Css("#btn-save-new")).await.unwrap().click().await.unwrap();
        let saved = until(&c, 20, "the save", "return document.getElementById('save-status').dataset.saved || null;").await;
        let saved = PathBuf::from(saved.as_str().unwrap());
        assert_eq!(saved, dir.path().join("er1193-fig16-p23-045.yaml"));
        let o = anacomp().arg("check").arg(&saved).output().unwrap();
        assert!(o.status.success(), "anacomp check on the saved variant:\n{}{}",
            String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
        let text = std::fs::read_to_string(&saved).unwrap();
        for line in original.lines().filter(|l| l.trim_start().starts_with('#')) {
            assert!(text.contains(line), "a comment of the original is lost: {line}");
        }
        assert!(text.starts_with("# Settings `p23-045`, saved by the anacomp console from er1193-fig16.yaml:\n#   g2 lowered: pot 23 at 0.45\n#   P23: 0.514 -> 0.45\n"), "{}", &text[..300]);
        assert_eq!(stats_cli(&saved, &estimator), cli, "the saved file holds the panel's settings");
        assert_eq!(std::fs::read_to_string(&patch).unwrap(), original, "the original is untouched");
        // Saving under the same name again is refused: nothing is overwritten.
        c.find(Locator::Css("#btn-save-new")).await.unwrap().click().await.unwrap();
        until(&c, 20, "the refusal", "return document.getElementById('message').textContent.includes('exists already');").await;

        // Into the original: only after the confirmation.
        c.find(Locator::Css("#btn-save-original")).await.unwrap().click().await.unwrap();
        let alert = c.get_alert_text().await.unwrap();
        assert!(alert.contains("er1193-fig16.yaml itself"), "{alert}");
        c.accept_alert().await.unwrap();
        until(&c, 20, "the save into the original", &format!(
            "return document.getElementById('save-status').dataset.saved === {:?};", patch.display().to_string()
        )).await;
        let o = anacomp().arg("check").arg(&patch).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert_eq!(std::fs::read_to_string(&patch).unwrap(), text, "the original now holds the same text");

        // Optimise over pots 18 and 23 (a few dozen evaluations): the path is
        // drawn as it comes, the optimum reported, and Apply puts it on the pots.
        let over = c.find(Locator::Css("#opt-over")).await.unwrap();
        over.clear().await.unwrap();
        over.send_keys("P18,P23").await.unwrap();
        c.find(Locator::Css("#opt-unstable")).await.unwrap().click().await.unwrap();
        c.find(Locator::Css("#btn-optimise")).await.unwrap().click().await.unwrap();
        until(&c, 60, "the optimum", "return document.getElementById('opt-status').dataset.state === 'done';").await;
        let n = js(&c, "return window.anacomp.opt.points.length;").await;
        assert!(n.as_u64().unwrap() >= 3, "the path: {n}");
        let status = js(&c, "return document.getElementById('opt-status').textContent;").await;
        assert!(status.as_str().unwrap().contains("optimum 3σ BM"), "{status}");
        let x = js(&c, "return JSON.parse(document.getElementById('opt-status').dataset.optimum)[1];").await;
        // The panel with its path, for docs/console.md.
        let panel = c.find(Locator::Css("#optimise-panel")).await.unwrap();
        let png = panel.screenshot().await.unwrap();
        assert!(png.starts_with(b"\x89PNG"), "a PNG of the Optimise panel");
        let tmp = figures.join(format!(".console-optimise.png.{}.tmp", std::process::id()));
        std::fs::write(&tmp, &png).unwrap();
        std::fs::rename(&tmp, figures.join("console-optimise.png")).unwrap();
        c.find(Locator::Css("#btn-opt-apply")).await.unwrap().click().await.unwrap();
        until(&c, 20, "the optimum on pot 23", &format!(
            "const v = window.anacomp; return v.state.settings[v.panel.pots.findIndex((p) => p.id === 'P23')] === {x};"
        )).await;

        });
        let result = futures_util::FutureExt::catch_unwind(body).await;
        let _ = c.clone().close().await;
        if let Err(p) = result {
            std::panic::resume_unwind(p);
        }
    });
    drop(driver);
    drop(console);
}
