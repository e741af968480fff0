//! The patch passes keep the problem: an amplitude-rescaled or time-scaled
//! patch, run, gives the same physical traces as the original.

use anacomp_netlist::{validate, ValidateOptions};
use anacomp_program::Program;
use anacomp_run::{run, Record, RunOptions, Solver};
use anacomp_scaling::{rescale_amplitudes, time_scale_patch, TimeScale};

const OSC: &str = include_str!("../../../patchboards/damped-oscillator.yaml");

fn physical(text: &str) -> (Vec<f64>, Vec<Vec<f64>>) {
    let p = anacomp_patch::load_str("p.yaml", text).unwrap_or_else(|e| panic!("{e}"));
    let (n, _) = validate(&p, ValidateOptions::default()).unwrap_or_else(|e| panic!("{e}\n{text}"));
    let prog = Program::compile(&n).unwrap();
    let r = run(
        &n,
        &prog,
        &RunOptions {
            solver: Some(Solver::rk4(1e-3).unwrap()),
            record: Record::Channels,
            ..RunOptions::default()
        },
    )
    .unwrap();
    let traces = n
        .channels
        .iter()
        .zip(&r.traces)
        .map(|(c, t)| t.iter().map(|v| v * c.max).collect())
        .collect();
    (r.time, traces)
}

fn assert_same(a: &(Vec<f64>, Vec<Vec<f64>>), b: &(Vec<f64>, Vec<Vec<f64>>), tol: f64) {
    assert_eq!(a.0.len(), b.0.len());
    for (ta, tb) in a.1.iter().zip(&b.1) {
        for (x, y) in ta.iter().zip(tb) {
            assert!((x - y).abs() <= tol, "{x} vs {y} (tol {tol})");
        }
    }
}

#[test]
fn amplitude_rescaling_keeps_the_physical_traces() {
    let p = anacomp_patch::load_str("osc.yaml", OSC).unwrap();
    let (net, _) = validate(&p, ValidateOptions::default()).unwrap();
    // x' (A1) and −x' (A3) to half their machine size, x (A2) to 1.25×.
    let f = vec![
        ("A1".to_string(), 0.5),
        ("A3".to_string(), 0.5),
        ("A2".to_string(), 1.25 * 0.8 / 0.8),
    ];
    let out = rescale_amplitudes(&p.file, &net, &f).unwrap();
    let text = anacomp_patch::to_yaml(&out).unwrap();
    assert!(text.contains("max: 4"), "A1's max value doubles: {text}");
    // x(0) = 0.8 m → 1.0 MU after ×1.25.
    assert!(text.contains("ic: 1"), "{text}");
    assert_same(&physical(OSC), &physical(&text), 1e-12);
}

#[test]
fn time_scaling_keeps_the_physical_traces() {
    let p = anacomp_patch::load_str("osc.yaml", OSC).unwrap();
    let (net, _) = validate(&p, ValidateOptions::default()).unwrap();
    for beta in [0.5, 10.0, 100.0] {
        let out = time_scale_patch(&p.file, &net, TimeScale::new(beta).unwrap()).unwrap();
        let text = anacomp_patch::to_yaml(&out).unwrap();
        assert_same(&physical(OSC), &physical(&text), 1e-10);
    }
}

/// Writing forward settings into a netlist gives the netlist the patch file
/// edited and validated again gives (the sweep takes the first, per point);
/// and where the file's validation must judge, it declines.
#[test]
fn settings_into_the_netlist_equal_the_file_edited_and_validated() {
    use anacomp_scaling::{
        apply_settings, apply_settings_to_netlist, ForwardResult, PotSetting, Sign,
    };
    let set = |number, setting, gain| PotSetting {
        number,
        value: setting * gain,
        setting,
        gain,
        sign: Sign::Plus,
        low: false,
    };
    let text = include_str!("../../../patchboards/er1193-fig16.yaml");
    let p = anacomp_patch::load_str("fig16.yaml", text).unwrap();
    let (net, _) = validate(&p, ValidateOptions::default()).unwrap();
    let res = ForwardResult {
        settings: vec![set(23, 0.3, 4.0), set(14, 0.21, 1.0), set(18, 0.5, 10.0)],
        unsettable: vec![],
    };
    let mut direct = net.clone();
    assert!(apply_settings_to_netlist(&mut direct, &res).is_some());
    let (file, _) = apply_settings(&p.file, &net, &res).unwrap();
    let edited = anacomp_patch::Patch {
        source: p.source.clone(),
        file,
    };
    let (via_file, _) = validate(&edited, ValidateOptions::default()).unwrap();
    assert_eq!(direct.elements.len(), via_file.elements.len());
    for (a, b) in direct.elements.iter().zip(&via_file.elements) {
        assert_eq!(
            format!("{:?}", a.part),
            format!("{:?}", b.part),
            "{}",
            a.name
        );
    }
    // A gain the machine does not offer, and a setting past the dial: the
    // file's validation decides.
    for bad in [set(23, 0.3, 3.0), set(23, 1.5, 1.0)] {
        let res = ForwardResult {
            settings: vec![bad],
            unsettable: vec![],
        };
        assert!(apply_settings_to_netlist(&mut net.clone(), &res).is_none());
    }
}
