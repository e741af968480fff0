//! `anacomp console`: the operator's console, a local web page (the
//! `anacomp-console` crate does the work; this is its command line).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use crate::common::InputError;

/// Operate the machine from a web page: pots, IC/OP/HOLD, overload lamps, rep-op traces, live 3σ.
#[derive(Args)]
#[command(
    after_help = "Examples:\n  anacomp console patchboards/er1193-fig16.yaml\n  anacomp console patchboards/damped-oscillator.yaml --port 0\n  anacomp console patchboards/er1193-fig16.yaml --observe BM --observe Yd --intensity 3.141592653589793\n\nPrints a URL with a random token (http://127.0.0.1:PORT/?token=…); open it in a browser on\nthis machine. The server listens on 127.0.0.1 only and reads only the patch; \"Save settings\"\nwrites a new patch file beside it (or, after a confirmation, into it). Ctrl-C stops it.\nThe page and its protocol: docs/console.md."
)]
pub struct ConsoleArgs {
    /// The patch file (YAML).
    pub patch: PathBuf,
    #[command(flatten)]
    pub variant: crate::common::VariantArg,
    /// Port on 127.0.0.1 (default: the first free one from 8765; 0: any free port).
    #[arg(long)]
    pub port: Option<u16>,
    /// Target repetitions per second of rep-op.
    #[arg(long, default_value_t = anacomp_console::DEFAULT_RATE)]
    pub rate: f64,
    /// Live statistics: the noise generator where white noise enters (default: the first).
    #[arg(long)]
    pub input: Option<String>,
    /// Live statistics: an output (repeatable, at most 4; default: those the patch squares).
    #[arg(long = "observe", alias = "output", value_name = "AMPLIFIER")]
    pub outputs: Vec<String>,
    /// Live statistics: the input's two-sided intensity q (default: the patch's, or π where it is 0).
    #[arg(long)]
    pub intensity: Option<f64>,
}

pub fn main(a: ConsoleArgs) -> anyhow::Result<ExitCode> {
    let opts = anacomp_console::Options {
        patch: a.patch,
        variant: a.variant.variant,
        port: a.port,
        rate: a.rate,
        input: a.input,
        outputs: a.outputs,
        intensity: a.intensity,
    };
    let mut out = std::io::stdout();
    anacomp_console::run(opts, &mut out).map_err(|e| match e {
        anacomp_console::ConsoleError::Open(o) => {
            let text = o.to_string();
            let text = if text.starts_with("error") {
                text
            } else {
                format!("error: {text}")
            };
            anyhow::Error::from(InputError(text))
        }
        other => anyhow::Error::from(other),
    })?;
    Ok(ExitCode::SUCCESS)
}
