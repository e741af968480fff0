//! The switching elements end to end, from `anacomp run` on the small
//! patches in `tests/switching/`, against closed forms (each tolerance is
//! stated where it is asserted): a relay oscillator's limit cycle, a
//! hysteresis relay's triangle wave, a limiter clamping a ramp, a
//! track-and-hold sampling a sine at known instants, and a comparator's
//! crossing located by Dormand–Prince. And the adjoint's refusal, which
//! names the element and its kind.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn anacomp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_anacomp"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("run anacomp")
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// `anacomp run tests/switching/NAME.yaml EXTRA…`: the CSV's rows.
fn run(name: &str, extra: &[&str]) -> Vec<Vec<f64>> {
    let out = tempfile::tempdir().unwrap();
    let patch = format!("tests/switching/{name}.yaml");
    let mut args = vec![
        "run",
        patch.as_str(),
        "--no-png",
        "--out",
        out.path().to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = anacomp(&args);
    assert!(o.status.success(), "{name}: {}", text(&o));
    assert!(text(&o).contains("overloads: none"), "{name}: {}", text(&o));
    let csv = std::fs::read_to_string(out.path().join("traces.csv")).unwrap();
    csv.lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect())
        .collect()
}

/// x'' = −sign(x) from (A, 0) = (0.5, 0): each quarter swing takes
/// √(2A) = 1 s, so the period is 4√(2A) = 4 s; the motion is a parabola
/// between switches, which both solvers integrate exactly.
fn relay_x(t: f64) -> f64 {
    let tau = t.rem_euclid(4.0);
    if (1.0..3.0).contains(&tau) {
        -0.5 + (tau - 2.0).powi(2) / 2.0
    } else {
        let d = if tau >= 3.0 { tau - 4.0 } else { tau };
        0.5 - d * d / 2.0
    }
}

#[test]
fn relay_oscillator_has_its_closed_form_limit_cycle() {
    for (solver, extra) in [
        ("dopri5", &[][..]),
        ("rk4", &["--method", "rk4", "--dt", "0.05"][..]),
    ] {
        let rows = run("relay-double-integrator", extra);
        assert_eq!(rows.len(), 1201, "{solver}");
        for r in &rows {
            // Every sample on the analytic cycle; 1e-9 MU (the parabola is
            // exact, the switch times are found to ~1e-12 s).
            assert!(
                (r[1] - relay_x(r[0])).abs() < 1e-9,
                "{solver}: x({}) = {}, closed form {} (tol 1e-9)",
                r[0],
                r[1],
                relay_x(r[0])
            );
            // The relay's output is ±1 exactly, of the sign of x away from a switch.
            assert!(r[3] == 1.0 || r[3] == -1.0, "{solver}: u = {}", r[3]);
            if r[1].abs() > 1e-6 {
                assert_eq!(r[3], r[1].signum(), "{solver}: u at t = {}", r[0]);
            }
        }
        // The period from the trace: downward zero crossings of x, found by
        // linear interpolation between samples; the closed form 4√(2A) = 4 s.
        let mut down = Vec::new();
        for w in rows.windows(2) {
            if w[0][1] > 0.0 && w[1][1] <= 0.0 {
                down.push(w[0][0] + 0.01 * w[0][1] / (w[0][1] - w[1][1]));
            }
        }
        assert_eq!(down.len(), 3, "{solver}: {down:?}");
        for p in down.windows(2) {
            // Linear interpolation on a parabola of slope 1 MU/s at the
            // crossing: its error is below (0.01)²/8 s.
            assert!(
                (p[1] - p[0] - 4.0).abs() < 2e-5,
                "{solver}: period {} (closed form 4, tol 2e-5)",
                p[1] - p[0]
            );
        }
    }
}

#[test]
fn hysteresis_relay_makes_its_triangle_wave() {
    // x' = −u, u = +1 until x falls to −h, −1 until it rises to +h:
    // a triangle between ±h = ±0.25 of period 4h = 1 s, from x(0) = 0.
    let h = 0.25;
    let tri = |t: f64| {
        if t < h {
            return -t;
        }
        let tau = (t - h).rem_euclid(4.0 * h);
        if tau < 2.0 * h {
            -h + tau
        } else {
            h - (tau - 2.0 * h)
        }
    };
    let rows = run("relay-hysteresis-integrator", &[]);
    for r in &rows {
        // RK4 on a ramp is exact; the switch times are RK4 event times.
        assert!(
            (r[1] - tri(r[0])).abs() < 1e-12,
            "x({}) = {}, want {} (tol 1e-12)",
            r[0],
            r[1],
            tri(r[0])
        );
        assert!(r[1].abs() <= h + 1e-12, "x = {} leaves the band", r[1]);
    }
}

#[test]
fn limiter_clamps_a_ramp() {
    // L = clamp(−T, −0.5, 0.3) with T = −1 + 0.5 t: 0.3 until t = 1.4, the
    // ramp −T until t = 3, then −0.5.
    let rows = run("limiter-ramp", &[]);
    assert_eq!(rows.len(), 401);
    for r in &rows {
        let want = (-(-1.0 + 0.5 * r[0])).clamp(-0.5, 0.3);
        // A ramp is exact for Dormand–Prince; 1e-12 MU.
        assert!(
            (r[2] - want).abs() < 1e-12,
            "L({}) = {}, want {want} (tol 1e-12)",
            r[0],
            r[2]
        );
        assert!(
            (-0.5..=0.3).contains(&r[2]),
            "L = {} beyond its bounds",
            r[2]
        );
    }
}

#[test]
fn track_and_hold_samples_a_sine_at_known_instants() {
    use std::f64::consts::PI;
    // cos 2t falls through 0 at π/4 + kπ and rises at 3π/4 + kπ: the unit
    // holds sin(π/4 + kπ) = ±√2/2 for the half period after each fall and
    // follows sin t otherwise.
    let rows = run("track-hold-sine", &[]);
    let (mut held, mut tracked) = (0, 0);
    for r in &rows {
        let t = r[0];
        let k = ((t - PI / 4.0) / PI).floor();
        let tk = PI / 4.0 + k * PI;
        let want = if k >= 0.0 && t - tk > 1e-6 && t - tk < PI / 2.0 - 1e-6 {
            held += 1;
            tk.sin()
        } else if (2.0 * t).cos() > 1e-6 {
            tracked += 1;
            t.sin()
        } else {
            continue;
        };
        // rtol 1e-10 over 7 s: the oscillator's error, not the sampling, decides.
        assert!(
            (r[3] - want).abs() < 1e-8,
            "held({t}) = {}, want {want} (tol 1e-8)",
            r[3]
        );
    }
    assert!(
        held > 300 && tracked > 300,
        "held {held}, tracked {tracked}"
    );
}

#[test]
fn dopri5_locates_a_comparator_crossing_within_a_nanosecond() {
    // The comparator on cos t falls at π/2; the track-and-hold of the time
    // base 0.1·t holds 0.1 × (the located switch time) from then on.
    let rows = run("comparator-crossing", &[]);
    let last = rows.last().unwrap();
    let t_switch = last[2] / 0.1;
    assert!(
        (t_switch - std::f64::consts::FRAC_PI_2).abs() < 1e-9,
        "switch located at {t_switch}, want π/2 (tol 1e-9 s)"
    );
}

#[test]
fn adjoint_refuses_a_switching_element_and_names_it() {
    let dir = tempfile::tempdir().unwrap();
    for (kind, extra) in [
        ("limiter", "bounds: [-0.5, 0.5], "),
        ("comparator", "hysteresis: 0.1, "),
    ] {
        let patch = dir.path().join(format!("{kind}.yaml"));
        std::fs::write(
            &patch,
            format!(
                "title: t\nmachine: {{ preset: er1193 }}\nelements:\n  - {{ id: N, kind: noise, intensity: 0 }}\n  - {{ id: S1, kind: {kind}, {extra}inputs: [{{ from: N }}] }}\n  - {{ id: X, kind: integrator, inputs: [{{ from: S1 }}] }}\nrecorder:\n  channels: [{{ signal: X }}]\n"
            ),
        )
        .unwrap();
        let out = dir.path().join("adj.yaml");
        let o = anacomp(&[
            "adjoint",
            patch.to_str().unwrap(),
            "--input",
            "N",
            "--output",
            "X",
            "-o",
            out.to_str().unwrap(),
        ]);
        let s = text(&o);
        assert!(!o.status.success(), "{kind}: {s}");
        assert!(
            s.contains("not defined at `S1`") && s.contains(&format!("`kind: {kind}`")),
            "{kind}: the refusal names the element and its kind: {s}"
        );
        assert!(s.contains("no impulse response"), "{kind}: says why: {s}");
        assert!(!out.exists(), "{kind}: no adjoint written");
    }
}

/// The deck of each switching element in ngspice against anacomp: the
/// continuous signals agree to the tolerance stated per patch (the
/// simulator's step near the switches decides it); a comparator's or
/// switch's own ±1 output differs by a whole jump at a sample that falls on
/// a switch, so those traces are not compared.
#[test]
fn switching_elements_in_ngspice_agree_with_anacomp() {
    let have = Command::new("ngspice")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !have {
        eprintln!("ngspice is not on the PATH: the switching circuits are not simulated");
        return;
    }
    // Measured: limiter 1.3e-4 of peak, relay X 6.1e-4, track-and-hold
    // 5.1e-4, the attitude loop's theta 3.4e-4 and omega 1.8e-3.
    for (name, signals, tol) in [
        ("limiter-ramp", &["T", "L"][..], 1e-3),
        ("relay-hysteresis-integrator", &["X"][..], 3e-3),
        ("track-hold-sine", &["S1", "C2", "H"][..], 3e-3),
    ] {
        let out = tempfile::tempdir().unwrap();
        let patch = format!("tests/switching/{name}.yaml");
        let o = anacomp(&[
            "spice",
            &patch,
            "--out",
            out.path().to_str().unwrap(),
            "--run",
            "--json",
        ]);
        assert!(o.status.success(), "{name}: {}", text(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout)
            .unwrap_or_else(|e| panic!("{name}: not JSON ({e}): {}", text(&o)));
        for s in signals {
            let row = v["signals"]
                .as_array()
                .unwrap()
                .iter()
                .find(|r| r["signal"] == *s)
                .unwrap_or_else(|| panic!("{name}: no {s} in {v}"));
            let d = row["relative"].as_f64().unwrap();
            assert!(
                d < tol,
                "{name}: {s} deviates {d:e} of its peak (tol {tol:e})"
            );
        }
    }
}

/// The overload latch and the halt across an event: a switch changes over
/// at t = 0.5 s (its comparator's located crossing) and a summer of gain 4
/// jumps from 0 to −4 MU at that instant. The lamp latches at the switch
/// time, the halt stops there, and the samples on either side are exact.
#[test]
fn an_overload_at_a_switch_latches_at_the_switch_instant() {
    for method in ["rk4", "dopri5"] {
        for halt in [false, true] {
            let out = tempfile::tempdir().unwrap();
            let mut args = vec![
                "run",
                "tests/switching/overload-at-switch.yaml",
                "--no-png",
                "--json",
                "--method",
                method,
                "--out",
                out.path().to_str().unwrap(),
            ];
            if halt {
                args.push("--halt-on-overload");
            }
            let o = anacomp(&args);
            let v: serde_json::Value = serde_json::from_slice(&o.stdout)
                .unwrap_or_else(|e| panic!("{method}: not JSON ({e}): {}", text(&o)));
            let ov = &v["overloads"][0];
            assert_eq!(ov["element"], "A", "{method}: {v}");
            let tc = ov["first_time"].as_f64().unwrap();
            // The switch time is located to rounding: 1e-12 s.
            assert!((tc - 0.5).abs() < 1e-12, "{method}: latched at {tc}");
            assert_eq!(ov["peak"], 4.0, "{method}");
            let stop = v["stop"]["time"].as_f64().unwrap();
            if halt {
                assert_eq!(v["stop"]["reason"], "halted-on-overload", "{method}");
                assert!((stop - 0.5).abs() < 1e-12, "{method}: halted at {stop}");
            } else {
                assert_eq!(stop, 1.0, "{method}");
            }
            let csv = std::fs::read_to_string(out.path().join("traces.csv")).unwrap();
            let rows: Vec<Vec<f64>> = csv
                .lines()
                .skip(1)
                .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
                .collect();
            for r in &rows {
                // Exact: before the switch (and on its instant, with the
                // switch as the step had it) 0, after it −4.
                let want = if r[0] <= 0.5 + 1e-9 { 0.0 } else { -4.0 };
                assert_eq!(r[1], want, "{method} halt={halt}: A({})", r[0]);
            }
            assert_eq!(
                rows.len(),
                if halt { 51 } else { 101 },
                "{method} halt={halt}"
            );
        }
    }
}
