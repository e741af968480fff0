//! The paths of a Monte Carlo study ([`crate::monte_carlo_sums_at`]): the
//! patch compiled once, each path's noise from its own seed (base + k), and
//! only the outputs at the requested times kept.
//!
//! On the matrix path ([`anacomp_program::LtiRk4`], a linear time-invariant
//! patch at a fixed RK4 step) the paths are stepped side by side, a batch
//! of them as one matrix–matrix product a step
//! ([`anacomp_program::LtiRk4::step_states_batch`]) with the state rows only:
//! no overload watch, no recorder, no amplifier rows. Every (row, path)
//! takes the multiply-adds of the single-path step in the same order, and
//! each path's Gaussians are the same numbers drawn in blocks, so a path's
//! outputs are the bits its own run gives, whatever the batch or the
//! thread. A non-finite state still ends the study: the path is run again
//! on its own, which names the element and the time.
//!
//! Any other patch (nonlinear, time-varying, a HOLD or IC segment with a
//! duration, a run whose end is off the step grid) runs each path through
//! [`anacomp_run::run`], with the one compiled program reseeded per path.

use std::ops::Range;

use anacomp_netlist::{Ic, Mode, Netlist, Part};
use anacomp_program::{gaussian, gaussian_grid, pair_hashes, LtiRk4, Program};
use anacomp_run::{run, Record, RunOptions, Solver};
use rayon::prelude::*;

use crate::estimators::MonteCarloSums;
use crate::{StatsError, StatsRequest};

/// How a study runs its paths. [`PathRun::Batched`] is what the
/// estimators use; the others are there to be compared with it (tests and
/// the `montecarlo` bench).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PathRun {
    /// On the matrix path, `lanes` paths stepped side by side (any other
    /// patch falls back to [`PathRun::PerPath`]).
    Batched { lanes: usize },
    /// One [`anacomp_run::run`] per path of the program compiled once.
    PerPath,
    /// One netlist, one compile and one run per path: how the study ran
    /// before it was batched, kept as the reference.
    Recompiled,
}

impl Default for PathRun {
    fn default() -> Self {
        PathRun::Batched {
            lanes: DEFAULT_LANES,
        }
    }
}

/// Paths per batch: a multiple of the kernel's four lanes, and enough for
/// a study of a few thousand paths to split evenly over a few threads.
pub const DEFAULT_LANES: usize = 32;

/// Steps between two looks for a Ctrl-C and for a state gone non-finite.
const CHECK_EVERY: usize = 128;

/// Ticks of Gaussians drawn for all the paths of a batch at a time: an
/// even divisor of [`CHECK_EVERY`], so that each draw starts on the first
/// tick of a Box–Muller pair.
const NOISE_TICKS: usize = 8;

/// One output value per (time, output) for one path; None when the study
/// was interrupted before the path finished.
type PathValues = Option<Vec<Vec<f64>>>;

/// A study's patch, prepared and compiled once.
pub(crate) struct Study<'r> {
    req: &'r StatsRequest,
    /// The part the outputs depend on, from rest, its input at intensity q
    /// and the noise clock at the step, every other generator silent.
    net: Netlist,
    prog: Program,
    input: u32,
    /// The outputs' slots, in the request's order.
    slots: Vec<u32>,
    dt: f64,
    rk4: Solver,
    /// Problem seconds: the times read, and the run's end.
    times: Vec<f64>,
    until: f64,
}

impl<'r> Study<'r> {
    pub(crate) fn new(
        net: &Netlist,
        req: &'r StatsRequest,
        q: f64,
        times: &[f64],
    ) -> Result<Self, StatsError> {
        let dt = req.dt.unwrap_or(net.run.dt());
        let rk4 = Solver::rk4(dt)?;
        let input = net.find(&req.input).expect("checked");
        let mut keep = vec![input];
        for o in &req.outputs {
            keep.push(
                net.find(o)
                    .ok_or_else(|| StatsError::NotFound { name: o.clone() })?,
            );
        }
        // Only what the outputs depend on is run: a mean-square chain or
        // a recorder-only branch downstream would be work for nothing, and
        // without it the patch is often linear, which runs as one matrix.
        let mut n = net.upstream_of(&keep);
        let input = n.find(&req.input).expect("kept");
        for (i, e) in n.elements.iter_mut().enumerate() {
            if let Part::Noise { intensity, seed } = &mut e.part {
                if i == input.index() {
                    *intensity = q;
                    *seed = req.seed;
                } else {
                    *intensity = 0.0;
                }
            }
            // The statistics are of the response from rest: no initial conditions.
            if let Part::Integrator { ic, .. } = &mut e.part {
                *ic = Ic::Value(0.0);
            }
        }
        n.run.noise_clock = dt;
        let prog = Program::compile(&n).map_err(|e| StatsError::Generated(e.to_string()))?;
        let slots = req
            .outputs
            .iter()
            .map(|o| n.find(o).expect("kept").0)
            .collect();
        Ok(Study {
            req,
            input: input.0,
            slots,
            dt,
            rk4,
            times: times.to_vec(),
            until: times.last().copied().unwrap_or(req.t2),
            net: n,
            prog,
        })
    }

    fn seed(&self, k: u64) -> u64 {
        self.req.seed.wrapping_add(k)
    }

    /// The sums of `paths` at every time, and whether every path finished
    /// (an interrupt stops early with the paths done by then).
    pub(crate) fn sums(
        &self,
        paths: Range<u64>,
        how: PathRun,
        empty: &[MonteCarloSums],
        progress: &anacomp_guard::Progress,
    ) -> Result<(Vec<MonteCarloSums>, bool), StatsError> {
        let wanted = paths.end - paths.start;
        let add = |mut acc: Vec<MonteCarloSums>, y: &[Vec<f64>]| {
            for (a, v) in acc.iter_mut().zip(y) {
                a.push(v);
            }
            acc
        };
        let merge = |mut a: Vec<MonteCarloSums>, b: Vec<MonteCarloSums>| {
            for (x, y) in a.iter_mut().zip(&b) {
                x.merge(y);
            }
            Ok::<_, StatsError>(a)
        };
        // Exact sums: rayon's split of the paths and the order it adds the
        // threads' sums in cannot change a bit.
        let batch = match how {
            PathRun::Batched { lanes } => self.batch(lanes.max(1))?,
            PathRun::PerPath | PathRun::Recompiled => None,
        };
        let s: Vec<MonteCarloSums> = if let Some(b) = &batch {
            let lanes = b.lanes as u64;
            let batches = wanted.div_ceil(lanes);
            (0..batches)
                .into_par_iter()
                .map(|i| {
                    let k0 = paths.start + i * lanes;
                    let len = (paths.end - k0).min(lanes) as usize;
                    let r = b.run(self, k0, len)?;
                    if r.is_some() {
                        progress.add(len as u64);
                    }
                    Ok(r)
                })
                .try_fold(
                    || empty.to_vec(),
                    |acc, ys: Result<Option<Vec<Vec<Vec<f64>>>>, StatsError>| {
                        Ok(match ys? {
                            Some(ys) => ys.iter().fold(acc, |a, y| add(a, y)),
                            None => acc,
                        })
                    },
                )
                .try_reduce(|| empty.to_vec(), merge)?
        } else {
            let one = |prog: &mut Option<Program>, k: u64| -> Result<PathValues, StatsError> {
                let r = match how {
                    PathRun::Recompiled => self.recompiled_path(k),
                    _ => self.path(prog.get_or_insert_with(|| self.prog.clone()), k),
                }?;
                if r.is_some() {
                    progress.add(1);
                }
                Ok(r)
            };
            paths
                .into_par_iter()
                .map_init(|| None, one)
                .try_fold(
                    || empty.to_vec(),
                    |acc, y| {
                        Ok(match y? {
                            Some(y) => add(acc, &y),
                            None => acc,
                        })
                    },
                )
                .try_reduce(|| empty.to_vec(), merge)?
        };
        let done = s.first().is_none_or(|f| f.paths() == wanted);
        Ok((s, done))
    }

    /// Path `k` through the run engine, on `prog` (this study's program,
    /// reseeded).
    fn path(&self, prog: &mut Program, k: u64) -> Result<PathValues, StatsError> {
        prog.set_noise_seed(self.input, self.seed(k));
        self.run_path(&self.net, prog)
    }

    /// Path `k` as the study ran before it compiled once: its own netlist
    /// with the path's seed, compiled, run.
    fn recompiled_path(&self, k: u64) -> Result<PathValues, StatsError> {
        let mut n = self.net.clone();
        for e in n.elements.iter_mut() {
            if let Part::Noise { seed, .. } = &mut e.part {
                *seed = self.seed(k);
            }
        }
        let prog = Program::compile(&n).map_err(|e| StatsError::Generated(e.to_string()))?;
        self.run_path(&n, &prog)
    }

    /// One run to the last time, read at each time (at the sample nearest
    /// it, the samples one RK4 step apart; one time: the run's last sample).
    fn run_path(&self, net: &Netlist, prog: &Program) -> Result<PathValues, StatsError> {
        if anacomp_guard::cancel::interrupted() {
            return Ok(None);
        }
        let single = self.times.len() == 1;
        let ts = net.run.time_scale;
        let r = match run(
            net,
            prog,
            &RunOptions {
                solver: Some(self.rk4),
                until: Some(self.until),
                sample: if single { None } else { Some(self.dt / ts) },
                record: Record::Slots(self.slots.clone()),
                ..RunOptions::default()
            },
        ) {
            Ok(r) => r,
            Err(anacomp_run::RunError::Interrupted { .. }) => return Ok(None),
            Err(e) => return Err(e.into()),
        };
        if single {
            return Ok(Some(vec![r
                .traces
                .iter()
                .map(|t| *t.last().expect("samples"))
                .collect()]));
        }
        Ok(Some(
            self.times
                .iter()
                .map(|&t| {
                    let i = nearest(&r.time, t);
                    r.traces.iter().map(|tr| tr[i]).collect()
                })
                .collect(),
        ))
    }

    /// The batched plan, when the patch and the run allow it: a matrix step
    /// without a tail, one OP segment from rest that ends on the step grid.
    fn batch(&self, lanes: usize) -> Result<Option<Batch>, StatsError> {
        let Some(l) = self.prog.lti_rk4(self.dt).filter(|l| !l.has_tail()) else {
            return Ok(None);
        };
        let Some(column) = self
            .prog
            .noise_sources()
            .iter()
            .position(|s| s.0 == self.input)
        else {
            return Ok(None);
        };
        let net = &self.net;
        let ts = net.run.time_scale;
        let modes = anacomp_run::modes_until(&net.run.modes, self.until * ts);
        let Some(op) = modes.iter().position(|m| m.mode == Mode::Op) else {
            return Ok(None);
        };
        if modes.len() != op + 1 || modes[..op].iter().any(|m| m.duration != 0.0) {
            return Ok(None);
        }
        // The run's end on the step grid, so every step is a matrix step
        // and the last sample is the state after the last one.
        let t_total = modes[op].duration;
        let steps = (t_total / self.dt).round();
        if !steps.is_finite() || steps < 1.0 || (steps * self.dt - t_total).abs() > 1e-9 * self.dt {
            return Ok(None);
        }
        let steps = steps as usize;
        // Which step each time reads, as the recorder's grid would give it
        // (the sampling interval is the step).
        let reads = if self.times.len() == 1 {
            vec![steps]
        } else {
            let interval = anacomp_run::positive("sample", self.dt / ts)? * ts;
            let n = (t_total / interval + 1e-9).floor() as usize + 1;
            if n != steps + 1 {
                return Ok(None);
            }
            let grid: Vec<f64> = (0..n).map(|i| i as f64 * interval / ts).collect();
            self.times.iter().map(|&t| nearest(&grid, t)).collect()
        };
        let mut ws = self.prog.new_workspace();
        self.prog.set_noise(&mut ws, 0, self.dt);
        let mut y0 = vec![0.0; l.n];
        self.prog.initial_state(&mut ws, &mut y0).map_err(|e| {
            StatsError::Run(anacomp_run::RunError::Eval {
                time: 0.0,
                error: e,
            })
        })?;
        let (_, sq, _) = self.prog.noise_sources()[column];
        Ok(Some(Batch {
            lanes,
            steps,
            reads,
            row: l.n + 1 + column,
            scale: sq * (1.0 / self.dt.sqrt()),
            y0,
            l,
        }))
    }
}

/// The index of the sample nearest `t` in the ascending `time`.
fn nearest(time: &[f64], t: f64) -> usize {
    let i = time.partition_point(|&x| x < t).min(time.len() - 1);
    if i > 0 && (time[i - 1] - t).abs() < (time[i] - t).abs() {
        i - 1
    } else {
        i
    }
}

/// The batched paths of a study on the matrix path.
struct Batch {
    l: LtiRk4,
    lanes: usize,
    steps: usize,
    /// Per time, the step after which it is read (0: the initial state).
    reads: Vec<usize>,
    /// The buffer row of the input's noise.
    row: usize,
    /// √q / √clock: a held Gaussian's scale.
    scale: f64,
    y0: Vec<f64>,
}

impl Batch {
    /// Paths k0 .. k0 + len side by side: each path's outputs at each time.
    fn run(
        &self,
        study: &Study,
        k0: u64,
        len: usize,
    ) -> Result<Option<Vec<Vec<Vec<f64>>>>, StatsError> {
        let l = &self.l;
        let n = l.n;
        let mut bufs = l.batch_states(len);
        for (r, &y) in self.y0.iter().enumerate() {
            bufs.fill_row(r, y);
        }
        bufs.fill_row(n, 1.0);
        let seeds: Vec<u64> = (0..len).map(|p| study.seed(k0 + p as u64)).collect();
        let mut ph = [0u64; NOISE_TICKS / 2];
        let mut noise = vec![0.0; NOISE_TICKS * len];
        let mut out: Vec<Vec<Vec<f64>>> = vec![vec![Vec::new(); self.reads.len()]; len];
        let mut ws = study.prog.new_workspace();
        let mut y = vec![0.0; n];
        let row = self.row * len;
        // The reads in the order of their steps, and the next one due: a
        // step with none costs one comparison.
        let mut due: Vec<(usize, usize)> = self
            .reads
            .iter()
            .enumerate()
            .map(|(ti, &s)| (s, ti))
            .collect();
        due.sort_unstable();
        let mut next = 0;
        let mut read = |b: &[f64], step: usize| -> Result<(), StatsError> {
            while let Some(&(_, ti)) = due.get(next).filter(|d| d.0 == step) {
                for (p, o) in out.iter_mut().enumerate() {
                    for (r, v) in y.iter_mut().enumerate() {
                        *v = b[r * len + p];
                    }
                    o[ti] = self.outputs(study, &mut ws, &y, k0 + p as u64, step)?;
                }
                next += 1;
            }
            Ok(())
        };
        read(bufs.current(), 0)?;
        for s0 in (0..self.steps).step_by(CHECK_EVERY) {
            if anacomp_guard::cancel::interrupted() {
                return Ok(None);
            }
            let end = (s0 + CHECK_EVERY).min(self.steps);
            for t0 in (s0..end).step_by(NOISE_TICKS) {
                let ticks = (end - t0).min(NOISE_TICKS);
                // The ticks' held noise, each step's paths contiguous, from
                // whole pairs of ticks (t0 is even); a last odd tick's
                // partner is drawn and not used.
                let pairs = ticks.div_ceil(2);
                pair_hashes(t0 as u64, &mut ph[..pairs]);
                gaussian_grid(
                    &seeds,
                    &ph[..pairs],
                    self.scale,
                    &mut noise[..2 * pairs * len],
                );
                for i in 0..ticks {
                    bufs.current_mut()[row..row + len]
                        .copy_from_slice(&noise[i * len..(i + 1) * len]);
                    l.step_batch(&mut bufs);
                    read(bufs.current(), t0 + i + 1)?;
                }
            }
            // A value that is not finite stays so: one scan per block finds it.
            let b = bufs.current();
            if let Some(p) = (0..len).find(|&p| (0..n).any(|r| !b[r * len + p].is_finite())) {
                return Err(self.non_finite(study, k0 + p as u64));
            }
        }
        Ok(Some(out))
    }

    /// The outputs of path `k` at state `y` after `step` steps, as the run
    /// records them: an evaluation with the noise of the step's period.
    fn outputs(
        &self,
        study: &Study,
        ws: &mut anacomp_program::Workspace,
        y: &[f64],
        k: u64,
        step: usize,
    ) -> Result<Vec<f64>, StatsError> {
        let tick = step.saturating_sub(1) as u64;
        ws.values[study.input as usize] = self.scale * gaussian(study.seed(k), tick);
        study.prog.eval(ws, y).map_err(|e| {
            StatsError::Run(anacomp_run::RunError::Eval {
                time: step as f64 * study.dt / study.net.run.time_scale,
                error: e,
            })
        })?;
        Ok(study.slots.iter().map(|&s| ws.values[s as usize]).collect())
    }

    /// The error of path `k`, whose state went non-finite: its own run
    /// names the element and the time.
    fn non_finite(&self, study: &Study, k: u64) -> StatsError {
        let mut prog = study.prog.clone();
        match study.path(&mut prog, k) {
            Err(e) => e,
            Ok(_) => StatsError::Generated(format!(
                "Monte Carlo path {k} (seed {}) went non-finite side by side with other paths \
                 but not on its own",
                study.seed(k)
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{monte_carlo_sums_by, output_stats, Estimator};
    use anacomp_netlist::{validate, ValidateOptions};

    fn fig16() -> Netlist {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../patchboards/er1193-fig16.yaml"
        );
        let p = anacomp_patch::load_file(std::path::Path::new(path)).unwrap();
        validate(&p, ValidateOptions::default()).unwrap().0
    }

    fn net(text: &str) -> Netlist {
        let p = anacomp_patch::load_str("t.yaml", text).unwrap();
        validate(&p, ValidateOptions::default()).unwrap().0
    }

    /// Figure 16's Ẏ and BM, q = π, RK4 at 1 ms.
    fn req(t2: f64, runs: usize) -> StatsRequest {
        StatsRequest {
            input: "I".into(),
            outputs: vec!["Yd".into(), "BM".into()],
            t2,
            intensity: Some(std::f64::consts::PI),
            estimator: Estimator::MonteCarlo,
            runs,
            seed: 7,
            dt: Some(1e-3),
            linearize: false,
        }
    }

    fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(f)
    }

    /// The squares each way summed, per time and output: (n, mean).
    fn means(s: &[MonteCarloSums]) -> Vec<(u64, f64)> {
        s.iter()
            .flat_map(|t| t.outputs.iter())
            .map(|o| (o.squares.count(), o.squares.mean()))
            .collect()
    }

    /// Figure 16 on the matrix path: batches of 1, 3 and 64 paths, on one
    /// thread and on two, give the same sums bit for bit (the sums are
    /// exact, so this is each path's value bit for bit), and they are the
    /// sums of the study as it ran before, one netlist, compile and run
    /// per path (here bit for bit too; the promise is 1e-12 relative).
    /// 10 paths over 2 s at 1 ms, read at three times and at the end.
    #[test]
    fn batched_paths_are_the_unbatched_ones_whatever_the_batch_or_thread() {
        let net = fig16();
        let r = req(2.0, 10);
        let study = Study::new(&net, &r, std::f64::consts::PI, &[2.0]).unwrap();
        assert!(
            study.batch(8).unwrap().is_some(),
            "Figure 16's BM and Ẏ batch"
        );
        for times in [
            vec![2.0],
            vec![0.0, 0.5, 1.2345, 2.0],
            vec![1.2345, 0.0, 2.0, 0.5],
        ] {
            let reference =
                monte_carlo_sums_by(&net, &r, 0..10, &times, PathRun::Recompiled).unwrap();
            let per_path = monte_carlo_sums_by(&net, &r, 0..10, &times, PathRun::PerPath).unwrap();
            assert_eq!(per_path, reference, "one compile, one run per path");
            for (threads, lanes) in [(1, 1), (1, 3), (1, 64), (2, 1), (2, 3), (2, 64)] {
                let b = in_pool(threads, || {
                    monte_carlo_sums_by(&net, &r, 0..10, &times, PathRun::Batched { lanes })
                })
                .unwrap();
                for ((n, m), (n0, m0)) in means(&b).into_iter().zip(means(&reference)) {
                    assert_eq!(n, n0);
                    assert!(
                        (m - m0).abs() <= 1e-12 * m0.abs(),
                        "{threads} threads, {lanes} lanes: {m} against {m0}"
                    );
                }
                assert_eq!(
                    b, reference,
                    "{threads} threads, {lanes} lanes, times {times:?}"
                );
            }
            // At t = 0 the state is at rest.
            if times[0] == 0.0 {
                assert!(reference[0].outputs.iter().all(|o| o.squares.mean() == 0.0));
            }
        }
    }

    /// The batched study is the estimator's: the same statistics as the
    /// per-path runs through `output_stats`, and the mean square of Ẏ
    /// within a 99.99 % band of the exact one (64 paths, 2 s).
    #[test]
    fn the_estimator_batches_and_agrees_with_the_exact_mean_square() {
        let net = fig16();
        let r = req(2.0, 64);
        let mc = output_stats(&net, &r).unwrap();
        let per_path = monte_carlo_sums_by(&net, &r, 0..64, &[2.0], PathRun::PerPath)
            .unwrap()
            .remove(0)
            .finish()
            .unwrap();
        for (a, b) in mc.iter().zip(&per_path) {
            assert_eq!(a.mean_square.to_bits(), b.mean_square.to_bits());
        }
        let exact = output_stats(
            &net,
            &StatsRequest {
                estimator: Estimator::Exact,
                ..r.clone()
            },
        )
        .unwrap();
        for (m, e) in mc.iter().zip(&exact) {
            // The sample mean of 64 squares: its standard error is the
            // estimate's own; 3.9 of them is a 99.99 % band.
            let (lo, hi) = m.interval_99.unwrap();
            let se = (hi - lo) / (2.0 * 2.576);
            assert!(
                (m.mean_square - e.mean_square).abs() < 3.9 * se,
                "{}: Monte Carlo {} ± {se}, exact {}",
                m.output,
                m.mean_square,
                e.mean_square
            );
        }
    }

    /// dX/dt = −X·X·0.5 − 0.8 U: a multiplier in the loop, so no matrix
    /// path; one compile reseeded per path gives the recompiled paths' bits.
    const NONLINEAR: &str = "title: t\nmachine: { preset: er1193 }\nelements:\n  - {id: U, kind: noise, intensity: 0, seed: 1}\n  - {id: X, kind: integrator, inputs: [{from: PA}, {from: PB}]}\n  - {id: XX, kind: multiplier, inputs: [{from: X}, {from: X}]}\n  - {id: PA, kind: pot, setting: 0.5, input: XX}\n  - {id: PB, kind: pot, setting: 0.8, input: U}\nrecorder:\n  channels: [{signal: X}]\n";

    #[test]
    fn a_nonlinear_patch_runs_per_path_with_one_compile() {
        let net = net(NONLINEAR);
        let r = StatsRequest {
            input: "U".into(),
            outputs: vec!["X".into()],
            t2: 1.0,
            intensity: Some(1.0),
            estimator: Estimator::MonteCarlo,
            runs: 6,
            seed: 3,
            dt: Some(0.01),
            linearize: false,
        };
        let study = Study::new(&net, &r, 1.0, &[1.0]).unwrap();
        assert!(study.batch(4).unwrap().is_none(), "no matrix path");
        let times = [0.5, 1.0];
        let a = monte_carlo_sums_by(&net, &r, 0..6, &times, PathRun::default()).unwrap();
        let b = monte_carlo_sums_by(&net, &r, 0..6, &times, PathRun::Recompiled).unwrap();
        assert_eq!(a, b);
        assert!(a[1].outputs[0].squares.mean() > 0.0);
    }

    /// dX/dt = +8 X + U: a positive loop that overflows long before 100 s.
    const RUNAWAY: &str = "title: t\nmachine: { preset: er1193 }\nelements:\n  - {id: U, kind: noise, intensity: 0, seed: 1}\n  - {id: X, kind: integrator, inputs: [{from: N, gain: 4}, {from: N, gain: 4}, {from: PB}]}\n  - {id: N, kind: inverter, inputs: [{from: X}]}\n  - {id: PB, kind: pot, setting: 0.8, input: U}\nrecorder:\n  channels: [{signal: X}]\n";

    /// A path whose state overflows ends the batched study with the run's
    /// own error: the element, the time and a hint.
    #[test]
    fn a_non_finite_path_ends_the_batched_study_with_the_runs_error() {
        let net = net(RUNAWAY);
        let r = StatsRequest {
            input: "U".into(),
            outputs: vec!["X".into()],
            t2: 100.0,
            intensity: Some(1.0),
            estimator: Estimator::MonteCarlo,
            runs: 5,
            seed: 3,
            dt: Some(0.01),
            linearize: false,
        };
        let study = Study::new(&net, &r, 1.0, &[100.0]).unwrap();
        assert!(study.batch(4).unwrap().is_some(), "the matrix path");
        let e = monte_carlo_sums_by(&net, &r, 0..5, &[100.0], PathRun::default())
            .unwrap_err()
            .to_string();
        let old = monte_carlo_sums_by(&net, &r, 0..5, &[100.0], PathRun::Recompiled)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("non-finite") && e.contains("positive feedback"),
            "{e}"
        );
        assert_eq!(e, old);
    }
}
