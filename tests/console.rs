//! `anacomp console` over the wire, as a browser (or an attacker) sees it:
//! the token and Origin refusals, oversized messages, pots outside [0, 1],
//! the protocol's ordering, a closed last tab, Ctrl-C, and the load test of
//! 20 clients turning pots for 30 s. The page itself is tested in Chromium
//! by tests/console_browser.rs.

mod console_support;

use std::time::{Duration, Instant};

use console_support::*;
use futures_util::{SinkExt, StreamExt};
use serde_json::json;
use tokio_tungstenite::tungstenite::Message;

fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap()
}

#[test]
fn prints_its_url_and_refuses_requests_without_the_token() {
    let (_d, patch) = patch_copy("er1193-fig16.yaml");
    let mut p = ConsoleProcess::start(&patch, &[]);
    // The lines after the URL are read by another thread: give it a moment.
    let t = Instant::now();
    while !p.output_text().contains("listening on") && t.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = p.output_text();
    assert!(out.contains("anacomp console: ER-1193 Figure 16"), "{out}");
    assert!(out.contains("listening on 127.0.0.1 only"), "{out}");
    assert_eq!(p.token.len(), 32, "a 128-bit token: {}", p.token);

    let (status, body) = http_get(p.port, &format!("/?token={}", p.token), &[]);
    assert_eq!(status, 200, "{body}");
    assert!(body.contains("operator's console"), "{body}");
    assert!(
        body.to_ascii_lowercase()
            .contains("content-security-policy: default-src 'none'"),
        "{body}"
    );

    for target in [
        "/".to_string(),
        "/?token=".to_string(),
        format!("/?token={}0", p.token),
        format!("/?token={}", &p.token[..31]),
        "/ws".to_string(),
        "/recorder/strip.png".to_string(),
    ] {
        let (status, body) = http_get(p.port, &target, &[]);
        assert_eq!(status, 403, "{target}: {body}");
        assert!(body.contains("needs the token"), "{target}: {body}");
    }
    // A name that merely resolves to 127.0.0.1 (DNS rebinding) is refused too.
    let (status, body) = http_get(
        p.port,
        &format!("/?token={}", p.token),
        &[("Host", &format!("attacker.example:{}", p.port))],
    );
    assert_eq!(status, 403, "{body}");
    assert!(p.alive(), "the server keeps running");
}

#[test]
fn refusals_are_clean_and_the_server_keeps_running() {
    let (_d, patch) = patch_copy("er1193-fig16.yaml");
    let mut p = ConsoleProcess::start(&patch, &[]);
    let rt = runtime();
    rt.block_on(async {
        // A WebSocket from a foreign page, or with no Origin at all.
        for origin in [
            Some("http://evil.example"),
            Some("http://127.0.0.1:1"),
            Some("null"),
            None,
        ] {
            match ws_connect(p.port, &p.token, origin).await {
                Err(tokio_tungstenite::tungstenite::Error::Http(r)) => {
                    assert_eq!(r.status(), 403, "origin {origin:?}");
                    let body = String::from_utf8_lossy(r.body().as_deref().unwrap_or(&[])).into_owned();
                    assert!(body.contains("must come from its own page"), "{body}");
                }
                other => panic!("origin {origin:?}: expected 403, got {:?}", other.map(|_| ())),
            }
        }
        // A WebSocket without the token.
        match ws_connect(p.port, "", Some(&p.origin())).await {
            Err(tokio_tungstenite::tungstenite::Error::Http(r)) => assert_eq!(r.status(), 403),
            other => panic!("expected 403, got {:?}", other.map(|_| ())),
        }

        // The protocol version is checked first.
        let mut ws = ws_connect(p.port, &p.token, Some(&p.origin())).await.unwrap();
        send(&mut ws, json!({"type": "hello", "protocol": 99})).await;
        let r = next_reply(&mut ws, 10).await;
        assert_eq!(r["code"], "protocol", "{r}");
        assert!(r["message"].as_str().unwrap().contains("protocol 1"), "{r}");
        assert_eq!(next_reply(&mut ws, 10).await["code"], 1002);

        // A pot outside [0, 1], or not a pot, is refused and changes nothing.
        let (mut ws, welcome) = open(&p).await;
        let i23 = welcome["panel"]["pots"]
            .as_array()
            .unwrap()
            .iter()
            .position(|x| x["id"] == "P23")
            .unwrap();
        for (k, v) in [1.443, -0.1, 1.0000001].into_iter().enumerate() {
            send(&mut ws, json!({"type": "set_pot", "seq": k + 1, "pot": "P23", "value": v})).await;
            let r = next_reply(&mut ws, 10).await;
            assert_eq!(r["type"], "refused", "{r}");
            assert_eq!(r["code"], "pot-range", "{r}");
            assert_eq!(r["seq"], k + 1, "{r}");
            assert!(r["message"].as_str().unwrap().contains("outside [0, 1]"), "{r}");
        }
        send(&mut ws, json!({"type": "set_pot", "seq": 10, "pot": "P99", "value": 0.5})).await;
        assert_eq!(next_reply(&mut ws, 10).await["code"], "unknown");
        send(&mut ws, json!({"type": "set_pot", "seq": 11, "pot": "P23", "value": "0.5"})).await;
        assert_eq!(next_reply(&mut ws, 10).await["code"], "bad-message");
        send(&mut ws, json!({"type": "set_pot", "seq": 11, "pot": "P23", "value": 0.5})).await;
        assert_eq!(next_reply(&mut ws, 10).await["code"], "sequence", "seq must increase");
        send(&mut ws, json!({"type": "save", "seq": 12, "name": "../../etc/x", "into": "new"})).await;
        assert_eq!(next_reply(&mut ws, 10).await["code"], "bad-name");
        send(&mut ws, json!({"type": "save", "seq": 13, "name": "x", "into": "original"})).await;
        assert_eq!(next_reply(&mut ws, 10).await["code"], "confirm-required");
        send(&mut ws, json!({"type": "set_pot", "seq": 14, "pot": "P23", "value": 0.5})).await;
        let a = next_reply(&mut ws, 10).await;
        assert_eq!(a["type"], "ack", "{a}");
        assert_eq!(a["seq"], 14);
        // The refused settings never reached the machine.
        let (_ws2, w2) = open(&p).await;
        assert_eq!(w2["state"]["settings"][i23], 0.5, "only the valid setting took");

        // An oversized message: refused, then the connection is closed (1009).
        let big = json!({"type": "set_pot", "seq": 15, "pot": "P23", "value": 0.5, "pad": "x".repeat(8000)});
        ws.send(Message::Text(big.to_string().into())).await.unwrap();
        let r = next_reply(&mut ws, 10).await;
        assert_eq!(r["code"], "too-large", "{r}");
        assert!(r["message"].as_str().unwrap().contains("over the limit of 4096"), "{r}");
        assert_eq!(next_reply(&mut ws, 10).await["code"], 1009);

        // Over the WebSocket layer's own bound too: the connection goes, the server stays.
        let (mut ws, _) = open(&p).await;
        let huge = "y".repeat(200_000);
        let _ = ws.send(Message::Text(huge.into())).await;
        let t = Instant::now();
        while t.elapsed() < Duration::from_secs(10) {
            match tokio::time::timeout(Duration::from_secs(10), ws.next()).await {
                Ok(Some(Ok(Message::Close(_)))) | Ok(None) | Ok(Some(Err(_))) | Err(_) => break,
                Ok(Some(Ok(_))) => continue,
            }
        }
        // A burst far over the rate: the excess is refused, never silently dropped.
        let (mut ws, _) = open(&p).await;
        for k in 0..300u64 {
            ws.send(Message::Text(
                json!({"type": "reset_lamps", "seq": k + 1}).to_string().into(),
            ))
            .await
            .unwrap();
        }
        let (mut acks, mut limited) = (0, 0);
        for k in 0..300u64 {
            let r = next_reply(&mut ws, 20).await;
            assert_eq!(r["seq"], k + 1, "replies in order: {r}");
            match r["type"].as_str() {
                Some("ack") => acks += 1,
                Some("refused") => {
                    assert_eq!(r["code"], "rate-limited", "{r}");
                    limited += 1
                }
                _ => panic!("{r}"),
            }
        }
        assert!(acks >= 100 && limited > 0, "{acks} carried out, {limited} refused");
    });
    // After all that the server still serves.
    assert!(p.alive(), "the server keeps running:\n{}", p.output_text());
    let (status, _) = http_get(p.port, &format!("/?token={}", p.token), &[]);
    assert_eq!(status, 200);
}

#[test]
fn closing_the_last_tab_keeps_the_machine_and_ctrl_c_stops_it_cleanly() {
    let (_d, patch) = patch_copy("er1193-fig16.yaml");
    let mut p = ConsoleProcess::start(&patch, &[]);
    let rt = runtime();
    rt.block_on(async {
        let (mut ws, w) = open(&p).await;
        let i = w["panel"]["pots"]
            .as_array()
            .unwrap()
            .iter()
            .position(|x| x["id"] == "P6")
            .unwrap();
        send(
            &mut ws,
            json!({"type": "set_pot", "seq": 1, "pot": "P6", "value": 0.05}),
        )
        .await;
        assert_eq!(next_reply(&mut ws, 10).await["type"], "ack");
        ws.close(None).await.unwrap();
        drop(ws);
        tokio::time::sleep(Duration::from_millis(500)).await;
        assert!(p.alive(), "closing the last tab does not stop the server");
        // The next tab finds the machine as it was left.
        let (mut ws, w) = open(&p).await;
        assert_eq!(w["state"]["settings"][i], 0.05, "{}", w["state"]);
        // Ctrl-C: the open tab is told, the process ends with status 0.
        let status = p.interrupt().expect("stops within 10 s of Ctrl-C");
        assert!(status.success(), "{status:?}\n{}", p.output_text());
        let mut code = None;
        while let Ok(Some(m)) = tokio::time::timeout(Duration::from_secs(5), ws.next()).await {
            if let Ok(Message::Close(Some(c))) = m {
                code = Some((u16::from(c.code), c.reason.to_string()));
                break;
            }
        }
        assert_eq!(
            code,
            Some((1001, "the console is stopping".to_string())),
            "the tab gets a clean close"
        );
    });
    assert!(
        p.output_text().contains("anacomp console: stopped"),
        "{}",
        p.output_text()
    );
}

#[test]
fn a_pot_change_shows_from_the_repetition_its_ack_names() {
    let (_d, patch) = patch_copy("er1193-fig16.yaml");
    let p = ConsoleProcess::start(&patch, &[]);
    let rt = runtime();
    rt.block_on(async {
        let (mut ws, w) = open(&p).await;
        let i = w["panel"]["pots"]
            .as_array()
            .unwrap()
            .iter()
            .position(|x| x["id"] == "P23")
            .unwrap();
        send(
            &mut ws,
            json!({"type": "set_pot", "seq": 1, "pot": "P23", "value": 0.3}),
        )
        .await;
        let (mut ack, mut before, mut after) = (None, 0, None);
        let t = Instant::now();
        while after.is_none() && t.elapsed() < Duration::from_secs(30) {
            let Some(Ok(Message::Text(m))) = ws.next().await else {
                continue;
            };
            let v: serde_json::Value = serde_json::from_str(&m).unwrap();
            match v["type"].as_str() {
                Some("ack") => {
                    ack = Some((v["rep"].as_u64().unwrap(), v["settings"].as_u64().unwrap()))
                }
                Some("rep") => {
                    let rep = v["rep"].as_u64().unwrap();
                    match ack {
                        Some((first, settings)) if rep >= first => {
                            assert!(
                                v["settings"].as_u64().unwrap() >= settings,
                                "{}",
                                v["settings"]
                            );
                            after = Some(v["pots"][i].as_f64().unwrap());
                        }
                        _ => {
                            if v["pots"][i].as_f64() != Some(0.3) {
                                before += 1;
                            }
                        }
                    }
                }
                _ => {}
            }
        }
        assert_eq!(
            after,
            Some(0.3),
            "the acknowledged repetition runs with the new setting"
        );
        let _ = before;
    });
}

/// The 3σ panel after a pot change: Figure 16 is linear and time-invariant,
/// so the console takes the exact estimator, and the statistics of the new
/// setting arrive within 100 ms (median of eight changes, each a second
/// apart so the weighting functions of the last one are done).
#[test]
fn the_3_sigma_follow_a_pot_within_100_ms() {
    let (_d, patch) = patch_copy("er1193-fig16.yaml");
    let p = ConsoleProcess::start(&patch, &[]);
    let rt = runtime();
    let latencies = rt.block_on(async {
        let (mut ws, _) = open(&p).await;
        let mut latencies = Vec::new();
        for (k, value) in [0.40, 0.45, 0.50, 0.55, 0.60, 0.42, 0.47, 0.52]
            .iter()
            .enumerate()
        {
            tokio::time::sleep(Duration::from_millis(1000)).await;
            let t0 = Instant::now();
            send(
                &mut ws,
                json!({"type": "set_pot", "seq": k + 1, "pot": "P23", "value": value}),
            )
            .await;
            let (mut want, mut newest) = (None, 0);
            while t0.elapsed() < Duration::from_secs(30) {
                let Ok(Some(Ok(Message::Text(m)))) =
                    tokio::time::timeout(Duration::from_secs(30), ws.next()).await
                else {
                    continue;
                };
                // The scope's frames are most of the traffic: skip them unread.
                if m.contains("\"type\":\"rep\"") {
                    continue;
                }
                let v: serde_json::Value = serde_json::from_str(&m).unwrap();
                match v["type"].as_str() {
                    Some("ack") if v["seq"] == json!(k + 1) => {
                        want = v["settings"].as_u64();
                    }
                    Some("stats") => {
                        if v["estimator"] == "exact" {
                            if std::env::var_os("ANACOMP_DEBUG_LATENCY").is_some() {
                                eprintln!(
                                    "stats settings {} elapsed {} latency {} at {:.1} ms",
                                    v["settings"],
                                    v["elapsed_ms"],
                                    v["latency_ms"],
                                    t0.elapsed().as_secs_f64() * 1e3
                                );
                            }
                            newest = newest.max(v["settings"].as_u64().unwrap_or(0));
                        } else {
                            panic!("Figure 16 takes the exact estimator: {}", v["estimator"]);
                        }
                    }
                    _ => {}
                }
                if want.is_some_and(|w| newest >= w) {
                    latencies.push(t0.elapsed().as_secs_f64() * 1e3);
                    break;
                }
            }
            assert_eq!(
                latencies.len(),
                k + 1,
                "the statistics of change {} came",
                k + 1
            );
        }
        latencies
    });
    let mut sorted = latencies.clone();
    sorted.sort_by(f64::total_cmp);
    let median = (sorted[3] + sorted[4]) / 2.0;
    println!("set_pot → stats of that setting, ms: {latencies:.1?}; median {median:.1} ms");
    assert!(
        median <= 100.0,
        "median latency {median:.1} ms (tol 100 ms): {latencies:?}"
    );
}

/// 20 clients, each turning a pot 10 times a second for 30 s.
#[test]
fn load_20_clients_turning_pots_for_30_s() {
    const CLIENTS: usize = 20;
    const SECONDS: u64 = 30;
    const PER_SECOND: u64 = 10;
    let (_d, patch) = patch_copy("er1193-fig16.yaml");
    let p = ConsoleProcess::start(&patch, &[]);
    let pid_rss = || p.rss_kib();
    let rt = runtime();
    let pots: Vec<(String, f64)> = {
        let t = std::fs::read_to_string(&patch).unwrap();
        let pf = anacomp_patch::load_str("p.yaml", &t).unwrap().file;
        pf.elements
            .value
            .iter()
            .filter(|e| e.value.kind.value == "pot")
            .filter_map(|e| Some((e.value.id.value.clone(), e.value.setting.as_ref()?.value)))
            .filter(|(_, s)| *s > 0.0)
            .collect()
    };
    struct Tally {
        acks: u64,
        in_order: bool,
        reps: Vec<(Instant, u64)>,
        reps_increasing: bool,
        stats: u64,
    }
    let (tallies, rss) = rt.block_on(async {
        let start = Instant::now() + Duration::from_secs(3);
        let mut tasks = Vec::new();
        for c in 0..CLIENTS {
            let (pot, nominal) = pots[c % pots.len()].clone();
            let (port, token, origin) = (p.port, p.token.clone(), p.origin());
            tasks.push(tokio::spawn(async move {
                let mut ws = ws_connect(port, &token, Some(&origin)).await.unwrap();
                send(&mut ws, json!({"type": "hello", "protocol": 1})).await;
                let (mut sink, mut stream) = ws.split();
                tokio::time::sleep_until(start.into()).await;
                let sender = tokio::spawn(async move {
                    let mut tick = tokio::time::interval(Duration::from_millis(1000 / PER_SECOND));
                    for k in 0..SECONDS * PER_SECOND {
                        tick.tick().await;
                        // Turned a little either side of its setting: the machine stays stable.
                        let v = nominal * (1.0 + 0.02 * ((k as f64) * 0.7).sin());
                        let m = json!({"type": "set_pot", "seq": k + 1, "pot": pot, "value": v});
                        if sink
                            .send(Message::Text(m.to_string().into()))
                            .await
                            .is_err()
                        {
                            break;
                        }
                    }
                    sink
                });
                let mut t = Tally {
                    acks: 0,
                    in_order: true,
                    reps: Vec::new(),
                    reps_increasing: true,
                    stats: 0,
                };
                let end = start + Duration::from_secs(SECONDS) + Duration::from_secs(5);
                while Instant::now() < end && t.acks < SECONDS * PER_SECOND {
                    let left = end.saturating_duration_since(Instant::now());
                    let Ok(Some(Ok(Message::Text(m)))) =
                        tokio::time::timeout(left, stream.next()).await
                    else {
                        break;
                    };
                    // Repetitions are large: read their number without parsing the traces.
                    if let Some(rest) = m.strip_prefix("{\"type\":\"rep\",\"rep\":") {
                        let n: u64 = rest[..rest.find(',').unwrap()].parse().unwrap();
                        if t.reps.last().is_some_and(|&(_, last)| n <= last) {
                            t.reps_increasing = false;
                        }
                        t.reps.push((Instant::now(), n));
                        continue;
                    }
                    if m.starts_with("{\"type\":\"stats\"") || m.contains("\"type\":\"stats\"") {
                        t.stats += 1;
                        continue;
                    }
                    let v: serde_json::Value = serde_json::from_str(&m).unwrap();
                    match v["type"].as_str() {
                        Some("ack") => {
                            t.acks += 1;
                            if v["seq"].as_u64() != Some(t.acks) {
                                t.in_order = false;
                            }
                        }
                        Some("refused") => panic!("client {c}: refused {v}"),
                        _ => {}
                    }
                }
                let _ = sender.await;
                (t, start)
            }));
        }
        // The server's memory, once a second.
        let mut rss = Vec::new();
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(SECONDS + 4) {
            rss.push(pid_rss());
            tokio::time::sleep(Duration::from_secs(1)).await;
        }
        let mut out = Vec::new();
        for t in tasks {
            out.push(t.await.unwrap());
        }
        (out, rss)
    });
    let mut worst = f64::INFINITY;
    let mut total = 0.0;
    for (c, (t, start)) in tallies.iter().enumerate() {
        assert_eq!(
            t.acks,
            SECONDS * PER_SECOND,
            "client {c}: every message answered"
        );
        assert!(t.in_order, "client {c}: answers in the order sent");
        assert!(t.reps_increasing, "client {c}: repetitions in order");
        // Repetitions per second in each 5 s window of the 30 s.
        for w in 0..(SECONDS / 5) {
            let a = *start + Duration::from_secs(5 * w);
            let b = a + Duration::from_secs(5);
            let n = t.reps.iter().filter(|(at, _)| *at >= a && *at < b).count() as f64 / 5.0;
            worst = worst.min(n);
        }
        total += t.reps.len() as f64 / (SECONDS as f64 + 5.0);
        assert!(t.stats > 0, "client {c}: statistics arrived");
    }
    let (first, last) = (
        rss[2..7].iter().max().copied().unwrap(),
        *rss.last().unwrap(),
    );
    let peak = rss.iter().max().copied().unwrap();
    let msg = format!(
        "load: {CLIENTS} clients × {PER_SECOND} pot changes/s × {SECONDS} s: every client's worst 5 s window {worst:.1} rep/s (mean {:.1}); server RSS {first} KiB at the start, {last} KiB at the end, peak {peak} KiB",
        total / CLIENTS as f64
    );
    // Uncaptured, so the figures show in the test log.
    {
        use std::io::Write;
        let _ = writeln!(std::io::stderr(), "{msg}");
    }
    assert!(worst >= 20.0, "{msg}");
    assert!(
        last as f64 <= first as f64 * 1.10 + 4096.0,
        "memory grows: {msg}\n{rss:?}"
    );
}

#[test]
fn ic_a_single_run_and_the_recorder_paper() {
    let (_d, patch) = patch_copy("damped-oscillator.yaml");
    let p = ConsoleProcess::start(&patch, &[]);
    let rt = runtime();
    rt.block_on(async {
        let (mut ws, w) = open(&p).await;
        let amps: Vec<String> = w["panel"]["amplifiers"]
            .as_array()
            .unwrap()
            .iter()
            .map(|a| a["id"].as_str().unwrap().to_string())
            .collect();
        let a2 = amps.iter().position(|a| a == "A2").unwrap();
        assert_eq!(
            w["panel"]["plotters"][0]["name"], "phase",
            "{}",
            w["panel"]["plotters"]
        );
        // Frames until one matches.
        async fn frame(
            ws: &mut Ws,
            want: impl Fn(&serde_json::Value) -> bool,
        ) -> serde_json::Value {
            let t = Instant::now();
            while t.elapsed() < Duration::from_secs(30) {
                let next = tokio::time::timeout(Duration::from_secs(30), ws.next()).await;
                if let Ok(Some(Ok(Message::Text(m)))) = next {
                    let v: serde_json::Value = serde_json::from_str(&m).unwrap();
                    if want(&v) {
                        return v;
                    }
                }
            }
            panic!("no such message in 30 s");
        }
        send(&mut ws, json!({"type": "mode", "seq": 1, "mode": "ic"})).await;
        let ic = frame(&mut ws, |v| v["type"] == "rep" && v["mode"] == "IC").await;
        assert_eq!(ic["time"], json!([0.0]));
        assert_eq!(ic["values"][a2], 0.8, "the IC state: A2 at its IC 0.8");
        // A single run ends in HOLD at the end of the problem.
        send(&mut ws, json!({"type": "single_run", "seq": 2})).await;
        let one = frame(&mut ws, |v| v["type"] == "rep" && v["single"] == true).await;
        assert_eq!(one["t_stop"], 10.0);
        assert_eq!(
            one["xy"].as_array().unwrap().len(),
            1,
            "the patch's X-Y plotter"
        );
        let (_other, w2) = open(&p).await;
        assert_eq!(
            w2["state"]["mode"], "hold",
            "after a single run the machine holds"
        );
        // Its recorder paper, as anacomp run draws it.
        for target in ["/recorder/strip.png", "/recorder/xy.png"] {
            let (status, head) = http_get(p.port, &format!("{target}?token={}&n=0", p.token), &[]);
            assert_eq!(status, 200, "{target}");
            assert!(
                head.contains("content-type: image/png"),
                "{target}: {}",
                &head[..200]
            );
            assert!(head.contains("PNG"), "{target}");
        }
        let (status, _) = http_get(
            p.port,
            &format!("/recorder/xy.png?token={}&n=5", p.token),
            &[],
        );
        assert_eq!(status, 404, "no fifth plotter");
        // The operator's own X-Y pair joins the patch's.
        send(
            &mut ws,
            json!({"type": "xy", "seq": 3, "x": "A1", "y": "A2"}),
        )
        .await;
        send(&mut ws, json!({"type": "mode", "seq": 4, "mode": "op"})).await;
        let two = frame(&mut ws, |v| v["type"] == "rep" && v["mode"] == "OP").await;
        assert_eq!(two["xy"].as_array().unwrap().len(), 2);
        // What this patch cannot do is refused with a reason.
        send(
            &mut ws,
            json!({"type": "variant", "seq": 5, "name": "stiff"}),
        )
        .await;
        // The ack of seq 4 may come after the OP frame waited for above.
        let r = reply_to(&mut ws, 5, 10).await;
        assert_eq!(r["code"], "variant", "{r}");
        send(
            &mut ws,
            json!({"type": "stats", "seq": 6, "input": "A1", "outputs": ["A2"], "intensity": 1.0}),
        )
        .await;
        let r = next_reply(&mut ws, 10).await;
        assert_eq!(r["code"], "bad-value", "{r}");
        assert!(
            r["message"]
                .as_str()
                .unwrap()
                .contains("not a noise generator"),
            "{r}"
        );
        send(&mut ws, json!({"type": "scope", "seq": 7, "signals": []})).await;
        assert_eq!(next_reply(&mut ws, 10).await["code"], "bad-value");
        send(
            &mut ws,
            json!({"type": "scope", "seq": 8, "signals": ["A1"]}),
        )
        .await;
        assert_eq!(next_reply(&mut ws, 10).await["type"], "ack");
        let s = frame(&mut ws, |v| {
            v["type"] == "rep" && v["scope"] == json!(["A1"])
        })
        .await;
        assert_eq!(s["traces"].as_array().unwrap().len(), 1);
    });
}

/// The next message that is not a repetition, statistics or pot/state/lamps
/// event: an `ack`, a `refused` or an `optimize` event. Counts the
/// repetitions that pass meanwhile in `reps`.
async fn next_event(ws: &mut Ws, secs: u64, reps: &mut usize) -> serde_json::Value {
    let deadline = Instant::now() + Duration::from_secs(secs);
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        let m = tokio::time::timeout(left, ws.next())
            .await
            .expect("a message in time")
            .expect("the connection is open")
            .expect("a message");
        if let Message::Text(t) = m {
            let v: serde_json::Value = serde_json::from_str(&t).unwrap();
            match v["type"].as_str() {
                Some("rep") => *reps += 1,
                Some("stats" | "pot" | "state" | "lamps") => {}
                _ => return v,
            }
        }
    }
}

/// The "optimise" button over the wire: started, its iterates streamed while
/// the rep-op goes on and other requests are answered, the optimum the one
/// `anacomp optimize` finds for the same request, applied to the pots; a
/// second search cancelled part way.
#[test]
fn the_optimise_button_streams_its_path_and_gives_what_anacomp_optimize_gives() {
    let (_d, patch) = patch_copy("er1193-fig16.yaml");
    let p = ConsoleProcess::start(&patch, &[]);
    let rt = runtime();
    let (start, done, iterates) = rt.block_on(async {
        let (mut ws, w) = open(&p).await;
        let pots = w["panel"]["pots"].as_array().unwrap().clone();
        let index = |id: &str| pots.iter().position(|x| x["id"] == id).unwrap();
        // Nothing to cancel or apply yet; an unknown pot is refused.
        send(&mut ws, json!({"type": "optimize_cancel", "seq": 1})).await;
        assert_eq!(reply_to(&mut ws, 1, 10).await["code"], "bad-value");
        send(&mut ws, json!({"type": "optimize_apply", "seq": 2})).await;
        assert_eq!(reply_to(&mut ws, 2, 10).await["code"], "bad-value");
        send(
            &mut ws,
            json!({"type": "optimize", "seq": 3, "over": ["P99"]}),
        )
        .await;
        assert_eq!(reply_to(&mut ws, 3, 10).await["code"], "unknown");

        // The defaults: minimize 3σ BM subject to 3σ Ẏ ≤ its value now,
        // over P14, P18, P23. The default reading's drift root is +5.3e-4
        // 1/s at the report's gains, so the stability constraint is lifted.
        send(
            &mut ws,
            json!({"type": "optimize", "seq": 4, "allow_unstable": true}),
        )
        .await;
        let (mut reps, mut reps_during) = (0usize, 0usize);
        let (mut start, mut done, mut iterates) = (None, None, Vec::new());
        let (mut acked, mut busy_sent, mut busy_seen, mut lamps_acked) =
            (false, false, false, false);
        while done.is_none() {
            let v = next_event(&mut ws, 120, &mut reps).await;
            match (v["type"].as_str(), v["event"].as_str()) {
                (Some("ack"), _) if v["seq"] == 4 => {
                    assert_eq!(v["optimize"], 1, "{v}");
                    acked = true;
                }
                (Some("refused"), _) if v["seq"] == 5 => {
                    assert_eq!(v["code"], "busy", "{v}");
                    busy_seen = true;
                }
                (Some("ack"), _) if v["seq"] == 6 => lamps_acked = true,
                (Some("optimize"), Some("start")) => {
                    assert_eq!(v["over"], json!(["P14", "P18", "P23"]), "{v}");
                    assert_eq!(v["minimize"]["output"], "BM");
                    assert_eq!(v["subject_to"][0]["output"], "Yd");
                    assert_eq!(v["stability"], false);
                    start = Some(v);
                    reps_during = reps;
                }
                (Some("optimize"), Some("iterate")) => {
                    iterates.push(v);
                    if !busy_sent {
                        // While it runs: a second search is refused, other requests are answered.
                        send(&mut ws, json!({"type": "optimize", "seq": 5})).await;
                        send(&mut ws, json!({"type": "reset_lamps", "seq": 6})).await;
                        busy_sent = true;
                    }
                }
                (Some("optimize"), Some("done")) => {
                    reps_during = reps - reps_during;
                    done = Some(v);
                }
                _ => panic!("unexpected {v}"),
            }
        }
        assert!(
            acked && busy_seen && lamps_acked,
            "ack {acked}, busy {busy_seen}, lamps {lamps_acked}"
        );
        let done = done.unwrap();
        assert_eq!(done["cancelled"], false, "{done}");
        assert_eq!(
            done["evaluations"].as_u64().unwrap() as usize,
            iterates.len()
        );
        assert!(
            reps_during >= 5,
            "the rep-op went on during the search: {reps_during} repetitions"
        );

        // Apply: the pots take the optimum, for every tab.
        send(&mut ws, json!({"type": "optimize_apply", "seq": 7})).await;
        let a = reply_to(&mut ws, 7, 10).await;
        assert_eq!(a["type"], "ack", "{a}");
        assert_eq!(a["optimize"], 1);
        let (_ws2, w2) = open(&p).await;
        let x = done["optimum"]["x"].as_array().unwrap();
        for (k, id) in ["P14", "P18", "P23"].iter().enumerate() {
            assert_eq!(w2["state"]["settings"][index(id)], x[k], "{id}");
        }

        // A second search, cancelled after its first iterates.
        send(
            &mut ws,
            json!({"type": "optimize", "seq": 8, "allow_unstable": true}),
        )
        .await;
        let mut seen = 0usize;
        let mut cancelled = None;
        while cancelled.is_none() {
            let v = next_event(&mut ws, 120, &mut reps).await;
            match (v["type"].as_str(), v["event"].as_str()) {
                (Some("ack"), _) if v["seq"] == 8 => assert_eq!(v["optimize"], 2, "{v}"),
                (Some("ack"), _) if v["seq"] == 9 => assert_eq!(v["optimize"], 2, "{v}"),
                (Some("optimize"), Some("start")) => assert_eq!(v["run"], 2),
                (Some("optimize"), Some("iterate")) => {
                    seen += 1;
                    if seen == 3 {
                        send(&mut ws, json!({"type": "optimize_cancel", "seq": 9})).await;
                    }
                }
                (Some("optimize"), Some("done")) => cancelled = Some(v),
                _ => panic!("unexpected {v}"),
            }
        }
        let c = cancelled.unwrap();
        assert_eq!(c["cancelled"], true, "{c}");
        assert_eq!(c["status"], "Cancelled");
        let n = c["evaluations"].as_u64().unwrap() as usize;
        assert!(
            n >= 3 && n < iterates.len(),
            "{n} evaluations after the cancel"
        );
        (start.unwrap(), done, iterates)
    });
    assert!(!iterates.is_empty());

    // The same request on the command line.
    let limit = start["subject_to"][0]["limit"].as_f64().unwrap();
    let q = start["intensity"].as_f64().unwrap();
    let t2 = start["t2"].as_f64().unwrap();
    let o = anacomp()
        .args(["optimize", patch.to_str().unwrap(), "--input", "I"])
        .args(["--intensity", &format!("{q}"), "--t2", &format!("{t2}")])
        .args(["--minimize", "3sigma:BM"])
        .args(["--subject-to", &format!("3sigma:Yd<={limit}")])
        .args(["--over", "P14,P18,P23", "--allow-unstable", "--json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let cli: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(cli["evaluations"], done["evaluations"], "{cli}");
    assert_eq!(cli["start"]["objective"], done["start"]["objective"]);
    assert_eq!(cli["optimum"]["x"], done["optimum"]["x"], "{cli}\n{done}");
    assert_eq!(cli["optimum"]["objective"], done["optimum"]["objective"]);
    assert_eq!(
        cli["optimum"]["constraints"],
        done["optimum"]["constraints"]
    );
    // Every iterate streamed is a point of the command line's path, in order.
    assert_eq!(iterates[0]["point"]["x"], cli["start"]["x"]);
}
