//! `anacomp draw`: a patch as an analog-computer diagram — amplifier
//! triangles, the integrator symbol, pot circles with their numbers,
//! multiplier boxes, signal arrows — as Graphviz DOT, rendered to SVG or PNG
//! when Graphviz is installed.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

use anacomp_netlist::{ElementKind, Ic, Netlist, Part};
use anyhow::Context;
use clap::Args;

use crate::common::{self, InputError};

/// Draw a patch as an analog-computer diagram.
#[derive(Args)]
#[command(
    after_help = "Examples:\n  anacomp draw patchboards/er1193-fig16.yaml -o fig16.svg\n  anacomp draw patchboards/er1193-fig1.yaml -o fig1.dot\n\nSVG and PNG need Graphviz (`dot`) on the PATH; without it the DOT text is written\nbeside the requested file and the command says so."
)]
pub struct DrawArgs {
    /// The patch file (YAML).
    pub patch: PathBuf,
    #[command(flatten)]
    pub variant: common::VariantArg,
    /// Output: .svg, .png or .dot.
    #[arg(
        short = 'o',
        long = "output-file",
        alias = "output",
        value_name = "FILE"
    )]
    pub out: PathBuf,
}

fn esc(s: &str) -> String {
    s.replace('\\', "\\\\").replace('"', "\\\"")
}

/// A pot setting as an operator reads the dial: four decimals, trailing
/// zeros dropped (the patch keeps every digit).
fn dial(x: f64) -> String {
    let s = format!("{x:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s.is_empty() || s == "-" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// The DOT text of a netlist.
pub fn dot(net: &Netlist) -> String {
    let mut d = String::new();
    let _ = writeln!(d, "digraph patch {{");
    let _ = writeln!(d, "  graph [rankdir=LR, label=\"{}\", labelloc=t, fontname=\"DejaVu Sans\", fontsize=18, nodesep=0.25, ranksep=0.5];", esc(&net.title));
    let _ = writeln!(d, "  node [fontname=\"DejaVu Sans\", fontsize=11];");
    let _ = writeln!(
        d,
        "  edge [fontname=\"DejaVu Sans\", fontsize=9, arrowsize=0.6];"
    );
    // Nodes grouped by the equation they serve, one frame each, as the
    // report's diagrams group the amplifiers of one equation.
    let mut groups: Vec<(Option<String>, Vec<String>)> = Vec::new();
    for e in &net.elements {
        let var = e
            .scale
            .as_ref()
            .and_then(|s| s.variable.clone())
            .map(|v| format!("\\n{}", esc(&v)))
            .unwrap_or_default();
        let (shape, label, extra) = match &e.part {
            Part::Summer { .. } => (
                "triangle",
                format!("Σ {}{var}", esc(&e.name)),
                "orientation=270, style=filled, fillcolor=\"#fff4d6\"",
            ),
            Part::Inverter { .. } => (
                "triangle",
                format!("−1 {}", esc(&e.name)),
                "orientation=270, style=filled, fillcolor=\"#f2f2f2\", width=0.6, height=0.5",
            ),
            Part::Integrator { ic, .. } => {
                let ic = match ic {
                    Ic::Value(v) if *v != 0.0 => format!("\\nIC {}", dial(*v)),
                    Ic::Value(_) => String::new(),
                    Ic::From(s) => format!("\\nIC −{}", esc(net.name(*s))),
                };
                // The integrator symbol: a triangle with the integral sign and a
                // double outline standing for the feedback capacitor.
                (
                    "triangle",
                    format!("∫ {}{var}{ic}", esc(&e.name)),
                    "orientation=270, peripheries=2, style=filled, fillcolor=\"#dcebff\"",
                )
            }
            Part::Pot {
                number, setting, ..
            } => {
                let n = number
                    .map(|n| format!("({n})"))
                    .unwrap_or_else(|| esc(&e.name));
                (
                    "circle",
                    format!("{n}\\n{}", dial(*setting)),
                    "width=0.55, fixedsize=true, fontsize=9",
                )
            }
            Part::Multiplier { .. } => (
                "box",
                format!("× {}", esc(&e.name)),
                "style=filled, fillcolor=\"#e8f5e0\"",
            ),
            Part::Function { .. } => (
                "box",
                format!("f(x) {}", esc(&e.name)),
                "style=\"rounded,filled\", fillcolor=\"#f3e6ff\"",
            ),
            Part::Noise { intensity, .. } => (
                "doublecircle",
                format!("noise\\n{}\\nq={intensity}", esc(&e.name)),
                "fontsize=9",
            ),
            Part::Reference { value } => (
                "plaintext",
                format!("{}REF", if *value < 0.0 { "−" } else { "+" }),
                "",
            ),
            Part::TimeBase { .. } => ("box", format!("t {}", esc(&e.name)), "style=dashed"),
            // The comparator symbol: a pentagon pointing right (a triangle
            // with a flat tip) carrying the relay's step and its band.
            Part::Comparator { hysteresis, .. } => (
                "house",
                if *hysteresis > 0.0 {
                    format!("⎍ {}\n±{}", esc(&e.name), dial(*hysteresis))
                } else {
                    format!("⎍ {}", esc(&e.name))
                },
                "orientation=270, style=filled, fillcolor=\"#ffe0e0\"",
            ),
            // Relay contacts: a box with the changeover arm; its inputs are
            // drawn in order (+1 contact, −1 contact, then the comparator).
            Part::Switch { .. } => (
                "box",
                format!("⇋ {}\n+1 │ −1", esc(&e.name)),
                "style=filled, fillcolor=\"#ffe0e0\"",
            ),
            // A summer with its diode bounds.
            Part::Limiter { lo, hi, .. } => (
                "triangle",
                format!("Σ⊐ {}{var}\n[{}, {}]", esc(&e.name), dial(*lo), dial(*hi)),
                "orientation=270, style=filled, fillcolor=\"#fff4d6\", peripheries=2",
            ),
            Part::TrackHold { .. } => (
                "box",
                format!("T/H {}{var}", esc(&e.name)),
                "style=\"filled,diagonals\", fillcolor=\"#dcebff\"",
            ),
        };
        let tooltip = [
            e.provenance.definition.as_deref(),
            e.provenance.equation.as_deref(),
        ]
        .into_iter()
        .flatten()
        .collect::<Vec<_>>()
        .join(" — ");
        let line = format!(
            "\"{}\" [shape={shape}, label=\"{label}\", tooltip=\"{}\"{}{extra}];",
            esc(&e.name),
            esc(&tooltip),
            if extra.is_empty() { "" } else { ", " }
        );
        let eq = e.provenance.equation.clone();
        match groups.iter_mut().find(|g| g.0 == eq) {
            Some(g) => g.1.push(line),
            None => groups.push((eq, vec![line])),
        }
    }
    for (k, (eq, lines)) in groups.iter().enumerate() {
        match eq {
            Some(eq) => {
                let _ = writeln!(
                    d,
                    "  subgraph cluster_{k} {{\n    label=\"{}\"; labeljust=l; style=rounded; color=\"#b0a890\"; fontsize=12;",
                    esc(eq)
                );
                for l in lines {
                    let _ = writeln!(d, "    {l}");
                }
                let _ = writeln!(d, "  }}");
            }
            None => {
                for l in lines {
                    let _ = writeln!(d, "  {l}");
                }
            }
        }
    }
    for e in &net.elements {
        let to = esc(&e.name);
        for i in e.part.inputs() {
            let from = esc(net.name(i.source));
            if has_gain_list(e.kind()) {
                let label = if i.gain != 1.0 {
                    format!(", headlabel=\"{}\"", i.gain)
                } else {
                    String::new()
                };
                let label = label.trim_start_matches(", ");
                let _ = writeln!(d, "  \"{from}\" -> \"{to}\" [{label}];");
            } else {
                let _ = writeln!(d, "  \"{from}\" -> \"{to}\";");
            }
        }
        if let Some(s) = e.part.ic_source() {
            let _ = writeln!(
                d,
                "  \"{}\" -> \"{to}\" [style=dotted, label=\"IC\"];",
                esc(net.name(s))
            );
        }
    }
    let _ = writeln!(d, "}}");
    d
}

/// Kinds whose inputs are a list with gains, drawn with a gain label; the
/// others' arrows are plain.
fn has_gain_list(kind: ElementKind) -> bool {
    match kind {
        ElementKind::Summer
        | ElementKind::Integrator
        | ElementKind::Comparator
        | ElementKind::Limiter => true,
        ElementKind::Switch | ElementKind::TrackHold => false,
        ElementKind::Inverter
        | ElementKind::Pot
        | ElementKind::Multiplier
        | ElementKind::Function
        | ElementKind::Noise
        | ElementKind::Reference
        | ElementKind::TimeBase => false,
    }
}

pub fn main(a: DrawArgs) -> anyhow::Result<ExitCode> {
    let l = common::load_variant(&a.patch, a.variant.name(), false)?;
    let text = dot(&l.net);
    let ext = a
        .out
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    match ext.as_str() {
        "dot" | "gv" => {
            anacomp_recorder::write_atomic(&a.out, text.as_bytes())?;
            println!("wrote {}", a.out.display());
        }
        "svg" | "png" => match render(&text, &ext, &a.out)? {
            true => println!("wrote {}", a.out.display()),
            false => {
                let dot_path = a.out.with_extension("dot");
                anacomp_recorder::write_atomic(&dot_path, text.as_bytes())?;
                eprintln!(
                    "Graphviz (`dot`) is not installed, so {} was not rendered; wrote the DOT text to {} instead \
                     (install Graphviz and run `dot -T{ext} {} -o {}`)",
                    a.out.display(),
                    dot_path.display(),
                    dot_path.display(),
                    a.out.display()
                );
            }
        },
        other => {
            return Err(InputError(format!(
                "error: cannot draw to `.{other}`: use an output file ending in .svg, .png or .dot"
            ))
            .into());
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Renders DOT through Graphviz; false when Graphviz is not installed.
fn render(text: &str, format: &str, out: &Path) -> anyhow::Result<bool> {
    use std::io::Write;
    let child = Command::new("dot")
        .arg(format!("-T{format}"))
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn();
    let mut child = match child {
        Ok(c) => c,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(false),
        Err(e) => return Err(e).context("starting Graphviz"),
    };
    child
        .stdin
        .take()
        .expect("piped")
        .write_all(text.as_bytes())
        .context("writing to Graphviz")?;
    let output = child.wait_with_output().context("waiting for Graphviz")?;
    if !output.status.success() {
        anyhow::bail!(
            "Graphviz failed: {}",
            String::from_utf8_lossy(&output.stderr)
        );
    }
    anacomp_recorder::write_atomic(out, &output.stdout)?;
    Ok(true)
}
