//! Recover the ER-1193 coefficients from its pot table and show how well
//! they reproduce every pot. This is the reverse pass, then the forward pass,
//! on the real sheets. It is the listing behind `scaling/er1193-coefficients.yaml`.
//!
//! Pipeline: an example of `anacomp-scaling`, the scaling pass between the
//! validated netlist and the compiled program (standalone for now).
//!
//! Run with `cargo run -p anacomp-scaling --example er1193`.

use std::path::PathBuf;

use anacomp_scaling::{forward, reverse, GainRule, MaxValues, PotSheet};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scaling");
    let max = MaxValues::load(dir.join("er1193-max-values.yaml"))?;
    let sheet = PotSheet::load(dir.join("er1193-pots.yaml"))?;

    let rev = reverse(&sheet, &max)?;
    println!("recovered coefficients:");
    for (s, v) in rev.coefficients.iter() {
        println!("  {s:16} {v:.6e}");
    }

    let rule = GainRule::er1193();
    let fwd = forward(&sheet, &rev.coefficients, &max, &rule)?;
    println!("\npot  printed      gain | fitted(on printed gain) resid | rule: setting  gain");
    for fit in &rev.fits {
        let p = sheet.pot(fit.number).expect("fit of a sheet pot");
        let rule_says = fwd.setting(fit.number);
        println!(
            "{:3}  {:>8} x{:<3} {:>4} | {:>10} {:6.2} {} | {:>8} x{}",
            fit.number,
            p.setting_printed,
            p.gain_printed,
            p.gain.unwrap_or(f64::NAN),
            fit.fitted_setting
                .map_or("-".to_string(), |s| format!("{s:.5}")),
            fit.normalized_residual,
            if fit.reproduced() { "ok " } else { "BAD" },
            rule_says.map_or("-".to_string(), |s| format!("{:.4}", s.setting)),
            rule_says.map_or(f64::NAN, |s| s.gain),
        );
    }
    for u in &fwd.unsettable {
        println!(
            "unsettable: pot {} needs gain {:.1}",
            u.number, u.needed_gain
        );
    }
    Ok(())
}
