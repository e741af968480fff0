//! Writes the state-space models of a grid of pot settings as JSON lines,
//! one per grid point, so a peer (benches/peers/sweep_vanloan.py) can time
//! the same sweep on exactly the same matrices.
//!
//! cargo run --release -p anacomp-stats --example dump_sweep_models -- \
//!     PATCH INPUT T2 Q OUT1,OUT2 POT=LO:HI:N [POT=LO:HI:N ...]
//! (T2 in problem seconds, Q the input's two-sided intensity in MU²·s; the
//! grid's last axis varies fastest, as `anacomp sweep`'s does)

use anacomp_netlist::{validate, Part, ValidateOptions};
use anacomp_stats::LinearModel;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 6 {
        eprintln!("usage: dump_sweep_models PATCH INPUT T2 Q OUT1,OUT2 POT=LO:HI:N...");
        std::process::exit(2);
    }
    let patch = anacomp_patch::load_file(std::path::Path::new(&args[0])).expect("the patch loads");
    let (net, _) = validate(&patch, ValidateOptions::default()).expect("the patch validates");
    let t2: f64 = args[2].parse().expect("T2 is a number");
    let q: f64 = args[3].parse().expect("Q is a number");
    let outputs: Vec<String> = args[4].split(',').map(str::to_string).collect();
    let axes: Vec<(usize, Vec<f64>)> = args[5..]
        .iter()
        .map(|a| {
            let (pot, range) = a.split_once('=').expect("POT=LO:HI:N");
            let r: Vec<&str> = range.split(':').collect();
            let (lo, hi, n): (f64, f64, usize) = (
                r[0].parse().unwrap(),
                r[1].parse().unwrap(),
                r[2].parse().unwrap(),
            );
            let id = net.find(pot).unwrap_or_else(|| panic!("no element {pot}"));
            let vals = (0..n)
                .map(|i| lo + (hi - lo) * i as f64 / (n - 1).max(1) as f64)
                .collect();
            (id.index(), vals)
        })
        .collect();
    let total: usize = axes.iter().map(|a| a.1.len()).product();
    for k in 0..total {
        let mut n = net.clone();
        let mut rest = k;
        for (el, vals) in axes.iter().rev() {
            let v = vals[rest % vals.len()];
            rest /= vals.len();
            let e = &mut n.elements[*el];
            match &mut e.part {
                Part::Pot { setting, .. } => *setting = v,
                other => panic!("{} is not a pot: {other:?}", e.name),
            }
        }
        let mut model = LinearModel::new(&n, &args[1], &outputs).expect("a linear model");
        let (a, b, c, _) = model.at(0.0).expect("the model at t = 0");
        let rows = |m: &nalgebra::DMatrix<f64>| -> Vec<Vec<f64>> {
            (0..m.nrows())
                .map(|i| m.row(i).iter().copied().collect())
                .collect()
        };
        println!(
            "{{\"t2_machine\": {:?}, \"q\": {:?}, \"outputs\": {:?}, \"a\": {:?}, \"b\": {:?}, \"c\": {:?}}}",
            t2 * n.run.time_scale,
            q,
            outputs,
            rows(&a),
            b.iter().copied().collect::<Vec<f64>>(),
            rows(&c),
        );
    }
}
