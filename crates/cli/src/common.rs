//! Shared CLI plumbing: loading a patch through every stage with its
//! diagnostics, and mapping errors to exit codes.

use std::path::Path;

use anacomp_netlist::{validate, Netlist, ValidateOptions};
use anacomp_patch::{Diagnostic, Patch, SourceFile};
use anacomp_program::Program;
use clap::Args;

/// The patch or the command line is wrong (exit status 2).
#[derive(Debug)]
pub struct InputError(pub String);

impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for InputError {}

pub fn render_error(e: &anyhow::Error) -> String {
    if let Some(i) = e.downcast_ref::<InputError>() {
        return i.0.trim_end().to_string();
    }
    let mut s = format!("error: {e}");
    for cause in e.chain().skip(1) {
        s.push_str(&format!("\n  caused by: {cause}"));
    }
    s
}

pub fn exit_code(e: &anyhow::Error) -> u8 {
    use anacomp_run::RunError;
    use anacomp_stats::StatsError;
    let run = |r: &RunError| match r {
        RunError::Budget(_) => Some(2),
        RunError::Interrupted { .. } => Some(anacomp_guard::cancel::exit_status()),
        _ => None,
    };
    if e.downcast_ref::<InputError>().is_some()
        || e.downcast_ref::<anacomp_guard::BudgetError>().is_some()
        || e.downcast_ref::<anacomp_guard::OutputIsInput>().is_some()
        || matches!(
            e.downcast_ref::<anacomp_recorder::RecorderError>(),
            Some(
                anacomp_recorder::RecorderError::IsInput(_)
                    | anacomp_recorder::RecorderError::Budget(_)
            )
        )
    {
        return 2;
    }
    if e.downcast_ref::<anacomp_guard::Interrupted>().is_some() {
        return anacomp_guard::cancel::exit_status();
    }
    if let Some(c) = e.downcast_ref::<RunError>().and_then(run) {
        return c;
    }
    if let Some(StatsError::Run(r)) = e.downcast_ref::<StatsError>() {
        if let Some(c) = run(r) {
            return c;
        }
    }
    1
}

/// A budget or interrupt error of a run, as the one-line message the
/// command line prints for it (None for every other run error).
pub fn run_refusal(e: &anacomp_run::RunError, what: &Path) -> Option<anyhow::Error> {
    match e {
        anacomp_run::RunError::Budget(b) => Some(
            InputError(format!(
                "error: {}: {b}",
                anacomp_guard::sanitize(&what.display().to_string())
            ))
            .into(),
        ),
        _ => None,
    }
}

pub struct Loaded {
    pub net: Netlist,
    pub warnings: Vec<Diagnostic>,
    pub file: SourceFile,
}

/// `--variant NAME`, shared by every command that takes a patch: the
/// patch's named overlay NAME is applied before anything else reads it.
#[derive(Args, Clone, Debug, Default)]
pub struct VariantArg {
    /// Use the patch's named variant NAME (`anacomp variants PATCH` lists them).
    #[arg(long = "variant", value_name = "NAME")]
    pub variant: Option<String>,
}

impl VariantArg {
    pub fn name(&self) -> Option<&str> {
        self.variant.as_deref()
    }
}

/// Reads a patch (`-`: from stdin) and applies the named variant, if any.
pub fn load_patch(path: &Path, variant: Option<&str>) -> anyhow::Result<Patch> {
    let patch = if path.as_os_str() == "-" {
        use std::io::Read;
        let mut text = String::new();
        let limit = anacomp_patch::max_patch_bytes();
        std::io::stdin()
            .take(limit + 1)
            .read_to_string(&mut text)
            .map_err(|e| InputError(format!("error: cannot read the patch from stdin: {e}")))?;
        if text.len() as u64 > limit {
            return Err(InputError(format!(
                "error: the patch on stdin is larger than {limit} bytes (raise the limit with --max-patch-size)"
            ))
            .into());
        }
        anacomp_patch::load_str("<stdin>", &text).map_err(|e| InputError(e.to_string()))?
    } else {
        anacomp_patch::load_file(path).map_err(|e| InputError(e.to_string()))?
    };
    match variant {
        None => Ok(patch),
        Some(v) => patch
            .variant(v)
            .map_err(|e| InputError(format!("{e}")).into()),
    }
}

/// Validates a parsed patch; diagnostics go into the error, rendered with source lines.
pub fn validated(patch: &Patch, strict: bool) -> anyhow::Result<Loaded> {
    match validate(patch, ValidateOptions { strict }) {
        Ok((net, warnings)) => Ok(Loaded {
            net,
            warnings,
            file: patch.source.clone(),
        }),
        Err(e) => Err(InputError(e.to_string()).into()),
    }
}

/// Loads and validates a patch (its base board).
pub fn load(path: &Path, strict: bool) -> anyhow::Result<Loaded> {
    load_variant(path, None, strict)
}

/// Loads a patch, applies the named variant if any, and validates the result.
pub fn load_variant(path: &Path, variant: Option<&str>, strict: bool) -> anyhow::Result<Loaded> {
    validated(&load_patch(path, variant)?, strict)
}

pub fn compile(l: &Loaded) -> anyhow::Result<Program> {
    Program::compile(&l.net).map_err(|e| InputError(l.file.render(&e.diagnostic(&l.net))).into())
}

/// A solver or run setting's error in the command line's words (`--dt`).
pub fn solver_error(e: &anacomp_run::SolverError) -> String {
    use anacomp_run::SolverError;
    let flag = |s: &str| format!("--{}", s.replace('_', "-"));
    match e {
        SolverError::NotPositive { name, value } => {
            format!("{} must be a positive number, got {value}", flag(name))
        }
        SolverError::UnknownMethod(_) => e.to_string(),
        SolverError::NotFor { setting, kind } => {
            let takes: Vec<String> = kind.settings().iter().map(|s| flag(s)).collect();
            format!(
                "{} does not apply to {kind}, which takes {}",
                flag(setting),
                takes.join(", ")
            )
        }
    }
}

/// `--method`'s parser: the solver kinds by name.
pub fn parse_solver_kind(s: &str) -> Result<anacomp_run::SolverKind, String> {
    s.parse().map_err(|_| {
        let names: Vec<&str> = anacomp_run::SolverKind::ALL
            .iter()
            .map(|k| k.name())
            .collect();
        format!("methods: {}", names.join(", "))
    })
}

pub fn print_warnings(l: &Loaded) {
    for w in &l.warnings {
        eprint!("{}", l.file.render(w));
    }
}

/// Problem seconds of OP in the patch's mode sequence: the default t2.
pub fn op_seconds(net: &Netlist) -> f64 {
    net.run
        .modes
        .iter()
        .filter(|m| m.mode == anacomp_netlist::Mode::Op)
        .map(|m| m.duration)
        .sum::<f64>()
        / net.run.time_scale
}

/// The max-value sheet as this patch uses it: where an output declares a
/// sheet variable with its own `max:` (an operator's rescaling, such as
/// Figure 16's Ä₁m = 500 for the printed 400), the patch's value wins, so a
/// forward pass sets the pots for the machine as patched.
pub fn max_values_of_patch(
    net: &Netlist,
    sheet: &anacomp_scaling::MaxValues,
) -> anacomp_scaling::MaxValues {
    let mut max = sheet.clone();
    for e in &net.elements {
        if let Some(s) = &e.scale {
            if let Some(v) = &s.variable {
                if max
                    .get(v)
                    .is_some_and(|old| (old - s.max).abs() > 1e-12 * old.abs())
                {
                    let _ = max.set(v, s.max);
                }
            }
        }
    }
    max
}

/// A progress bar over `progress` (counting `unit`, out of `len`), drawn on
/// stderr by a thread while the returned guard lives; none unless stderr is
/// a terminal and `json` is off.
pub fn progress_bar(
    json: bool,
    len: u64,
    unit: &str,
    progress: &anacomp_guard::Progress,
) -> Option<ProgressGuard> {
    use std::io::IsTerminal;
    if json || !std::io::stderr().is_terminal() || !progress.is_watched() {
        return None;
    }
    let bar = indicatif::ProgressBar::new(len);
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{{bar:40}} {{pos}}/{{len}} {unit} {{elapsed}} (eta {{eta}})"
        ))
        .expect("template"),
    );
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let (b, p, s) = (bar.clone(), progress.clone(), stop.clone());
    let thread = std::thread::spawn(move || {
        while !s.load(std::sync::atomic::Ordering::Relaxed) {
            b.set_position(p.get());
            std::thread::sleep(std::time::Duration::from_millis(100));
        }
        b.finish_and_clear();
    });
    Some(ProgressGuard {
        stop,
        thread: Some(thread),
    })
}

/// A spinner with the elapsed time, for work whose length is not known in
/// advance (an estimator, ngspice), on stderr by a thread while the guard
/// lives; none unless stderr is a terminal and `json` is off.
pub fn spinner(json: bool, what: &str) -> Option<ProgressGuard> {
    use std::io::IsTerminal;
    if json || !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = indicatif::ProgressBar::new_spinner();
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!("{{spinner}} {what} {{elapsed}}"))
            .expect("template"),
    );
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let (b, s) = (bar.clone(), stop.clone());
    let thread = std::thread::spawn(move || {
        while !s.load(std::sync::atomic::Ordering::Relaxed) {
            b.tick();
            std::thread::sleep(std::time::Duration::from_millis(100));
        }
        b.finish_and_clear();
    });
    Some(ProgressGuard {
        stop,
        thread: Some(thread),
    })
}

/// Stops and clears a [`progress_bar`] when dropped.
pub struct ProgressGuard {
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Drop for ProgressGuard {
    fn drop(&mut self) {
        self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
