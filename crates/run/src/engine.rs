//! The run loop. Per step it evaluates the tape four times (RK4) or six
//! (Dormand–Prince, FSAL); everything it touches is allocated before the
//! first step.

use anacomp_netlist::{Method, Mode, ModeSegment, Netlist};
use anacomp_ode::{Dopri5, Rk4, StepError, System, Tolerances};
use anacomp_program::{EvalError, Program, Workspace};

use crate::result::{Overload, Peak, Run, RunStats, StopReason};

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Integrator {
    Rk4 { dt: f64 },
    Dopri5 { rtol: f64, atol: f64 },
}

/// Which outputs to sample.
#[derive(Debug, Clone, PartialEq)]
pub enum Record {
    /// The recorder channels of the patch.
    Channels,
    /// Every element.
    All,
    /// These element slots.
    Slots(Vec<u32>),
}

#[derive(Debug, Clone)]
pub struct RunOptions {
    /// None: the patch's method.
    pub integrator: Option<Integrator>,
    /// Stop at this problem time (truncating or extending the last mode).
    pub until: Option<f64>,
    /// Sampling interval, problem seconds. None: the patch's.
    pub sample: Option<f64>,
    pub halt_on_overload: bool,
    pub record: Record,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            integrator: None,
            until: None,
            sample: None,
            halt_on_overload: false,
            record: Record::Channels,
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(
        "the run went non-finite at t = {time:.6} s: the output of {element} is {value:e}{hint}"
    )]
    NonFinite {
        element: String,
        value: f64,
        time: f64,
        hint: String,
    },
    #[error("at t = {time:.6} s: {error}")]
    Eval { time: f64, error: EvalError },
    #[error(
        "the integrator gave up at t = {time:.6} s ({message}); the largest output is {element} = {value:e}: \
         check the signs around it, a positive feedback loop grows without bound"
    )]
    Solver {
        time: f64,
        message: String,
        element: String,
        value: f64,
    },
    #[error("invalid run option: {0}")]
    Options(String),
}

struct Machine<'a> {
    prog: &'a Program,
    ws: &'a mut Workspace,
    mode: Mode,
}

impl System for Machine<'_> {
    type Error = EvalError;
    fn dim(&self) -> usize {
        self.prog.n_states()
    }
    #[inline]
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), EvalError> {
        self.prog.derivs_at(self.ws, self.mode, y, dy)
    }
}

/// Per-amplifier bookkeeping, updated at every accepted step.
struct Watch {
    slots: Vec<u32>,
    prev: Vec<f64>,
    peak: Vec<f64>,
    peak_value: Vec<f64>,
    peak_time: Vec<f64>,
    latched: Vec<Option<f64>>,
    threshold: f64,
    first_new: Option<usize>,
}

impl Watch {
    fn new(prog: &Program, threshold: f64) -> Self {
        let slots = prog.amplifier_slots().to_vec();
        let n = slots.len();
        Watch {
            slots,
            prev: vec![0.0; n],
            peak: vec![0.0; n],
            peak_value: vec![0.0; n],
            peak_time: vec![0.0; n],
            latched: vec![None; n],
            threshold,
            first_new: None,
        }
    }

    /// Records the values at `t`; `t_prev` is the time of `prev` (for the
    /// crossing time). Returns true when a new overload was latched.
    #[inline]
    fn observe(&mut self, v: &[f64], t_prev: f64, t: f64, first: bool) -> bool {
        let slots = std::mem::take(&mut self.slots);
        let new = self.observe_with(|i| v[slots[i] as usize], t_prev, t, first);
        self.slots = slots;
        new
    }

    /// The same from one value per amplifier, in `slots` order.
    #[inline]
    fn observe_dense(&mut self, obs: &[f64], t_prev: f64, t: f64) -> bool {
        // Most steps set no new peak, and an output can only pass the limit
        // by passing its peak: one branch-free scan decides, and the full
        // bookkeeping runs only when some output grew.
        let obs = &obs[..self.peak.len()];
        let mut grew = false;
        for (x, p) in obs.iter().zip(&self.peak) {
            grew |= x.abs() > *p;
        }
        if !grew {
            self.prev.copy_from_slice(obs);
            return false;
        }
        self.observe_with(|i| obs[i], t_prev, t, false)
    }

    #[inline(always)]
    fn observe_with(
        &mut self,
        get: impl Fn(usize) -> f64,
        t_prev: f64,
        t: f64,
        first: bool,
    ) -> bool {
        let mut new = false;
        for i in 0..self.peak.len() {
            let x = get(i);
            let a = x.abs();
            if a > self.peak[i] {
                self.peak[i] = a;
                self.peak_value[i] = x;
                self.peak_time[i] = t;
            }
            // A relative 1e-9 above the limit: a ramp that ends exactly at
            // reference is not an overload because of its last rounding bit.
            if a > self.threshold * (1.0 + 1e-9) && self.latched[i].is_none() {
                let p = self.prev[i].abs();
                // Linear interpolation of |x| over the step places the crossing within it.
                let tc = if first || p >= a || p > self.threshold {
                    t
                } else {
                    t_prev + (t - t_prev) * (self.threshold - p) / (a - p)
                };
                self.latched[i] = Some(tc);
                // Several outputs may cross in one step: the halt names the earliest.
                if !new
                    || self
                        .first_new
                        .is_some_and(|j| self.latched[j].is_some_and(|tj| tc < tj))
                {
                    self.first_new = Some(i);
                }
                new = true;
            }
            self.prev[i] = x;
        }
        new
    }
}

/// Runs a compiled program with the netlist's run settings, overridden by `opts`.
pub fn run(net: &Netlist, prog: &Program, opts: &RunOptions) -> Result<Run, RunError> {
    let cfg = &net.run;
    let ts = cfg.time_scale;
    let integrator = opts.integrator.unwrap_or(match cfg.method {
        Method::Rk4 { dt } => Integrator::Rk4 { dt },
        Method::Dopri5 { rtol, atol } => Integrator::Dopri5 { rtol, atol },
    });
    if let Integrator::Rk4 { dt } = integrator {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(RunError::Options(format!("dt must be positive, got {dt}")));
        }
    }
    let sample = opts.sample.map(|s| s * ts).unwrap_or(cfg.sample);
    if !(sample > 0.0 && sample.is_finite()) {
        return Err(RunError::Options(format!(
            "the sampling interval must be positive, got {sample}"
        )));
    }
    let mut modes: Vec<ModeSegment> = cfg.modes.clone();
    if let Some(until) = opts.until {
        if !(until > 0.0 && until.is_finite()) {
            return Err(RunError::Options(format!(
                "--until must be a positive time, got {until}"
            )));
        }
        let until = until * ts;
        let mut acc = 0.0;
        let mut kept = Vec::new();
        for m in &modes {
            if acc >= until {
                break;
            }
            let d = m.duration.min(until - acc);
            kept.push(ModeSegment {
                mode: m.mode,
                duration: d,
            });
            acc += d;
        }
        if acc < until {
            match kept.last_mut() {
                Some(last) if last.mode != Mode::Ic => last.duration += until - acc,
                _ => kept.push(ModeSegment {
                    mode: Mode::Op,
                    duration: until - acc,
                }),
            }
        }
        modes = kept;
    }
    let t_total: f64 = modes.iter().map(|m| m.duration).sum();

    let slots: Vec<u32> = match &opts.record {
        Record::Channels => net.channels.iter().map(|c| c.signal.0).collect(),
        Record::All => (0..prog.n_slots() as u32).collect(),
        Record::Slots(s) => s.clone(),
    };
    let n_samples = (t_total / sample + 1e-9).floor() as usize + 1;
    let mut time = Vec::with_capacity(n_samples);
    let mut traces: Vec<Vec<f64>> = slots
        .iter()
        .map(|_| Vec::with_capacity(n_samples))
        .collect();

    let n = prog.n_states();
    let mut ws = prog.new_workspace();
    let mut ws_s = prog.new_workspace();
    let mut y = vec![0.0; n];
    let mut y0 = vec![0.0; n];
    let mut f0 = vec![0.0; n];
    let mut f1 = vec![0.0; n];
    let mut ys = vec![0.0; n];
    let clock = cfg.noise_clock;
    let noisy = prog.has_noise();
    let mut watch = Watch::new(prog, net.machine.overload);
    let mut stats = RunStats::default();
    let mut next_sample = 0usize;
    let mut halted: Option<(f64, String)> = None;
    let eval_err = |time: f64, error: EvalError| RunError::Eval {
        time: time / ts,
        error,
    };

    let tick_of = |t: f64| ((t / clock) * (1.0 + 1e-12) + 1e-9).floor().max(0.0) as u64;
    let set_noise = |ws: &mut Workspace, t: f64| {
        if noisy {
            prog.set_noise(ws, tick_of(t), clock);
        }
    };

    // Records every sample time in [.., t_hi] whose value is the constant current state.
    macro_rules! sample_constant {
        ($t_hi:expr, $inclusive:expr) => {{
            loop {
                let ts_m = next_sample as f64 * sample;
                if next_sample >= n_samples
                    || ts_m > $t_hi + 1e-9 * sample
                    || (!$inclusive && ts_m >= $t_hi - 1e-9 * sample)
                {
                    break;
                }
                set_noise(&mut ws_s, ts_m);
                prog.eval(&mut ws_s, &y).map_err(|e| eval_err(ts_m, e))?;
                time.push(ts_m / ts);
                for (k, &s) in slots.iter().enumerate() {
                    traces[k].push(ws_s.values[s as usize]);
                }
                next_sample += 1;
            }
        }};
    }

    set_noise(&mut ws, 0.0);
    prog.initial_state(&mut ws, &mut y)
        .map_err(|e| eval_err(0.0, e))?;
    watch.observe(&ws.values, 0.0, 0.0, true);
    let mut t = 0.0f64;
    let mut rk4 = Rk4::new(n);
    let lti = match integrator {
        Integrator::Rk4 { dt } => prog.lti_rk4(dt),
        Integrator::Dopri5 { .. } => None,
    };
    let mut u_lti = vec![0.0; lti.as_ref().map(|l| l.n + l.wu).unwrap_or(0)];
    let mut obs = vec![0.0; lti.as_ref().map(|l| l.na).unwrap_or(0)];
    let mut lti_step = false;
    let mut f0_valid;
    let mut dopri = match integrator {
        Integrator::Dopri5 { rtol, atol } => Some(Dopri5::new(
            n,
            Tolerances {
                rtol,
                atol,
                ..Tolerances::default()
            },
        )),
        Integrator::Rk4 { .. } => None,
    };

    'modes: for seg in &modes {
        let t_end = t + seg.duration;
        match seg.mode {
            Mode::Ic | Mode::Hold => {
                if seg.mode == Mode::Ic {
                    set_noise(&mut ws, t);
                    prog.initial_state(&mut ws, &mut y)
                        .map_err(|e| eval_err(t, e))?;
                }
                sample_constant!(t_end, true);
                t = t_end;
                set_noise(&mut ws, t);
                prog.eval(&mut ws, &y).map_err(|e| eval_err(t, e))?;
                if watch.observe(&ws.values, t, t, false) && opts.halt_on_overload {
                    let i = watch.first_new.expect("latched");
                    halted = Some((t, prog.name(watch.slots[i]).to_string()));
                    break 'modes;
                }
            }
            Mode::Op => {
                if let Some(d) = dopri.as_mut() {
                    d.reset();
                }
                let mut last_tick = tick_of(t);
                set_noise(&mut ws, t);
                set_noise(&mut ws_s, t);
                prog.rhs(&mut ws, Mode::Op, &y, &mut f0)
                    .map_err(|e| eval_err(t, e))?;
                f0_valid = true;
                while t < t_end - 1e-12 * t_end.abs().max(1.0) {
                    // Steps end at the segment end and at noise clock ticks, so each
                    // step sees one held noise value.
                    let mut limit = t_end;
                    if noisy {
                        let next_tick = (tick_of(t) + 1) as f64 * clock;
                        limit = limit.min(next_tick);
                    }
                    if noisy {
                        let tick = tick_of(t);
                        if tick != last_tick {
                            // A new held noise value is a discontinuity of f: the
                            // adaptive solver must not reuse its last derivative.
                            last_tick = tick;
                            set_noise(&mut ws, t);
                            set_noise(&mut ws_s, t);
                            prog.rhs(&mut ws, Mode::Op, &y, &mut f0)
                                .map_err(|e| eval_err(t, e))?;
                            f0_valid = true;
                            if let Some(d) = dopri.as_mut() {
                                d.reset();
                            }
                        }
                    }
                    y0.copy_from_slice(&y);
                    let t0 = t;
                    match (&mut dopri, integrator) {
                        (None, Integrator::Rk4 { dt }) => {
                            let h = if limit - t < dt * (1.0 + 1e-9) {
                                limit - t
                            } else {
                                dt
                            };
                            match &lti {
                                Some(l) if (h - l.h).abs() <= 1e-12 * l.h => {
                                    // A linear time-invariant patch: the four stages summed
                                    // in advance into one matrix.
                                    prog.lti_inputs(&ws, &y0, &mut u_lti);
                                    l.step(&u_lti, &mut y);
                                    lti_step = true;
                                }
                                _ => {
                                    if !f0_valid {
                                        prog.derivs_at(&mut ws, Mode::Op, &y, &mut f0)
                                            .map_err(|e| eval_err(t, e))?;
                                    }
                                    let mut m = Machine {
                                        prog,
                                        ws: &mut ws,
                                        mode: Mode::Op,
                                    };
                                    rk4.step_with_k1(&mut m, t, &mut y, h, &f0)
                                        .map_err(|e| eval_err(t, e))?;
                                    lti_step = false;
                                }
                            }
                            t = if (limit - (t + h)).abs() < 1e-12 * limit.abs().max(1.0) {
                                limit
                            } else {
                                t + h
                            };
                            stats.rhs_evals += 4;
                        }
                        (Some(d), _) => {
                            let mut m = Machine {
                                prog,
                                ws: &mut ws,
                                mode: Mode::Op,
                            };
                            let before = d.stats();
                            match d.step(&mut m, &mut t, &mut y, limit) {
                                Ok(info) => stats.rejected += info.rejected,
                                Err(StepError::System(e)) => return Err(eval_err(t, e)),
                                Err(StepError::NonFinite { t: tn }) => {
                                    return Err(non_finite(prog, &mut ws, &y, tn / ts));
                                }
                                Err(e) => {
                                    let _ = prog.eval(&mut ws, &y);
                                    let (element, value) = largest_output(prog, &ws);
                                    return Err(RunError::Solver {
                                        time: t / ts,
                                        message: e.to_string(),
                                        element,
                                        value,
                                    });
                                }
                            }
                            stats.rhs_evals += d.stats().rhs_evals - before.rhs_evals;
                        }
                        _ => unreachable!(),
                    }
                    stats.steps += 1;
                    // Values and derivative at the new state: the overload check,
                    // the end slope for sampling, and the next step's first stage.
                    // After a matrix step only the amplifiers are needed, and the
                    // slopes only when a sample falls inside the step.
                    let mut f_ready = true;
                    if lti_step {
                        if let Some(l) = &lti {
                            u_lti[..n].copy_from_slice(&y);
                            l.observe(&u_lti, &mut obs);
                        }
                        if !y.iter().sum::<f64>().is_finite() {
                            return Err(non_finite(prog, &mut ws, &y, t / ts));
                        }
                        let sample_inside = next_sample < n_samples
                            && next_sample as f64 * sample <= t + 1e-9 * sample;
                        if sample_inside || opts.halt_on_overload {
                            prog.derivs_at(&mut ws, Mode::Op, &y0, &mut f0)
                                .map_err(|e| eval_err(t0, e))?;
                            prog.derivs_at(&mut ws, Mode::Op, &y, &mut f1)
                                .map_err(|e| eval_err(t, e))?;
                        } else {
                            f_ready = false;
                        }
                    } else {
                        prog.rhs(&mut ws, Mode::Op, &y, &mut f1)
                            .map_err(|e| eval_err(t, e))?;
                        if !y.iter().sum::<f64>().is_finite() || !f1.iter().sum::<f64>().is_finite()
                        {
                            return Err(non_finite(prog, &mut ws, &y, t / ts));
                        }
                    }
                    // Samples inside (t0, t].
                    loop {
                        let tsm = next_sample as f64 * sample;
                        if next_sample >= n_samples || tsm > t + 1e-9 * sample {
                            break;
                        }
                        if (tsm - t).abs() <= 1e-9 * sample {
                            ys.copy_from_slice(&y);
                        } else if let Some(d) = dopri.as_ref() {
                            d.interpolate(tsm, &mut ys).map_err(|e| {
                                RunError::Options(format!(
                                    "dense output failed at t = {}: {e}",
                                    tsm / ts
                                ))
                            })?;
                        } else {
                            hermite(t0, t, &y0, &y, &f0, &f1, tsm.max(t0), &mut ys);
                        }
                        prog.eval(&mut ws_s, &ys).map_err(|e| eval_err(tsm, e))?;
                        time.push(tsm / ts);
                        for (k, &s) in slots.iter().enumerate() {
                            traces[k].push(ws_s.values[s as usize]);
                        }
                        next_sample += 1;
                    }
                    let latched = if lti_step {
                        watch.observe_dense(&obs, t0, t)
                    } else {
                        watch.observe(&ws.values, t0, t, false)
                    };
                    if latched && opts.halt_on_overload {
                        let i = watch.first_new.expect("latched");
                        let tc = watch.latched[i].expect("latched");
                        halted = Some((tc, prog.name(watch.slots[i]).to_string()));
                        // The machine stopped at the crossing: drop the samples past it
                        // and leave the state there for the final sample.
                        while time.last().is_some_and(|&l| l * ts > tc + 1e-9 * sample) {
                            time.pop();
                            for tr in traces.iter_mut() {
                                tr.pop();
                            }
                            next_sample -= 1;
                        }
                        if let Some(d) = dopri.as_ref() {
                            if d.interpolate(tc, &mut ys).is_err() {
                                ys.copy_from_slice(&y);
                            }
                        } else {
                            hermite(t0, t, &y0, &y, &f0, &f1, tc, &mut ys);
                        }
                        prog.eval(&mut ws, &ys).map_err(|e| eval_err(tc, e))?;
                        break 'modes;
                    }
                    if f_ready {
                        f0.copy_from_slice(&f1);
                    }
                    f0_valid = f_ready;
                }
                t = t_end;
            }
        }
    }
    // The run's last instant is always a sample, on the grid or not, so a
    // trace ends where the run ended (the halt time on an overload halt).
    let t_stop = halted.as_ref().map(|h| h.0).unwrap_or(t_total);
    if halted.is_none() {
        sample_constant!(t_total, true);
    }
    if time.last().is_none_or(|&l| l * ts < t_stop - 1e-9 * sample) {
        if halted.is_none() {
            // A matrix step leaves only the amplifiers current: evaluate everything.
            prog.eval(&mut ws, &y).map_err(|e| eval_err(t_stop, e))?;
        }
        time.push(t_stop / ts);
        for (k, &s) in slots.iter().enumerate() {
            traces[k].push(ws.values[s as usize]);
        }
    }
    if let Some(d) = dopri.as_ref() {
        let s = d.stats();
        stats.rejected = s.rejected;
    }

    let mut overloads = Vec::new();
    let mut peaks = Vec::with_capacity(watch.slots.len());
    for i in 0..watch.slots.len() {
        let name = prog.name(watch.slots[i]).to_string();
        if let Some(tc) = watch.latched[i] {
            overloads.push(Overload {
                element: name.clone(),
                first_time: tc / ts,
                peak: watch.peak[i],
            });
        }
        peaks.push(Peak {
            element: name,
            peak: watch.peak[i],
            value: watch.peak_value[i],
            time: watch.peak_time[i] / ts,
        });
    }
    overloads.sort_by(|a, b| a.first_time.total_cmp(&b.first_time));
    let stop = match halted {
        Some((tc, element)) => StopReason::HaltedOnOverload {
            time: tc / ts,
            element,
        },
        None => StopReason::Completed { time: t_total / ts },
    };
    Ok(Run {
        time,
        signals: slots
            .iter()
            .map(|&s| (s, prog.name(s).to_string()))
            .collect(),
        traces,
        overloads,
        peaks,
        stop,
        stats,
    })
}

/// Cubic Hermite interpolation of the state inside an RK4 step, from the
/// values and slopes at both ends (third-order accurate, like the dense
/// output sampling needs).
#[allow(clippy::too_many_arguments)]
fn hermite(
    t0: f64,
    t1: f64,
    y0: &[f64],
    y1: &[f64],
    f0: &[f64],
    f1: &[f64],
    t: f64,
    out: &mut [f64],
) {
    let h = t1 - t0;
    let s = (t - t0) / h;
    let h00 = (1.0 + 2.0 * s) * (1.0 - s) * (1.0 - s);
    let h10 = s * (1.0 - s) * (1.0 - s);
    let h01 = s * s * (3.0 - 2.0 * s);
    let h11 = s * s * (s - 1.0);
    for i in 0..out.len() {
        out[i] = h00 * y0[i] + h10 * h * f0[i] + h01 * y1[i] + h11 * h * f1[i];
    }
}

fn non_finite(prog: &Program, ws: &mut Workspace, y: &[f64], time: f64) -> RunError {
    let _ = prog.eval(ws, y);
    match prog.first_non_finite(ws) {
        Some(slot) => RunError::NonFinite {
            element: prog.name(slot).to_string(),
            value: ws.values[slot as usize],
            time,
            hint: ". Check the signs around it: a positive feedback loop grows without bound"
                .to_string(),
        },
        None => {
            // The state is still finite but the solver could not continue: name the
            // amplifier running away fastest.
            let (element, v) = largest_output(prog, ws);
            RunError::NonFinite {
                element,
                value: v,
                time,
                hint: " (the largest output; its next step overflowed). Check the signs around it"
                    .to_string(),
            }
        }
    }
}

/// The amplifier with the largest |output|: the one running away.
fn largest_output(prog: &Program, ws: &Workspace) -> (String, f64) {
    prog.amplifier_slots()
        .iter()
        .map(|&s| (s, ws.values[s as usize]))
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
        .map(|(s, v)| (prog.name(s).to_string(), v))
        .unwrap_or_else(|| ("(no amplifier)".to_string(), f64::NAN))
}
