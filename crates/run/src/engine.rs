//! The run loop, written once against the [`anacomp_ode::Stepper`] interface: the mode
//! sequence as segments, and in each OP segment, per step, the noise clock,
//! the step, the samples inside it, the overload watch and the halt. It is a
//! context struct, [`RunLoop`], whose phases are methods; [`run`] picks the
//! stepper (the matrix step for a linear patch at RK4, else the solver's
//! own) and drives it. Per step the tape is evaluated four times (RK4) or
//! six (Dormand–Prince, FSAL) and once more at the step end; everything the
//! loop touches is allocated before the first step.

use anacomp_netlist::{Mode, ModeSegment, Netlist};
use anacomp_ode::{positive, Solver, SolverError, StepError, Stop};
use anacomp_program::{EvalError, Program, Workspace};

use crate::folded::FoldedStepper;
use crate::lti::LtiStepper;
use crate::machine::{Machine, Watched};
use crate::result::{Overload, Peak, Run, RunStats, StopReason};
use crate::samples::Samples;
use crate::watch::Watch;

/// Which outputs to sample.
#[derive(Debug, Clone, PartialEq)]
pub enum Record {
    /// The recorder channels of the patch.
    Channels,
    /// Every element.
    All,
    /// These element slots.
    Slots(Vec<u32>),
    /// What a [`crate::Recording`] of the patch needs ([`crate::recorded_slots`]).
    Recorder,
}

#[derive(Debug, Clone)]
pub struct RunOptions {
    /// None: the patch's solver.
    pub solver: Option<Solver>,
    /// Stop at this problem time (truncating or extending the last mode).
    pub until: Option<f64>,
    /// Sampling interval, problem seconds. None: the patch's.
    pub sample: Option<f64>,
    pub halt_on_overload: bool,
    pub record: Record,
    /// Advanced to the problem time reached, in milliseconds, every 65,536
    /// steps, for a progress bar.
    pub progress: anacomp_guard::Progress,
    /// The stage-wise stepper even where RK4 has a faster path (the matrix
    /// or the folded rows): for checking those paths against it.
    pub stage_wise: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            solver: None,
            until: None,
            sample: None,
            halt_on_overload: false,
            record: Record::Channels,
            progress: anacomp_guard::Progress::none(),
            stage_wise: false,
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
        "the solver gave up at t = {time:.6} s ({message}); the largest output is {element} = {value:e}: \
         check the signs around it, a positive feedback loop grows without bound"
    )]
    Solver {
        time: f64,
        message: String,
        element: String,
        value: f64,
    },
    /// A run option out of its range (the name is the option's, e.g. `until`).
    #[error("invalid run option: {0}")]
    Options(#[from] SolverError),
    #[error("dense output failed at t = {time}: {message}")]
    Interpolation { time: f64, message: String },
    /// The run would exceed the resource budget; nothing was started.
    #[error(transparent)]
    Budget(#[from] anacomp_guard::BudgetError),
    /// A switching element that flips without end at one instant: a
    /// sliding mode (Zeno), which the ideal element cannot follow.
    #[error(
        "at t = {time:.6} s `{element}` switches back and forth without end ({flips} flips \
         within {window:.1e} s): its own output, through an integrator, holds its input at the \
         threshold (a sliding mode), which an ideal relay cannot follow; give the comparator a \
         hysteresis band (a real relay has one), or drive it through a filter"
    )]
    Sliding {
        time: f64,
        element: String,
        flips: usize,
        window: f64,
    },
    /// Ctrl-C while the caller cooperates (see `anacomp_guard::cancel`).
    #[error("interrupted at t = {time:.6} s")]
    Interrupted { time: f64 },
}

/// The mode sequence cut at `until` machine seconds, or with its last mode
/// extended to reach it (an OP segment added after a final IC).
pub fn modes_until(modes: &[ModeSegment], until: f64) -> Vec<ModeSegment> {
    let mut acc = 0.0;
    let mut kept = Vec::new();
    for m in modes {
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
    kept
}

/// Runs a compiled program with the netlist's run settings, overridden by `opts`.
pub fn run(net: &Netlist, prog: &Program, opts: &RunOptions) -> Result<Run, RunError> {
    let solver = opts.solver.unwrap_or(net.run.solver);
    let cx = RunLoop::new(net, prog, opts)?;
    // RK4 on a linear time-invariant patch (and its mean-square tail) is one
    // matrix product a step; on a patch that folds, rows over x = [y; 1; u; w].
    let Some(dt) = solver.settings().rk4_step().filter(|_| !opts.stage_wise) else {
        return cx.drive(solver.stepper(prog.n_states()));
    };
    if let Some(l) = prog.lti_rk4(dt) {
        cx.drive(LtiStepper::new(l, dt))
    } else if let Some(f) = prog.folded_rk4() {
        cx.drive(FoldedStepper::new(f, dt))
    } else {
        cx.drive(solver.stepper(prog.n_states()))
    }
}

/// The noise generators' clock: each value is held for `clock` machine
/// seconds.
struct NoiseClock {
    clock: f64,
    noisy: bool,
}

impl NoiseClock {
    fn tick_of(&self, t: f64) -> u64 {
        ((t / self.clock) * (1.0 + 1e-12) + 1e-9).floor().max(0.0) as u64
    }

    /// The held values of the period containing `t`, into `ws`.
    fn set(&self, prog: &Program, ws: &mut Workspace, t: f64) {
        if self.noisy {
            prog.set_noise(ws, self.tick_of(t), self.clock);
        }
    }
}

/// How a segment ended.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Flow {
    Continue,
    Halted,
}

/// The run in progress: the machine, the recorder's samples, the watch,
/// and where the run is.
pub(crate) struct RunLoop<'p> {
    prog: &'p Program,
    opts: &'p RunOptions,
    /// Machine seconds per problem second.
    ts: f64,
    modes: Vec<ModeSegment>,
    t_total: f64,
    noise: NoiseClock,
    m: Machine<'p>,
    /// The samples' own workspace: a sample inside a step never overwrites
    /// the step-end values the watch reads next.
    ws_s: Workspace,
    /// The state between segments, and a scratch state for samples.
    y: Vec<f64>,
    ys: Vec<f64>,
    t: f64,
    samples: Samples,
    watch: Watch,
    steps: usize,
    halted: Option<(f64, String)>,
    /// Where the current burst of events began (machine s) and how many it
    /// has had: a sliding mode is an unbounded burst at one instant.
    burst: (f64, usize),
}

/// A burst of events is a sliding mode past this many flips within
/// [`BURST_WINDOW`] (relative to max(1, |t|)).
const BURST_FLIPS: usize = 10_000;
const BURST_WINDOW: f64 = 1e-9;

impl<'p> RunLoop<'p> {
    /// The run's settings checked and its buffers allocated.
    fn new(net: &Netlist, prog: &'p Program, opts: &'p RunOptions) -> Result<Self, RunError> {
        let cfg = &net.run;
        let ts = cfg.time_scale;
        let sample = match opts.sample {
            Some(s) => positive("sample", s)? * ts,
            None => cfg.sample,
        };
        let mut modes: Vec<ModeSegment> = cfg.modes.clone();
        if let Some(until) = opts.until {
            modes = modes_until(&modes, positive("until", until)? * ts);
        }
        let t_total: f64 = modes.iter().map(|m| m.duration).sum();
        let slots: Vec<u32> = match &opts.record {
            Record::Channels => net.channels.iter().map(|c| c.signal.0).collect(),
            Record::All => (0..prog.n_slots() as u32).collect(),
            Record::Slots(s) => s.clone(),
            Record::Recorder => crate::recorded_slots(net),
        };
        check_budget(net, prog, opts, &modes, sample, slots.len())?;
        let n = prog.n_states();
        Ok(RunLoop {
            prog,
            opts,
            ts,
            modes,
            t_total,
            noise: NoiseClock {
                clock: cfg.noise_clock,
                noisy: prog.has_noise(),
            },
            m: Machine::new(prog),
            ws_s: prog.new_workspace(),
            y: vec![0.0; n],
            ys: vec![0.0; n],
            t: 0.0,
            samples: Samples::new(slots, sample, t_total, ts),
            watch: Watch::new(prog, net.machine.overload),
            steps: 0,
            halted: None,
            burst: (f64::NEG_INFINITY, 0),
        })
    }

    /// The whole run with one stepper.
    fn drive<S: Watched<'p>>(mut self, mut st: S) -> Result<Run, RunError> {
        self.watch.set_layout(st.layout(&self.m).as_ref());
        self.initial_state()?;
        for seg in self.modes.clone() {
            let t_end = self.t + seg.duration;
            let flow = match seg.mode {
                Mode::Ic | Mode::Hold => self.hold_segment(seg.mode, t_end)?,
                Mode::Op => self.op_segment(&mut st, t_end)?,
            };
            if flow == Flow::Halted {
                break;
            }
        }
        self.finish(&st)
    }

    fn eval_err(&self, time: f64, error: EvalError) -> RunError {
        RunError::Eval {
            time: time / self.ts,
            error,
        }
    }

    /// The held noise values of `t`, in both workspaces.
    fn set_noise_both(&mut self, t: f64) {
        if self.noise.noisy {
            self.noise.set(self.prog, &mut self.m.ws, t);
            self.prog.copy_noise(&self.m.ws, &mut self.ws_s);
        }
    }

    /// IC mode at t = 0, and the first check of the watch.
    fn initial_state(&mut self) -> Result<(), RunError> {
        self.noise.set(self.prog, &mut self.m.ws, 0.0);
        self.prog
            .initial_state(&mut self.m.ws, &mut self.y)
            .map_err(|e| self.eval_err(0.0, e))?;
        self.prog.copy_switches(&self.m.ws, &mut self.ws_s);
        self.watch.observe(&self.m.ws.values, 0.0, 0.0, true);
        Ok(())
    }

    /// An IC or HOLD segment: the state is constant (reset in IC), so its
    /// samples are too; the watch checks its end.
    fn hold_segment(&mut self, mode: Mode, t_end: f64) -> Result<Flow, RunError> {
        let prog = self.prog;
        if mode == Mode::Ic {
            self.noise.set(prog, &mut self.m.ws, self.t);
            prog.initial_state(&mut self.m.ws, &mut self.y)
                .map_err(|e| self.eval_err(self.t, e))?;
            prog.copy_switches(&self.m.ws, &mut self.ws_s);
        }
        self.sample_constant(t_end)?;
        self.t = t_end;
        let t = self.t;
        self.noise.set(prog, &mut self.m.ws, t);
        prog.eval(&mut self.m.ws, &self.y)
            .map_err(|e| self.eval_err(t, e))?;
        if self.watch.observe(&self.m.ws.values, t, t, false) && self.opts.halt_on_overload {
            let (_, slot) = self.watch.first_latch();
            self.halted = Some((t, prog.name(slot).to_string()));
            return Ok(Flow::Halted);
        }
        Ok(Flow::Continue)
    }

    /// Every sample time up to `t_hi` (inclusive), at the constant state.
    fn sample_constant(&mut self, t_hi: f64) -> Result<(), RunError> {
        while let Some(tsm) = self.samples.due(t_hi) {
            self.noise.set(self.prog, &mut self.ws_s, tsm);
            self.push_sample(tsm, false)?;
        }
        Ok(())
    }

    /// Records the sample at `tsm` of the state in `ys` (`scratch`) or `y`.
    fn push_sample(&mut self, tsm: f64, scratch: bool) -> Result<(), RunError> {
        let x = if scratch { &self.ys } else { &self.y };
        self.prog
            .eval(&mut self.ws_s, x)
            .map_err(|e| RunError::Eval {
                time: tsm / self.ts,
                error: e,
            })?;
        self.samples.push(tsm, &self.ws_s);
        Ok(())
    }

    /// An OP segment: steps to `t_end`, each ending on the segment end and
    /// on noise ticks, so each sees one held noise value.
    fn op_segment<S: Watched<'p>>(&mut self, st: &mut S, t_end: f64) -> Result<Flow, RunError> {
        let mut last_tick = self.noise.tick_of(self.t);
        self.set_noise_both(self.t);
        let y = std::mem::take(&mut self.y);
        let switched = self.switch(&y, None);
        self.y = y;
        switched?;
        st.start(&mut self.m, self.t, &self.y)
            .map_err(|e| self.step_error(e, &self.y.clone(), self.t))?;
        self.watch.arm();
        while self.t < t_end - 1e-12 * t_end.abs().max(1.0) {
            let mut limit = t_end;
            if self.noise.noisy {
                let tick = self.noise.tick_of(self.t);
                if tick != last_tick {
                    // A new held noise value is a discontinuity of f: the
                    // stepper must not reuse its last derivative.
                    last_tick = tick;
                    self.set_noise_both(self.t);
                    self.switch(st.y(), None)?;
                    st.restart(&mut self.m)
                        .map_err(|e| self.step_error(e, st.y(), self.t))?;
                }
                limit = limit.min((tick + 1) as f64 * self.noise.clock);
            }
            if self.step(st, limit)? == Flow::Halted {
                return Ok(Flow::Halted);
            }
        }
        self.y.copy_from_slice(st.y());
        st.end_segment(&self.m, &mut self.watch);
        self.t = t_end;
        Ok(Flow::Continue)
    }

    /// One step and what follows it: the non-finite check, the samples
    /// inside the step, the watch, the halt, a switch.
    #[inline]
    fn step<S: Watched<'p>>(&mut self, st: &mut S, limit: f64) -> Result<Flow, RunError> {
        let t0 = self.t;
        let stop = match st.step(&mut self.m, limit) {
            Ok(stop) => stop,
            Err(e) => return Err(self.step_error(e, st.y(), t0)),
        };
        self.t = st.t();
        self.steps += 1;
        // Every 65,536 steps: the checks cost nothing next to the steps.
        if self.steps & 0xFFFF == 0 {
            self.opts.progress.set((self.t / self.ts * 1e3) as u64);
            if anacomp_guard::cancel::interrupted() {
                return Err(RunError::Interrupted {
                    time: self.t / self.ts,
                });
            }
        }
        // The watch first (a non-finite state ends the run), then the
        // samples inside the step, then the halt, which drops the samples
        // past the crossing.
        let check = st.check(&self.m, &mut self.watch, t0, self.t);
        if !check.finite {
            return Err(self.non_finite(st.y()));
        }
        self.sample_step(st)?;
        if check.latched && self.opts.halt_on_overload {
            self.halt(st)?;
            return Ok(Flow::Halted);
        }
        if let Stop::Event(e) = stop {
            let window = BURST_WINDOW * self.t.abs().max(1.0);
            if self.t - self.burst.0 > window {
                self.burst = (self.t, 0);
            }
            self.burst.1 += 1;
            if self.burst.1 > BURST_FLIPS {
                return Err(RunError::Sliding {
                    time: self.t / self.ts,
                    element: self.prog.event_element(e.index).to_string(),
                    flips: self.burst.1,
                    window: window / self.ts,
                });
            }
            // A switch flips at the end of this step: the right-hand side
            // changes there, so the stepper starts afresh, and the watch
            // sees the outputs the flip moved at the same instant.
            self.switch(st.y(), Some(e.index))?;
            st.restart(&mut self.m)
                .map_err(|e| self.step_error(e, st.y(), self.t))?;
            let check = st.check(&self.m, &mut self.watch, self.t, self.t);
            if !check.finite {
                return Err(self.non_finite(st.y()));
            }
            if check.latched && self.opts.halt_on_overload {
                self.halt(st)?;
                return Ok(Flow::Halted);
            }
        }
        Ok(Flow::Continue)
    }

    /// The switching elements' update at `y` (the current state): the one
    /// located on event function `forced`, and any other whose input has
    /// passed its threshold; the sample workspace follows.
    fn switch(&mut self, y: &[f64], forced: Option<usize>) -> Result<(), RunError> {
        let prog = self.prog;
        if !prog.has_switches() {
            return Ok(());
        }
        prog.switch(&mut self.m.ws, y, forced)
            .map_err(|e| self.eval_err(self.t, e))?;
        prog.copy_switches(&self.m.ws, &mut self.ws_s);
        Ok(())
    }

    /// The samples inside the last step, (t_prev, t]: at its end the step's
    /// state, inside it the stepper's interpolation.
    #[inline]
    fn sample_step<S: Watched<'p>>(&mut self, st: &mut S) -> Result<(), RunError> {
        let (t0, t) = (st.t_prev(), self.t);
        while let Some(tsm) = self.samples.due(t) {
            if self.samples.at(tsm, t) {
                self.ys.copy_from_slice(st.y());
            } else {
                st.interpolate(&mut self.m, tsm.max(t0), &mut self.ys)
                    .map_err(|e| match e {
                        StepError::Interpolate(e) => RunError::Interpolation {
                            time: tsm / self.ts,
                            message: e.to_string(),
                        },
                        other => self.step_error(other, &self.ys.clone(), tsm),
                    })?;
            }
            self.push_sample(tsm, true)?;
        }
        Ok(())
    }

    /// The machine stopped at the first crossing: the samples past it go,
    /// and the machine's values are those of the crossing, for the last
    /// sample.
    fn halt<S: Watched<'p>>(&mut self, st: &mut S) -> Result<(), RunError> {
        let (tc, slot) = self.watch.first_latch();
        self.halted = Some((tc, self.prog.name(slot).to_string()));
        self.samples.drop_after(tc);
        if st.interpolate(&mut self.m, tc, &mut self.ys).is_err() {
            self.ys.copy_from_slice(st.y());
        }
        let prog = self.prog;
        prog.eval(&mut self.m.ws, &self.ys)
            .map_err(|e| self.eval_err(tc, e))?;
        Ok(())
    }

    /// A stepper's failure as the run's error.
    fn step_error(&mut self, e: StepError<EvalError>, y: &[f64], t: f64) -> RunError {
        let (prog, ts) = (self.prog, self.ts);
        match e {
            StepError::System(e) => self.eval_err(t, e),
            StepError::NonFinite { t: tn } => non_finite(prog, &mut self.m.ws, y, tn / ts),
            StepError::Interpolate(e) => RunError::Interpolation {
                time: t / ts,
                message: e.to_string(),
            },
            e @ (StepError::StepTooSmall { .. }
            | StepError::TooManySteps { .. }
            | StepError::InvalidLimit { .. }) => {
                let _ = prog.eval(&mut self.m.ws, y);
                let (element, value) = largest_output(prog, &self.m.ws);
                RunError::Solver {
                    time: t / ts,
                    message: e.to_string(),
                    element,
                    value,
                }
            }
        }
    }

    fn non_finite(&mut self, y: &[f64]) -> RunError {
        non_finite(self.prog, &mut self.m.ws, y, self.t / self.ts)
    }

    /// The run's last instant is always a sample, on the grid or not, so a
    /// trace ends where the run ended (the halt time on an overload halt);
    /// then the overloads, peaks and stop reason.
    fn finish<S: Watched<'p>>(mut self, st: &S) -> Result<Run, RunError> {
        let (prog, ts, t_total) = (self.prog, self.ts, self.t_total);
        let t_stop = self.halted.as_ref().map(|h| h.0).unwrap_or(t_total);
        if self.halted.is_none() {
            self.sample_constant(t_total)?;
        }
        if self.samples.short_of(t_stop) {
            if self.halted.is_none() {
                // A matrix step leaves only the amplifiers current: evaluate everything.
                prog.eval(&mut self.m.ws, &self.y)
                    .map_err(|e| self.eval_err(t_stop, e))?;
            }
            self.samples.push(t_stop, &self.m.ws);
        }
        let st_stats = st.stats();
        let stats = RunStats {
            steps: self.steps,
            rejected: st_stats.rejected,
            rhs_evals: st_stats.rhs_evals,
        };
        let w = &self.watch;
        let mut overloads = Vec::new();
        let mut peaks = Vec::with_capacity(w.slots.len());
        for i in 0..w.slots.len() {
            let name = prog.name(w.slots[i]).to_string();
            if let Some(tc) = w.latched[i] {
                overloads.push(Overload {
                    element: name.clone(),
                    first_time: tc / ts,
                    peak: w.peak[i],
                });
            }
            peaks.push(Peak {
                element: name,
                peak: w.peak[i],
                value: w.peak_value[i],
                time: w.peak_time[i] / ts,
            });
        }
        overloads.sort_by(|a, b| a.first_time.total_cmp(&b.first_time));
        let stop = match self.halted {
            Some((tc, element)) => StopReason::HaltedOnOverload {
                time: tc / ts,
                element,
            },
            None => StopReason::Completed { time: t_total / ts },
        };
        let bad = self
            .watch
            .bad
            .map(|(i, tm, v)| (tm / ts, prog.name(self.watch.slots[i]).to_string(), v));
        let (time, signals, traces) = self.samples.into_parts(prog);
        // A non-finite value is never a result: the first one a watched
        // amplifier or a recorded signal took (a non-finite state has
        // already stopped the run), with its element and time.
        let mut first_bad: Option<(f64, String, f64)> = bad;
        for (k, tr) in traces.iter().enumerate() {
            if let Some(j) = tr.iter().position(|v| !v.is_finite()) {
                if first_bad.as_ref().is_none_or(|b| time[j] < b.0) {
                    first_bad = Some((time[j], signals[k].1.clone(), tr[j]));
                }
            }
        }
        if let Some((time, element, value)) = first_bad {
            return Err(RunError::NonFinite {
                element,
                value,
                time,
                hint: ". Check its gains and inputs: a value beyond the largest float is no result"
                    .into(),
            });
        }
        Ok(Run {
            time,
            signals,
            traces,
            overloads,
            peaks,
            stop,
            stats,
        })
    }
}

/// Checks the run against the resource budget before anything is
/// allocated: its RK4 steps (OP time over the step, or over the noise clock
/// when that is finer) and the memory of its samples. An adaptive solver's
/// steps are not known in advance; its OP time over the noise clock is a
/// floor, and the interrupt check bounds the rest.
fn check_budget(
    net: &Netlist,
    prog: &Program,
    opts: &RunOptions,
    modes: &[ModeSegment],
    sample: f64,
    n_slots: usize,
) -> Result<(), RunError> {
    let budget = anacomp_guard::Budget::current();
    let ts = net.run.time_scale;
    let t_total: f64 = modes.iter().map(|m| m.duration).sum();
    let t_op: f64 = modes
        .iter()
        .filter(|m| m.mode == Mode::Op)
        .map(|m| m.duration)
        .sum();
    let solver = opts.solver.unwrap_or(net.run.solver);
    let mut steps = match solver.settings().rk4_step() {
        Some(dt) => t_op / dt,
        None => 0.0,
    };
    if prog.has_noise() {
        steps = steps.max(t_op / net.run.noise_clock);
    }
    let what = match solver.settings().rk4_step() {
        Some(dt) => format!(
            "a run of {} s (problem time) at dt = {dt:e} s",
            anacomp_guard::show_count(t_op / ts)
        ),
        None => format!(
            "a run of {} s (problem time) at a noise clock of {:e} s",
            anacomp_guard::show_count(t_op / ts),
            net.run.noise_clock / ts
        ),
    };
    budget
        .steps(steps, what)
        .map_err(|e| e.hint("use a larger dt or a shorter run"))?;
    let samples = t_total / sample + 2.0;
    budget
        .memory(
            samples * (n_slots as f64 + 1.0) * 8.0,
            format!(
                "recording {} samples of {n_slots} signals",
                anacomp_guard::show_count(samples.floor())
            ),
        )
        .map_err(|e| e.hint("sample less often (--sample) or record fewer signals"))?;
    Ok(())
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
