//! tests/optimize.rs: `anacomp optimize` end to end (test target `optimize`
//! of anacomp-cli), written up in docs/results.md (optimal gains).
//!
//! - on Figure 16 it finds the dense grid's best point or better, and its
//!   constraint holds there;
//! - a mistake in --minimize, --subject-to, --over, --bounds or --start is
//!   reported with the flag's text, a caret and a hint, with exit status 2.
//!
//! `make_optimum_figures` (ignored, about five minutes) solves the optimum of
//! docs/results.md for L = 304 and L = 1000 with a 9³ grid beside it, and
//! draws it on the Figure 10/11 planes: `cargo test --release -p anacomp-cli
//! --test optimize -- --ignored --nocapture`.

mod cli_support;
use cli_support::*;

use std::path::Path;

const PI: &str = "3.141592653589793";

#[test]
fn optimize_on_figure_16_finds_the_grids_best_point_and_keeps_its_constraint() {
    // Two of the three pots, a 7 × 7 grid: seconds, not minutes.
    let o = anacomp(&[
        "optimize",
        "patchboards/er1193-fig16.yaml",
        // The earlier reading: the default reading's slowest root is
        // +5.3e-4 1/s at the nominal pots, so the start is infeasible for
        // the stability constraint, and this test is about the search and
        // the grid (docs/results.md solves the default with --allow-unstable).
        "--variant",
        "appendix-signs",
        "--input",
        "I",
        "--intensity",
        PI,
        "--minimize",
        "3sigma:BM",
        "--subject-to",
        "3sigma:Yd<=0.3",
        "--over",
        "P18,P23",
        "--grid",
        "7",
        "--json",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let opt = &v["optimum"];
    let f = opt["objective"].as_f64().unwrap();
    let yd = opt["constraints"][0].as_f64().unwrap();
    assert!(
        yd <= 0.3,
        "the constraint 3σ Ẏ ≤ 0.3 fails at the optimum: {yd}"
    );
    assert!(
        opt["constraints"][1].as_f64().unwrap() <= 0.0,
        "unstable optimum: {opt}"
    );
    let g = &v["grid"];
    let best = g["best"]["objective"].as_f64().unwrap();
    assert_eq!(g["points"], 49);
    assert!(
        f <= best * (1.0 + 1e-9),
        "optimum 3σ BM {f} is worse than the grid's best {best}"
    );
    // The start is the patch's dials, and the optimum improves on it.
    assert_eq!(v["start"]["x"][1].as_f64().unwrap(), 0.514);
    assert!(f < v["start"]["objective"].as_f64().unwrap());
    assert_eq!(v["optimum"]["feasible"], true);
}

/// Each bad flag: exit 2, the flag's text with a caret under `caret_at`
/// (the character there), and the words of the message and hint.
#[test]
fn spec_mistakes_are_located_and_hinted() {
    let base = [
        "optimize",
        "patchboards/er1193-fig16.yaml",
        "--input",
        "I",
        "--intensity",
        PI,
    ];
    let cases: &[(&[&str], &str, &str, &str)] = &[
        (
            &[
                "--minimize",
                "3sigma:BM",
                "--subject-to",
                "3sigma:Yd<0.5",
                "--over",
                "P23",
            ],
            "--subject-to 3sigma:Yd<0.5",
            "<",
            "expected `<=` or `>=`",
        ),
        (
            &["--minimize", "3sigmaBM", "--over", "P23"],
            "--minimize 3sigmaBM",
            "3",
            "no `:`",
        ),
        (
            &["--minimize", "3sigma:BN", "--over", "P23"],
            "--minimize 3sigma:BN",
            "B",
            "no element `BN`",
        ),
        (
            &[
                "--minimize",
                "3sigma:BM",
                "--over",
                "P23,g2",
                "--bounds",
                "g2=0.06:0",
            ],
            "--bounds g2=0.06:0",
            "0",
            "are empty",
        ),
        (
            &[
                "--minimize",
                "3sigma:BM",
                "--over",
                "P23",
                "--bounds",
                "P23=0:1.5",
            ],
            "--bounds P23=0:1.5",
            "P",
            "bounds must lie in [0, 1]",
        ),
        (
            &["--minimize", "3sigma:BM", "--over", "P23,a0"],
            "--over P23,a0",
            "a",
            "needs --bounds a0=LO:HI",
        ),
        (
            &["--minimize", "3sigma:BM", "--over", "P23,nope"],
            "--over P23,nope",
            "n",
            "neither a pot",
        ),
        (
            &[
                "--minimize",
                "3sigma:BM",
                "--over",
                "P23",
                "--bounds",
                "P14=0:1",
            ],
            "--bounds P14=0:1",
            "P",
            "not one of --over",
        ),
        (
            &[
                "--minimize",
                "3sigma:BM",
                "--over",
                "P23",
                "--start",
                "P23=2",
            ],
            "--start P23=2",
            "P",
            "outside its bounds",
        ),
    ];
    for (args, line, at, words) in cases {
        let mut a: Vec<&str> = base.to_vec();
        a.extend_from_slice(args);
        let o = anacomp(&a);
        let s = String::from_utf8_lossy(&o.stderr).to_string();
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
        assert!(s.contains(words), "{args:?}: no `{words}` in\n{s}");
        assert!(s.contains("= hint: "), "{args:?}: no hint in\n{s}");
        let lines: Vec<&str> = s.lines().collect();
        let i = lines
            .iter()
            .position(|l| l.ends_with(line))
            .unwrap_or_else(|| panic!("{args:?}: no line `{line}` in\n{s}"));
        let caret = lines[i + 1].chars().position(|c| c == '^').unwrap();
        let under: String = lines[i]
            .chars()
            .skip(caret)
            .take(at.chars().count())
            .collect();
        assert_eq!(&under, at, "{args:?}: the caret is under `{under}`:\n{s}");
    }
}

/// The report's gains (a0, a1, g2) and the box the optimum is sought in: the
/// trade study's own neighbourhood, a0 and a1 up to 2.5 × and g2 down to none.
const NOMINAL: [f64; 3] = [0.48485, 1.08485, 0.038939];
/// The report's own trade ranges (Figures 10 and 11: a0 .3–.7, a1 .8–1.4,
/// g2 .016–.043). On the default reading the drift limit is active, and a
/// 9³ grid of the wider box of the earlier study holds no point as good in
/// drift as the report's gains.
const BOUNDS: &str = "a0=0.3:0.7,a1=0.8:1.4,g2=0.016:0.043";

fn optimum(variant: Option<&str>, yd_limit: f64, path_csv: &Path) -> serde_json::Value {
    let limit = format!("3sigma:Yd<={yd_limit}");
    let mut args = vec!["optimize", "patchboards/er1193-fig16.yaml"];
    if let Some(v) = variant {
        args.extend(["--variant", v]);
    }
    args.extend([
        "--input",
        "I",
        "--intensity",
        PI,
        "--minimize",
        "3sigma:BM",
        "--subject-to",
        &limit,
        "--over",
        "a0,a1,g2",
        "--bounds",
        BOUNDS,
        // The default reading's drift root is +5.3e-4 1/s at the report's
        // gains (e-folding in 1900 s, against t2 = 10 s): the study is of
        // the 10 s statistics, as the report's is (docs/results.md).
        "--allow-unstable",
        "--grid",
        "9",
        "--csv",
        path_csv.to_str().unwrap(),
        "--json",
    ]);
    let o = anacomp(&args);
    assert!(o.status.success(), "{}", text(&o));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// 3σ Ẏ at the report's gains: the drift the optimum may not exceed.
fn nominal_drift(variant: Option<&str>) -> f64 {
    let mut args = vec!["stats", "patchboards/er1193-fig16.yaml"];
    if let Some(v) = variant {
        args.extend(["--variant", v]);
    }
    args.extend([
        "--input",
        "I",
        "--observe",
        "Yd",
        "--intensity",
        PI,
        "--method",
        "lyapunov",
        "--json",
    ]);
    let o = anacomp(&args);
    assert!(o.status.success(), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    v["results"][0]["three_sigma"].as_f64().unwrap()
}

/// The slowest root's real part (1/s) at gains `x`: the first row of the path
/// of a search that starts there with the stability constraint on.
fn slowest_root_at(variant: Option<&str>, x: &[f64], dir: &Path) -> f64 {
    let csv = dir.join(format!("root-{}.csv", variant.unwrap_or("base")));
    let start = format!("a0={:?},a1={:?},g2={:?}", x[0], x[1], x[2]);
    let mut args = vec!["optimize", "patchboards/er1193-fig16.yaml"];
    if let Some(v) = variant {
        args.extend(["--variant", v]);
    }
    args.extend([
        "--input",
        "I",
        "--intensity",
        PI,
        "--minimize",
        "3sigma:BM",
        "--over",
        "a0,a1,g2",
        "--bounds",
        BOUNDS,
        "--start",
        &start,
        "--max-evals",
        "8",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    let o = anacomp(&args);
    let path = std::fs::read_to_string(&csv).unwrap_or_else(|_| panic!("{}", text(&o)));
    let head: Vec<&str> = path.lines().next().unwrap().split(',').collect();
    let k = head
        .iter()
        .position(|h| *h == "max Re λ")
        .expect("the root column");
    let row: Vec<&str> = path.lines().nth(1).unwrap().split(',').collect();
    std::fs::remove_file(&csv).ok();
    row[k].parse().unwrap()
}

/// 3σ BM and 3σ Ẏ against g2 at fixed a0, a1: `anacomp sweep` with a1 set on
/// a copy of the coefficient sheet (sweep varies at most two knobs).
fn g2_curve(patch: &str, a0: f64, a1: f64, dir: &Path) -> Vec<(f64, f64, f64)> {
    let sheet = std::fs::read_to_string(root().join("scaling/er1193-coefficients.yaml")).unwrap();
    let old = "symbol: a1\n    tex: 'a_1'\n    value: 1.08485";
    assert!(sheet.contains(old), "the sheet's a1 entry moved");
    let coeffs = dir.join(format!("coefficients-a1-{a1}.yaml"));
    std::fs::write(
        &coeffs,
        sheet.replace(old, &format!("symbol: a1\n    tex: 'a_1'\n    value: {a1}")),
    )
    .unwrap();
    let csv = dir.join(format!("sweep-{a0}-{a1}.csv"));
    let o = anacomp(&[
        "sweep",
        patch,
        "--input",
        "I",
        "--output",
        "BM",
        "--output",
        "Yd",
        "--t2",
        "10",
        "--intensity",
        PI,
        "--vary",
        "g2=0:0.06:13",
        "--vary",
        &format!("a0={a0}"),
        "--coefficients",
        coeffs.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    read_sweep(&std::fs::read_to_string(csv).unwrap(), None)
}

/// (g2, 3σ BM, 3σ Ẏ) rows of a sweep CSV, keeping the rows whose second knob
/// is `second` when given.
fn read_sweep(csv: &str, second: Option<f64>) -> Vec<(f64, f64, f64)> {
    let mut out: Vec<(f64, f64, f64)> = Vec::new();
    for line in csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let g2: f64 = f[0].parse().unwrap();
        let k: f64 = f[1].parse().unwrap();
        if second.is_some_and(|s| (s - k).abs() > 1e-12) {
            continue;
        }
        let v: f64 = f[5].parse().unwrap();
        match out.iter_mut().find(|r| r.0 == g2) {
            Some(r) if f[2] == "Yd" => r.2 = v,
            Some(r) => r.1 = v,
            None if f[2] == "Yd" => out.push((g2, f64::NAN, v)),
            None => out.push((g2, v, f64::NAN)),
        }
    }
    out
}

#[test]
#[ignore]
fn make_optimum_figures() {
    let dir = std::env::temp_dir().join(format!("anacomp-optimum-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let figures = root().join("docs/figures");
    // The limit is the drift of the report's gains: no worse than nominal.
    let cases = [
        ("L = 304", None, "optimum-path-L304.csv"),
        ("L = 1000", Some("L1000"), "optimum-path-L1000.csv"),
    ];
    let mut table = String::from(
        "case,a0,a1,g2,3sigma_BM,3sigma_Yd,max_re_lambda,evaluations,grid_best_3sigma_BM,grid_a0,grid_a1,grid_g2,nominal_3sigma_BM,nominal_3sigma_Yd,nominal_over_optimum_BM\n",
    );
    let mut optima = Vec::new();
    for (name, variant, path) in cases {
        // Rounded up at the fifth digit, so the report's gains are feasible.
        let limit = {
            let d = nominal_drift(variant);
            let p = 10f64.powi(4 - d.log10().floor() as i32);
            (d * p).ceil() / p
        };
        let v = optimum(variant, limit, &figures.join(path));
        let x: Vec<f64> = v["optimum"]["x"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let f = v["optimum"]["objective"].as_f64().unwrap();
        let c: Vec<f64> = v["optimum"]["constraints"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let gb = &v["grid"]["best"];
        let gx: Vec<f64> = gb["x"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let s0 = &v["start"];
        let (f0, y0) = (
            s0["objective"].as_f64().unwrap(),
            s0["constraints"][0].as_f64().unwrap(),
        );
        assert!(c[0] <= limit, "{name}: infeasible optimum {v}");
        let root = slowest_root_at(variant, &x, &dir);
        let root0 = slowest_root_at(variant, &NOMINAL, &dir);
        println!(
            "{name}: slowest root {root:.4e} 1/s at the optimum, {root0:.4e} at the report's gains"
        );
        assert!(f <= gb["objective"].as_f64().unwrap() * (1.0 + 1e-9));
        println!(
            "{name}: optimum a0 {:.4} a1 {:.4} g2 {:.5}: 3σ BM {f:.5e}, 3σ Yd {:.4}, max Re λ {:.4e}; grid best {:.5e} at {gx:?}; nominal {f0:.5e} ({:+.2} % above the optimum), Yd {y0:.4}",
            x[0], x[1], x[2], c[0], root,
            gb["objective"].as_f64().unwrap(),
            100.0 * (f0 / f - 1.0)
        );
        table.push_str(&format!(
            "{name},{},{},{},{f:e},{:e},{:e},{},{:e},{},{},{},{f0:e},{y0:e},{}\n",
            x[0],
            x[1],
            x[2],
            c[0],
            root,
            v["evaluations"],
            gb["objective"].as_f64().unwrap(),
            gx[0],
            gx[1],
            gx[2],
            f0 / f
        ));
        optima.push((x, f, c[0], limit));
    }
    std::fs::write(figures.join("optimum.csv"), table).unwrap();

    // The Figure 10/11 planes at L = 304: the report's a0 curves (a1 = 1.1),
    // the curve through the optimum's a0 and a1, the optimizer's path, the
    // optimum, the grid's best and the report's point.
    let (x, f, yd, limit) = optima[0].clone();
    let a0_rows = std::fs::read_to_string(figures.join("fig10-11-a0.csv")).unwrap();
    let through = g2_curve("patchboards/er1193-fig16.yaml", x[0], x[1], &dir);
    let path = std::fs::read_to_string(figures.join("optimum-path-L304.csv")).unwrap();
    let path: Vec<(f64, f64, f64)> = path
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<f64> = l
                .split(',')
                .skip(1)
                .take(5)
                .map(|v| v.parse().unwrap())
                .collect();
            (f[2], f[3], f[4])
        })
        .collect();
    for (k, (name, units, png, opt_y)) in [
        ("BM", "N·m", "optimum-fig10-bm.png", f),
        ("Yd", "m/s", "optimum-fig11-yd.png", yd),
    ]
    .into_iter()
    .enumerate()
    {
        let pick = |r: &(f64, f64, f64)| (r.0, if k == 0 { r.1 } else { r.2 });
        let mut curves: Vec<(String, Vec<(f64, f64)>)> = [0.3, 0.48, 0.7]
            .iter()
            .map(|&a0| {
                (
                    format!("a0 = {a0}, a1 = 1.1 (the report's plane)"),
                    read_sweep(&a0_rows, Some(a0)).iter().map(pick).collect(),
                )
            })
            .collect();
        curves.push((
            format!("a0 = {:.3}, a1 = {:.3} (the optimum's)", x[0], x[1]),
            through.iter().map(pick).collect(),
        ));
        curves.push((
            "COBYLA's path (every evaluation, its g2)".into(),
            path.iter()
                .map(|p| (p.0, if k == 0 { p.1 } else { p.2 }))
                .collect(),
        ));
        if k == 1 {
            curves.push((
                format!("the constraint 3 sigma Yd <= {limit}"),
                vec![(0.0, limit), (0.06, limit)],
            ));
        }
        curves.push(("the optimum".into(), vec![(x[2], opt_y)]));
        let nominal = through_nominal(&a0_rows, k);
        curves.push((
            format!(
                "the report's gains (a0 {}, a1 {}, g2 {})",
                NOMINAL[0], NOMINAL[1], NOMINAL[2]
            ),
            vec![nominal],
        ));
        let plot = anacomp_recorder::XyPlot {
            title: &format!(
                "Figure {} plane: 3 sigma {name} against g2, and the optimum (L = 304 m)",
                10 + k
            ),
            x_label: "accelerometer gain g2",
            y_label: &format!("3 sigma {name} ({units}) at t2 = 10 s"),
            curves: curves
                .iter()
                .map(|(l, p)| anacomp_recorder::Curve {
                    label: l,
                    points: p,
                })
                .collect(),
        };
        anacomp_recorder::write_xy_plot(&figures.join(png), &plot).unwrap();
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// The report's point on the a0 = .48 curve of the sweep (g2 = .039).
fn through_nominal(a0_rows: &str, k: usize) -> (f64, f64) {
    let r = read_sweep(a0_rows, Some(0.48))
        .into_iter()
        .find(|r| (r.0 - 0.039).abs() < 1e-9)
        .expect("the sweep has g2 = .039");
    (r.0, if k == 0 { r.1 } else { r.2 })
}
