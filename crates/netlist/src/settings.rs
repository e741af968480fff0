//! The machine profile and the run settings of a patch: the validator's
//! phases that resolve a preset with its overrides, and the solver, sampling,
//! time scale, noise clock and mode sequence with their defaults.

use anacomp_ode::{positive, Solver, SolverArgs, SolverKind};
use anacomp_patch::{Diagnostic, MachineProfile, MachineSpec, ModeSpec, RunSpec, Sp, PRESETS};

use crate::model::{Mode, ModeSegment, RunConfig};
use crate::validate::Validator;

impl Validator<'_> {
    pub(crate) fn resolve_machine(&mut self, spec: &Sp<MachineSpec>) -> Option<MachineProfile> {
        let m = &spec.value;
        let mut profile = match &m.preset {
            Some(p) => match MachineProfile::preset(&p.value) {
                Some(prof) => Some(prof),
                None => {
                    let names: Vec<&str> = PRESETS.iter().map(|p| p.0).collect();
                    self.err(
                        Diagnostic::error(
                            "unknown-preset",
                            format!("unknown machine preset `{}`", p.value),
                            p.loc,
                        )
                        .hint(format!(
                            "presets: {}; or give reference_volts, gains and overload",
                            names.join(", ")
                        )),
                    );
                    return None;
                }
            },
            None => None,
        };
        if profile.is_none() {
            let missing: Vec<&str> = [
                ("reference_volts", m.reference_volts.is_none()),
                ("gains", m.gains.is_none()),
            ]
            .iter()
            .filter(|x| x.1)
            .map(|x| x.0)
            .collect();
            if !missing.is_empty() {
                self.err(
                    Diagnostic::error(
                        "machine-incomplete",
                        format!("the machine profile lacks {}", missing.join(" and ")),
                        spec.loc,
                    )
                    .hint(
                        "name a preset (`preset: er1193`) or give reference_volts, gains and overload",
                    ),
                );
                return None;
            }
            profile = Some(MachineProfile {
                name: "custom".into(),
                reference_volts: 0.0,
                gains: Vec::new(),
                overload: 1.0,
            });
        }
        let mut p = profile?;
        if let Some(v) = &m.reference_volts {
            if !(v.value > 0.0 && v.value.is_finite()) {
                self.err(Diagnostic::error(
                    "bad-value",
                    format!("reference_volts {} must be positive", v.value),
                    v.loc,
                ));
            }
            p.reference_volts = v.value;
        }
        if let Some(g) = &m.gains {
            if g.value.is_empty() || g.value.iter().any(|x| !(*x > 0.0 && x.is_finite())) {
                self.err(
                    Diagnostic::error(
                        "bad-value",
                        "gains must be a non-empty list of positive numbers",
                        g.loc,
                    )
                    .hint("for example gains: [1, 4, 10]"),
                );
            }
            p.gains = g.value.clone();
        }
        if let Some(o) = &m.overload {
            if !(o.value > 0.0 && o.value.is_finite()) {
                self.err(Diagnostic::error(
                    "bad-value",
                    format!("overload {} must be positive", o.value),
                    o.loc,
                ));
            }
            p.overload = o.value;
        }
        Some(p)
    }

    /// The run settings: the solver, sampling, time scale, noise clock and
    /// modes, each default filled in.
    pub(crate) fn resolve_run(&mut self, spec: Option<&Sp<RunSpec>>) -> RunConfig {
        let default = RunSpec::default();
        let r = spec.map(|s| &s.value).unwrap_or(&default);
        let (solver, solver_args) = self.resolve_solver(r);
        let dt = solver_args.dt.unwrap_or(SolverArgs::DEFAULT_DT);
        let sample = self.positive(&r.sample, "sample", RunConfig::DEFAULT_SAMPLE);
        let time_scale = self.positive(&r.time_scale, "time_scale", 1.0);
        let noise_clock = self.positive(&r.noise_clock, "noise_clock", dt);
        let modes = match &r.modes {
            None => vec![
                ModeSegment {
                    mode: Mode::Ic,
                    duration: 0.0,
                },
                ModeSegment {
                    mode: Mode::Op,
                    duration: RunConfig::DEFAULT_OP_SECONDS * time_scale,
                },
            ],
            Some(list) => self.resolve_modes(list),
        };
        RunConfig {
            solver,
            solver_args,
            sample,
            time_scale,
            noise_clock,
            modes,
            time_axis: r.time_axis.clone(),
        }
    }

    /// A positive setting, or its default after a located error.
    fn positive(&mut self, x: &Option<Sp<f64>>, name: &'static str, default: f64) -> f64 {
        let Some(v) = x else {
            return default;
        };
        match positive(name, v.value) {
            Ok(v) => v,
            Err(_) => {
                self.err(
                    Diagnostic::error(
                        "bad-value",
                        format!("run `{name}` must be a positive number, not {}", v.value),
                        v.loc,
                    )
                    .hint(format!("the default is {default}")),
                );
                default
            }
        }
    }

    /// The patch's solver: its method and settings, every bad value an
    /// error at its own line. Returns the solver and the settings with
    /// their defaults filled in, whichever method they belong to, so a
    /// command line that switches method still finds the patch's.
    fn resolve_solver(&mut self, r: &RunSpec) -> (Solver, SolverArgs) {
        let kind = r
            .method
            .as_ref()
            .and_then(|m| match m.value.parse::<SolverKind>() {
                Ok(k) => Some(k),
                Err(e) => {
                    let methods: Vec<&str> = SolverKind::ALL.iter().map(|k| k.summary()).collect();
                    self.err(
                        Diagnostic::error("bad-value", e.to_string(), m.loc)
                            .hint(format!("methods: {}", methods.join(", "))),
                    );
                    None
                }
            });
        let args = SolverArgs {
            kind: Some(kind.unwrap_or(SolverKind::Rk4)),
            dt: Some(self.positive(&r.dt, "dt", SolverArgs::DEFAULT_DT)),
            rtol: Some(self.positive(&r.rtol, "rtol", SolverArgs::DEFAULT_RTOL)),
            atol: Some(self.positive(&r.atol, "atol", SolverArgs::DEFAULT_ATOL)),
            max_step: r
                .max_step
                .as_ref()
                .map(|_| self.positive(&r.max_step, "max_step", f64::MAX)),
        };
        let solver = Solver::new(&args).expect("each setting checked above");
        (solver, args)
    }

    fn resolve_modes(&mut self, list: &Sp<Vec<Sp<ModeSpec>>>) -> Vec<ModeSegment> {
        if list.value.is_empty() {
            self.err(
                Diagnostic::error("bad-value", "the mode sequence is empty", list.loc)
                    .hint("for example modes: [{mode: op, duration: 10}]"),
            );
        }
        list.value
            .iter()
            .map(|m| {
                let mode = match m.value.mode.value.as_str() {
                    "ic" | "IC" => Mode::Ic,
                    "op" | "OP" => Mode::Op,
                    "hold" | "HOLD" => Mode::Hold,
                    other => {
                        self.err(
                            Diagnostic::error(
                                "bad-value",
                                format!("unknown mode `{other}`"),
                                m.value.mode.loc,
                            )
                            .hint("modes are ic, op and hold"),
                        );
                        Mode::Op
                    }
                };
                let d = m.value.duration.value;
                if !(d >= 0.0 && d.is_finite()) {
                    self.err(Diagnostic::error(
                        "bad-value",
                        format!("mode duration {d} must be ≥ 0"),
                        m.value.duration.loc,
                    ));
                }
                ModeSegment {
                    mode,
                    duration: d.max(0.0),
                }
            })
            .collect()
    }
}
