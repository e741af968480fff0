//! The "optimise" button: `anacomp optimize`'s study
//! ([`anacomp_optimize::study`], the same code) of the loaded patch at its
//! current pots, on a thread of its own so the rep-op and the live
//! statistics go on meanwhile. Each iterate (the pots, the objective, the
//! constraints) goes to every tab as it is made; the end reports the
//! optimum, which `optimize_apply` sets on the pots. `optimize_cancel` stops
//! the search after the evaluation in hand.
//!
//! By default it is the study of docs/results.md: minimize 3σ of the
//! trade-study plane's Y output (Figure 16: BM) subject to 3σ of its X
//! output (Ẏ) at most its value now, over the gain pots P14, P18 and P23
//! (a0, a1, g2), each in [0, 1], with the Lyapunov estimator, the
//! statistics set-up's input, q and t2, and the stability constraint of a
//! time-invariant patch unless `allow_unstable`.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anacomp_netlist::Netlist;
use anacomp_optimize::spec::{parse_constraint, parse_quantity, Quantity, SpecError, Stat};
use anacomp_optimize::study::{Pots, Study, StudyRequest};
use anacomp_optimize::{Bound, Evaluation, Flow, Outcome, Variable};
use anacomp_stats::Estimator;
use serde_json::{json, Value};

use crate::live::StatsConfig;
use crate::machine::{Console, Refused};
use crate::protocol::Refusal;

/// The pots the button turns when the page names none: Figure 16's a0, a1, g2.
pub const DEFAULT_POTS: [&str; 3] = ["P14", "P18", "P23"];

/// COBYLA's evaluation budget, as `anacomp optimize`'s default.
pub const MAX_EVALS: usize = 400;

/// What the page asked for (every field optional).
#[derive(Debug, Clone, Default)]
pub struct Ask {
    pub minimize: Option<String>,
    pub subject_to: Option<Vec<String>>,
    pub over: Option<Vec<String>>,
    pub allow_unstable: bool,
}

/// An optimisation in progress.
pub(crate) struct Running {
    pub run: u64,
    pub cancel: Arc<AtomicBool>,
    pub thread: Option<std::thread::JoinHandle<()>>,
}

/// The last optimum found, ready to apply.
#[derive(Debug, Clone)]
pub(crate) struct Optimum {
    pub run: u64,
    pub pots: Vec<String>,
    pub x: Vec<f64>,
}

/// The optimiser's part of the machine state.
#[derive(Default)]
pub(crate) struct OptState {
    pub next_run: u64,
    pub running: Option<Running>,
    pub optimum: Option<Optimum>,
}

/// A constraint to resolve on the thread: given, or "at most its value now".
#[derive(Debug, Clone)]
enum Limit {
    Given(Bound),
    Now,
}

/// The request resolved on the machine's state, before the thread starts.
pub(crate) struct Plan {
    net: Netlist,
    cfg: StatsConfig,
    minimize: Quantity,
    subject_to: Vec<(Quantity, Limit)>,
    pots: Vec<String>,
    allow_unstable: bool,
}

fn spec_refusal(e: SpecError) -> Refused {
    Refused::new(
        Refusal::BadValue,
        format!("{} `{}`: {} ({})", e.flag, e.text, e.message, e.hint),
    )
}

fn three_sigma(output: &str) -> Quantity {
    Quantity {
        stat: Stat::ThreeSigma,
        output: output.to_string(),
        at: 0,
    }
}

/// Resolves `ask` on the patch at its current pots and the statistics set-up.
pub(crate) fn plan(net: Netlist, cfg: &StatsConfig, ask: Ask) -> Result<Plan, Refused> {
    if cfg.input.is_empty() || cfg.outputs.is_empty() {
        return Err(Refused::new(
            Refusal::BadValue,
            "nothing to optimise: the statistics have no input or no outputs",
        ));
    }
    let minimize = match &ask.minimize {
        Some(t) => parse_quantity("minimize", t, t, 0).map_err(spec_refusal)?,
        None => three_sigma(cfg.outputs.get(1).unwrap_or(&cfg.outputs[0])),
    };
    let subject_to: Vec<(Quantity, Limit)> = match &ask.subject_to {
        Some(list) => list
            .iter()
            .map(|t| parse_constraint(t).map(|(q, b)| (q, Limit::Given(b))))
            .collect::<Result<_, _>>()
            .map_err(spec_refusal)?,
        None if cfg.outputs.len() >= 2 => vec![(three_sigma(&cfg.outputs[0]), Limit::Now)],
        None => Vec::new(),
    };
    for q in std::iter::once(&minimize).chain(subject_to.iter().map(|c| &c.0)) {
        if net.find(&q.output).is_none() {
            return Err(Refused::new(
                Refusal::Unknown,
                format!("no element `{}` to optimise", q.output),
            ));
        }
    }
    let pots: Vec<String> = match ask.over {
        Some(v) if !v.is_empty() => v,
        Some(_) => {
            return Err(Refused::new(
                Refusal::BadValue,
                "name at least one pot to optimise over",
            ))
        }
        None => DEFAULT_POTS.iter().map(|s| s.to_string()).collect(),
    };
    if pots.len() > 8 {
        return Err(Refused::new(
            Refusal::BadValue,
            format!(
                "at most 8 pots at once, not {} (the grid and the search grow with each)",
                pots.len()
            ),
        ));
    }
    for (i, p) in pots.iter().enumerate() {
        if pots[..i].contains(p) {
            return Err(Refused::new(
                Refusal::BadValue,
                format!("pot {p} is named twice"),
            ));
        }
    }
    Pots::new(net.clone(), &pots).map_err(|e| {
        Refused::new(
            Refusal::Unknown,
            format!("{e}: the optimiser turns pots (by id, e.g. P23)"),
        )
    })?;
    Ok(Plan {
        net,
        cfg: cfg.clone(),
        minimize,
        subject_to,
        pots,
        allow_unstable: ask.allow_unstable,
    })
}

fn label(q: &Quantity) -> String {
    format!("{} {}", q.stat.label(), q.output)
}

fn units(net: &Netlist, o: &str) -> String {
    net.find(o)
        .and_then(|i| net.element(i).scale.as_ref())
        .map(|s| s.units.clone())
        .unwrap_or_else(|| "MU".into())
}

fn point(e: &Evaluation) -> Value {
    json!({
        "x": e.x, "objective": e.objective, "constraints": e.constraints,
        "feasible": e.feasible, "error": e.error,
    })
}

impl Plan {
    fn request(
        &self,
        subject_to: Vec<(Quantity, Bound)>,
        variables: Vec<Variable>,
    ) -> StudyRequest {
        StudyRequest {
            input: self.cfg.input.clone(),
            intensity: Some(self.cfg.intensity),
            t2: self.cfg.t2,
            estimator: Estimator::Lyapunov,
            dt: None,
            minimize: self.minimize.clone(),
            subject_to,
            variables,
            max_evals: MAX_EVALS,
            allow_unstable: self.allow_unstable,
        }
    }

    /// The search, on the optimiser's thread: events out through `console`.
    fn run(self, console: &Console, run: u64, cancel: &AtomicBool) -> Result<Outcome, String> {
        let pots = Pots::new(self.net.clone(), &self.pots).map_err(|e| e.to_string())?;
        let variables: Vec<Variable> = self
            .pots
            .iter()
            .zip(pots.current())
            .map(|(n, s)| Variable {
                name: n.clone(),
                lo: 0.0,
                hi: 1.0,
                start: s.clamp(0.0, 1.0),
            })
            .collect();
        // "At most its value now": the value the study itself computes at
        // the start, so the start is feasible to the last bit.
        let open: Vec<(Quantity, Bound)> = self
            .subject_to
            .iter()
            .map(|(q, l)| {
                let b = match l {
                    Limit::Given(b) => *b,
                    Limit::Now => Bound::AtMost(f64::INFINITY),
                };
                (q.clone(), b)
            })
            .collect();
        let subject_to = if self.subject_to.iter().any(|c| matches!(c.1, Limit::Now)) {
            let probe = Study::new(
                &self.net,
                &pots,
                self.request(open.clone(), variables.clone()),
            )
            .map_err(|e| e.to_string())?;
            let start: Vec<f64> = variables.iter().map(|v| v.start).collect();
            let (_, now) = probe.evaluate(&start).map_err(|e| e.to_string())?;
            open.into_iter()
                .zip(&self.subject_to)
                .enumerate()
                .map(|(k, ((q, b), (_, l)))| match l {
                    Limit::Now => (q, Bound::AtMost(now[k])),
                    Limit::Given(_) => (q, b),
                })
                .collect()
        } else {
            open
        };
        let request = self.request(subject_to.clone(), variables.clone());
        let study = Study::new(&self.net, &pots, request).map_err(|e| e.to_string())?;
        let stable = study.stability_constrained();
        console.broadcast(json!({
            "type": "optimize", "event": "start", "run": run,
            "over": self.pots,
            "bounds": variables.iter().map(|v| [v.lo, v.hi]).collect::<Vec<_>>(),
            "start": variables.iter().map(|v| v.start).collect::<Vec<_>>(),
            "minimize": {"label": label(&self.minimize), "output": self.minimize.output, "units": units(&self.net, &self.minimize.output)},
            "subject_to": subject_to.iter().map(|(q, b)| {
                let (op, limit) = match b { Bound::AtMost(v) => ("<=", *v), Bound::AtLeast(v) => (">=", *v) };
                json!({"label": label(q), "output": q.output, "units": units(&self.net, &q.output), "op": op, "limit": limit})
            }).collect::<Vec<_>>(),
            "stability": stable,
            "estimator": "lyapunov",
            "input": self.cfg.input, "intensity": self.cfg.intensity, "t2": self.cfg.t2,
        }));
        let mut k = 0usize;
        let mut best: Option<f64> = None;
        let outcome = study
            .minimize_observed(|e| {
                if e.feasible {
                    best = Some(best.map_or(e.objective, |b: f64| b.min(e.objective)));
                }
                console.broadcast(json!({
                    "type": "optimize", "event": "iterate", "run": run, "k": k,
                    "point": point(e), "best": best,
                }));
                k += 1;
                if cancel.load(Ordering::SeqCst) || console.lock().shutdown {
                    Flow::Stop
                } else {
                    Flow::Continue
                }
            })
            .map_err(|e| e.to_string())?;
        Ok(outcome)
    }
}

impl Console {
    /// Starts an optimisation (refused while one runs); answers at once.
    pub(crate) fn start_optimise(self: &Arc<Self>, ask: Ask) -> Result<u64, Refused> {
        let mut st = self.lock();
        if let Some(r) = &st.opt.running {
            return Err(Refused::new(
                Refusal::Busy,
                format!(
                    "optimisation {} is running: cancel it (optimize_cancel) or wait for its end",
                    r.run
                ),
            ));
        }
        let plan = plan(st.current_net(), &st.stats, ask)?;
        st.opt.next_run += 1;
        let run = st.opt.next_run;
        let cancel = Arc::new(AtomicBool::new(false));
        let (c, flag) = (self.clone(), cancel.clone());
        let thread = std::thread::Builder::new()
            .name("optimise".into())
            .spawn(move || {
                let pots = plan.pots.clone();
                let result = plan.run(&c, run, &flag);
                let mut st = c.lock();
                if st.opt.running.as_ref().is_some_and(|r| r.run == run) {
                    st.opt.running = None;
                }
                let msg = match result {
                    Ok(o) => {
                        if let Some(b) = &o.best {
                            st.opt.optimum = Some(Optimum {
                                run,
                                pots: pots.clone(),
                                x: b.x.clone(),
                            });
                        }
                        json!({
                            "type": "optimize", "event": "done", "run": run,
                            "status": o.status, "cancelled": o.cancelled,
                            "evaluations": o.path.len(), "over": pots,
                            "start": o.path.first().map(point),
                            "optimum": o.best.as_ref().map(point),
                        })
                    }
                    Err(m) => {
                        json!({"type": "optimize", "event": "error", "run": run, "message": m})
                    }
                };
                drop(st);
                c.broadcast(msg);
            })
            .map_err(|e| Refused::new(Refusal::Io, format!("cannot start the optimiser: {e}")))?;
        st.opt.running = Some(Running {
            run,
            cancel,
            thread: Some(thread),
        });
        Ok(run)
    }

    pub(crate) fn cancel_optimise(&self) -> Result<u64, Refused> {
        let st = self.lock();
        match &st.opt.running {
            Some(r) => {
                r.cancel.store(true, Ordering::SeqCst);
                Ok(r.run)
            }
            None => Err(Refused::new(
                Refusal::BadValue,
                "no optimisation is running",
            )),
        }
    }

    /// Sets the pots to the last optimum found.
    pub(crate) fn apply_optimum(&self) -> Result<u64, Refused> {
        let mut st = self.lock();
        let Some(o) = st.opt.optimum.clone() else {
            return Err(Refused::new(
                Refusal::BadValue,
                "no optimum to apply: run the optimiser first",
            ));
        };
        let idx: Vec<usize> = o
            .pots
            .iter()
            .map(|p| {
                st.pots
                    .iter()
                    .position(|&id| st.net.name(id) == p)
                    .ok_or_else(|| {
                        Refused::new(
                            Refusal::Unknown,
                            format!(
                                "no pot `{p}` in this variant: the optimum was found on another"
                            ),
                        )
                    })
            })
            .collect::<Result<_, _>>()?;
        for (&i, &v) in idx.iter().zip(&o.x) {
            st.settings[i] = v;
        }
        self.settings_changed(&mut st);
        for (p, &v) in o.pots.iter().zip(&o.x) {
            self.broadcast(json!({
                "type": "pot", "pot": p, "value": v, "settings": st.settings_version
            }));
        }
        Ok(o.run)
    }

    /// Stops a running optimisation and waits for its thread (at shutdown).
    pub fn join_optimiser(&self) {
        let handle = {
            let mut st = self.lock();
            st.opt.running.as_mut().and_then(|r| {
                r.cancel.store(true, Ordering::SeqCst);
                r.thread.take()
            })
        };
        if let Some(h) = handle {
            let _ = h.join();
        }
    }
}
