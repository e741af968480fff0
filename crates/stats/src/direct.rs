//! The weighting function by direct runs of the original patch: a unit
//! impulse at the input at t₁, then the patch run to t₂, read at the output.
//! It is what the report's adjoint replaces (one forward run per t₁) and
//! what checks it: `anacomp adjoint --direct T1,…` compares the two.
//!
//! The impulse is applied as its effect: the state jumps by B(t₁), the
//! change of every integrator's rate per unit input with all states at
//! rest, and the run starts there with the clocks (time bases) advanced to
//! t₁. No patch is written per injection time.

use anacomp_netlist::{Ic, Mode, Netlist, Part};
use anacomp_program::Program;
use anacomp_run::{run, Record, RunOptions, Solver};

use crate::StatsError;

/// W(t₂, t₁) of `output` for a unit impulse at `input` (physical units of the
/// output per unit-area impulse of the input's physical variable), by one run
/// of the patch from t₁ to t₂ (problem seconds).
pub fn direct_weighting(
    net: &Netlist,
    input: &str,
    output: &str,
    t1: f64,
    t2: f64,
    solver: Solver,
) -> Result<f64, StatsError> {
    let not_found = |name: &str| StatsError::NotFound { name: name.into() };
    let u = net.find(input).ok_or_else(|| not_found(input))?;
    let y = net.find(output).ok_or_else(|| not_found(output))?;
    if !matches!(net.element(u).part, Part::Noise { .. }) {
        return Err(StatsError::InputNotNoise { name: input.into() });
    }
    if !(t1 >= 0.0 && t1 <= t2) {
        return Err(StatsError::TimesNotAscending { at: t1, after: t2 });
    }
    let mut net = net.clone();
    if let Part::Noise { intensity, .. } = &mut net.elements[u.index()].part {
        *intensity = 0.0;
    }
    let ts = net.run.time_scale;
    for e in net.elements.iter_mut() {
        if let Part::TimeBase { start, rate } = &mut e.part {
            *start += *rate * t1 * ts;
        }
        if let Part::Integrator { ic, .. } = &mut e.part {
            *ic = Ic::Value(0.0);
        }
    }
    let generated = |e: anacomp_program::CompileError| StatsError::Generated(e.to_string());
    let prog = Program::compile(&net).map_err(generated)?;
    let mut ws = prog.new_workspace();
    let mut y0 = vec![0.0; prog.n_states()];
    // At t₁, where the run from there starts.
    let eval = |error| StatsError::Run(anacomp_run::RunError::Eval { time: t1, error });
    prog.initial_state(&mut ws, &mut y0).map_err(eval)?;
    let (mut d0, mut d1) = (vec![0.0; y0.len()], vec![0.0; y0.len()]);
    ws.values[u.index()] = 0.0;
    prog.rhs(&mut ws, Mode::Op, &y0, &mut d0).map_err(eval)?;
    // A unit impulse in problem time is 1/β in machine time.
    ws.values[u.index()] = 1.0 / ts;
    prog.rhs(&mut ws, Mode::Op, &y0, &mut d1).map_err(eval)?;
    let slots: Vec<u32> = prog.state_slots().collect();
    for (k, &slot) in slots.iter().enumerate() {
        if let Part::Integrator { ic, .. } = &mut net.elements[slot as usize].part {
            *ic = Ic::Value(d1[k] - d0[k]);
        }
    }
    let prog = Program::compile(&net).map_err(generated)?;
    let r = run(
        &net,
        &prog,
        &RunOptions {
            solver: Some(solver),
            until: Some(t2 - t1),
            record: Record::Slots(vec![y.0]),
            ..RunOptions::default()
        },
    )?;
    let max_of =
        |id: anacomp_netlist::ElementId| net.element(id).scale.as_ref().map_or(1.0, |s| s.max);
    let last = r.traces[0].last().copied().unwrap_or(0.0);
    Ok(last * max_of(y) / max_of(u))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_first_order_system_has_its_analytic_weighting_function() {
        // x' = −0.5·x − 0.8·u: W(t2, t1) = −0.8·e^{−0.5 (t2 − t1)}.
        let text = "title: t\nmachine: { preset: er1193 }\nelements:\n  - {id: U, kind: noise, intensity: 0, seed: 1}\n  - {id: X, kind: integrator, inputs: [{from: PA}, {from: PB}]}\n  - {id: PA, kind: pot, setting: 0.5, input: X}\n  - {id: PB, kind: pot, setting: 0.8, input: U}\nrecorder:\n  channels: [{signal: X}]\n";
        let p = anacomp_patch::load_str("t.yaml", text).unwrap();
        let net = anacomp_netlist::validate(&p, Default::default()).unwrap().0;
        let tight = Solver::dopri5(1e-11, 1e-13).unwrap();
        for t1 in [0.0, 1.5, 3.9] {
            let w = direct_weighting(&net, "U", "X", t1, 4.0, tight).unwrap();
            let want = -0.8 * (-0.5 * (4.0 - t1)).exp();
            assert!(
                (w - want).abs() < 1e-9,
                "t1 = {t1}: {w} vs {want} (tol 1e-9)"
            );
        }
        assert!(matches!(
            direct_weighting(&net, "X", "X", 1.0, 4.0, tight),
            Err(StatsError::InputNotNoise { .. })
        ));
        assert!(matches!(
            direct_weighting(&net, "U", "X", 5.0, 4.0, tight),
            Err(StatsError::TimesNotAscending { .. })
        ));
    }
}
