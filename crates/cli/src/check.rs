//! `anacomp check`: validation only, of the board and of every named variant.

use std::borrow::Cow;
use std::path::PathBuf;
use std::process::ExitCode;

use anacomp_netlist::{ElementKind, UNITS_NOT_DECLARED};
use anacomp_patch::{Diagnostic, Patch};
use clap::Args;

use crate::common::{self, InputError};

/// Validate a patch file (and each of its variants) without running it.
#[derive(Args)]
#[command(
    after_help = "Examples:\n  anacomp check patchboards/er1193-fig16.yaml\n  anacomp check patchboards/er1193-fig16.yaml --variant appendix-signs\n\nWithout --variant the board and every variant of its `variants:` section are checked.\nExit status 0 when all are clean (warnings are printed but allowed), 2 with diagnostics otherwise."
)]
pub struct CheckArgs {
    /// The patch file (YAML).
    pub patch: PathBuf,
    /// Check only this variant.
    #[command(flatten)]
    pub variant: common::VariantArg,
    /// Treat algebraic loops as errors.
    #[arg(long)]
    pub strict: bool,
}

pub fn main(a: CheckArgs) -> anyhow::Result<ExitCode> {
    let file = common::load_patch(&a.patch, None)?;
    let section = file.variant_section_problems();
    if !section.is_empty() {
        return Err(InputError(file.source.render_all(&section)).into());
    }
    // The board itself is borrowed, not copied: a large patch is most of
    // the command's memory.
    let boards: Vec<(Option<&str>, Cow<Patch>)> = match a.variant.name() {
        Some(v) => vec![(Some(v), Cow::Owned(common::load_patch(&a.patch, Some(v))?))],
        None => {
            let mut b = vec![(None, Cow::Borrowed(&file))];
            for v in file.variant_names() {
                let p = file.variant(v).map_err(|e| {
                    InputError(format!(
                        "{e}\nerror: variant `{v}` of {} does not apply",
                        a.patch.display()
                    ))
                })?;
                b.push((Some(v), Cow::Owned(p)));
            }
            b
        }
    };
    // With variants, a failure says which board it was; a plain patch's
    // diagnostics already name it.
    let several = boards.len() > 1 || a.variant.name().is_some();
    for (v, p) in &boards {
        let what = match v {
            Some(v) => format!("{} --variant {v}", a.patch.display()),
            None => a.patch.display().to_string(),
        };
        let checked = check_one(p, a.strict).map_err(|e| match e.downcast::<InputError>() {
            Ok(InputError(m)) if several => {
                anyhow::Error::from(InputError(format!("{m}\nerror: {what} does not check")))
            }
            Ok(e) => anyhow::Error::from(e),
            Err(e) => e,
        })?;
        println!("{what}: ok — {checked}");
    }
    Ok(ExitCode::SUCCESS)
}

/// Validates, compiles and settles the ICs of one board; the inventory line.
fn check_one(p: &Patch, strict: bool) -> anyhow::Result<String> {
    let l = common::validated(p, strict)?;
    common::print_warnings(&l);
    let hints = units_hints(p);
    for h in &hints {
        eprint!("{}", l.file.render(h));
    }
    let prog = common::compile(&l)?;
    // IC mode must settle: an IC input that depends on the integrators it sets
    // is a wiring error the operator finds before pressing OP.
    let mut ws = prog.new_workspace();
    let mut y = vec![0.0; prog.n_states()];
    if let Err(e) = prog.initial_state(&mut ws, &mut y) {
        // As `run` reports it (exit 1): the patch is well formed, its ICs fail to evaluate.
        anyhow::bail!(
            "{}: setting the ICs at t = 0: {e}",
            anacomp_guard::sanitize(&p.source.name)
        );
    }
    let n = &l.net;
    let count = |k: ElementKind| n.elements.iter().filter(|e| e.kind() == k).count();
    // The inventory names every kind present, in the order of an operator's sheet.
    let inventory: Vec<String> = ElementKind::ALL
        .iter()
        .filter_map(|&k| {
            let c = count(k);
            (c > 0).then(|| format!("{c} {k}{}", if c == 1 { "" } else { "s" }))
        })
        .collect();
    let plotters = match n.plotters.len() {
        0 => String::new(),
        1 => ", 1 X-Y plotter".to_string(),
        k => format!(", {k} X-Y plotters"),
    };
    Ok(format!(
        "{} elements ({}), {} channels{plotters}, {} warning(s)",
        n.elements.len(),
        inventory.join(", "),
        n.channels.len(),
        l.warnings.len() + hints.len()
    ))
}

/// An output or a channel with a `max:` but no `units:` records physical
/// values whose units nobody wrote down: its charts say "units not
/// declared", and `check` says how to name them.
fn units_hints(p: &Patch) -> Vec<Diagnostic> {
    let blank = |u: &Option<String>| u.as_deref().is_none_or(|u| u.trim().is_empty());
    let hint = |what: String, id: &str, max: &anacomp_patch::Sp<f64>| {
        Diagnostic::warning(
            "no-units",
            format!(
                "{what} has `max: {}` but no `units:`; its traces are physical values, charted as \"{UNITS_NOT_DECLARED}\"",
                max.value
            ),
            max.loc,
        )
        .element(id)
        .hint("add `units:` (e.g. `units: N*m`) so charts and CSV headers name them")
    };
    let mut out = Vec::new();
    for e in &p.file.elements.value {
        let e = &e.value;
        if let (Some(max), true) = (&e.max, blank(&e.units)) {
            out.push(hint(format!("output `{}`", e.id.value), &e.id.value, max));
        }
    }
    for c in p.file.recorder.iter().flat_map(|r| &r.channels) {
        let c = &c.value;
        if let (Some(max), true) = (&c.max, blank(&c.units)) {
            let s = &c.signal.value;
            out.push(hint(format!("the channel of `{s}`"), s, max));
        }
    }
    out
}
