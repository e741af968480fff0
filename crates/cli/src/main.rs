//! The `anacomp` command: the last stage of the pipeline, where patch files
//! come in and traces, charts and summaries go out.
//!
//! Exit status: 0 success; 1 the run failed (non-finite values, a loop that
//! would not converge, an output that could not be written); 2 the patch or
//! the command line is wrong (or asks for more than the resource budget);
//! 3 the run was halted on an overload; 130 interrupted (Ctrl-C).

mod adjoint;
mod check;
mod claims;
mod common;
mod console;
mod draw;
mod knobs;
mod manifest;
mod merge;
mod optimize;
mod pots;
mod run;
mod scale;
mod shard;
mod sheets;
mod slurm;
mod spice;
mod stats;
mod sweep;
mod variants;

use std::process::ExitCode;

use clap::{CommandFactory, Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "anacomp",
    version,
    about = "A virtual analog computer: load a patchboard, run it, record its traces",
    after_help = "Examples:\n  anacomp run patchboards/er1193-fig16.yaml --out out\n  anacomp check patchboards/er1193-fig16.yaml\n  anacomp variants patchboards/er1193-fig16.yaml\n  anacomp pots patchboards/er1193-fig16.yaml\n  anacomp scale forward --set g2=0.023\n  anacomp stats patchboards/er1193-fig16.yaml --input I --observe BM --intensity 3.141592653589793 --method monte-carlo --runs 400 --shard 0/4 -o part-0.json\n  anacomp console patchboards/er1193-fig16.yaml\n  anacomp slurm --shards 4 -- stats patchboards/er1193-fig16.yaml --input I --observe BM --intensity 3.141592653589793 --method monte-carlo   # a Slurm job array in slurm/\n\nShards 0/4 … 3/4 of a Monte Carlo are put together with `anacomp merge part-*.json -o result.json`.\nEvery example runs as printed from the repository's root (docs/cli.md).\nSee `anacomp <command> --help` for each command."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// The most integration steps one command may take, over all its runs
    /// (e.g. 5e9); checked before any work starts.
    #[arg(long, global = true, value_name = "N", value_parser = anacomp_guard::parse_count)]
    max_steps: Option<u64>,
    /// The most memory one command may hold in traces, charts and tables
    /// (e.g. 512M, 4G); checked before anything is allocated.
    #[arg(long, global = true, value_name = "SIZE", value_parser = anacomp_guard::parse_bytes)]
    max_memory: Option<u64>,
    /// The most points a sweep's grid may have.
    #[arg(long, global = true, value_name = "N", value_parser = anacomp_guard::parse_count)]
    max_points: Option<u64>,
    /// The largest patch file that may be read (e.g. 64M; default 32M, about
    /// 190,000 elements); the YAML parser's node budget scales with it.
    #[arg(long, global = true, value_name = "SIZE", value_parser = anacomp_guard::parse_bytes)]
    max_patch_size: Option<u64>,
}

#[derive(Subcommand)]
enum Command {
    Run(run::RunArgs),
    Check(check::CheckArgs),
    Claims(claims::ClaimsArgs),
    Pots(pots::PotsArgs),
    Scale(scale::ScaleArgs),
    Adjoint(adjoint::AdjointArgs),
    Draw(draw::DrawArgs),
    Stats(stats::StatsArgs),
    Sweep(sweep::SweepArgs),
    Optimize(optimize::OptimizeArgs),
    Merge(merge::MergeArgs),
    Slurm(slurm::SlurmArgs),
    Spice(spice::SpiceArgs),
    Variants(variants::VariantsArgs),
    Console(console::ConsoleArgs),
    /// Print a shell completion script: `anacomp completions bash > ~/.local/share/bash-completion/completions/anacomp`.
    #[command(
        after_help = "Examples:\n  anacomp completions bash > anacomp.bash   # then: source anacomp.bash\n  anacomp completions zsh > _anacomp        # put it on $fpath\n  anacomp completions fish > anacomp.fish   # ~/.config/fish/completions/"
    )]
    Completions {
        /// The shell.
        #[arg(value_enum)]
        shell: clap_complete::Shell,
    },
    /// Print the manual page (roff), or write one page per command into a folder.
    #[command(
        after_help = "Examples:\n  anacomp man > anacomp.1           # then: man ./anacomp.1\n  anacomp man --out man1            # man1/anacomp.1, man1/anacomp-run.1, …"
    )]
    Man {
        /// Write anacomp.1 and anacomp-COMMAND.1 for every command here (created).
        #[arg(long, value_name = "DIR")]
        out: Option<std::path::PathBuf>,
    },
}

fn main() -> ExitCode {
    // `anacomp run … | head` must end quietly when the pipe closes, as Unix
    // tools do, not panic on the next print.
    #[cfg(unix)]
    // SAFETY: restoring the default SIGPIPE disposition before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let argv: Vec<String> = std::env::args().skip(1).collect();
    // `--json` asks for JSON on stdout, errors included (the run after a
    // `--` is another command line).
    let json = argv
        .iter()
        .take_while(|a| a.as_str() != "--")
        .any(|a| a == "--json");
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) if json && e.use_stderr() => {
            let code = e.exit_code();
            println!("{}", json_error(&e.render().to_string(), code as u8));
            e.exit()
        }
        Err(e) => e.exit(),
    };
    for w in deprecations(&cli.command, &argv) {
        eprintln!("{w}");
    }
    let d = anacomp_guard::Budget::DEFAULT;
    anacomp_guard::Budget {
        max_steps: cli.max_steps.unwrap_or(d.max_steps),
        max_memory: cli.max_memory.unwrap_or(d.max_memory),
        max_points: cli.max_points.unwrap_or(d.max_points),
        max_patch_bytes: cli.max_patch_size.unwrap_or(d.max_patch_bytes),
    }
    .install();
    // Ctrl-C removes the temporary files in flight and exits 130; a Monte
    // Carlo or a sweep keeps what it finished. The console handles Ctrl-C
    // itself (it stops its server cleanly).
    if !matches!(cli.command, Command::Console(_)) {
        anacomp_guard::cancel::install();
    }
    let result = match cli.command {
        Command::Run(a) => run::main(a),
        Command::Check(a) => check::main(a),
        Command::Claims(a) => claims::main(a),
        Command::Pots(a) => pots::main(a),
        Command::Scale(a) => scale::main(a),
        Command::Adjoint(a) => adjoint::main(a),
        Command::Draw(a) => draw::main(a),
        Command::Stats(a) => stats::main(a),
        Command::Sweep(a) => sweep::main(a),
        Command::Optimize(a) => optimize::main(a),
        Command::Merge(a) => merge::main(a),
        Command::Slurm(a) => slurm::main(a),
        Command::Spice(a) => spice::main(a),
        Command::Variants(a) => variants::main(a),
        Command::Console(a) => console::main(a),
        Command::Completions { shell } => {
            clap_complete::generate(
                shell,
                &mut Cli::command(),
                "anacomp",
                &mut std::io::stdout(),
            );
            Ok(ExitCode::SUCCESS)
        }
        Command::Man { out } => man(out.as_deref()),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            let (text, code) = (common::render_error(&e), common::exit_code(&e));
            if json {
                println!("{}", json_error(&text, code));
            }
            eprintln!("{text}");
            ExitCode::from(code)
        }
    }
}

/// An error as `--json` callers read it: `{"error": {"message", "exit_status"}}`
/// on stdout (the text stays on stderr for a person).
fn json_error(text: &str, code: u8) -> String {
    serde_json::json!({
        "error": {
            "message": text.trim_end(),
            "exit_status": code,
        }
    })
    .to_string()
}

/// `anacomp man`: the top page on stdout, or with `--out DIR` the top page
/// and one page per command (its options and examples) as files.
fn man(out: Option<&std::path::Path>) -> anyhow::Result<ExitCode> {
    use std::io::Write;
    let cmd = Cli::command();
    let page = |c: clap::Command| -> anyhow::Result<Vec<u8>> {
        let mut v = Vec::new();
        clap_mangen::Man::new(c).render(&mut v)?;
        Ok(v)
    };
    let Some(dir) = out else {
        std::io::stdout().write_all(&page(cmd)?)?;
        return Ok(ExitCode::SUCCESS);
    };
    anacomp_guard::check_output(dir).map_err(|e| common::InputError(format!("error: {e}")))?;
    std::fs::create_dir_all(dir)?;
    let mut written = vec![dir.join("anacomp.1")];
    anacomp_recorder::write_atomic(&written[0], &page(cmd.clone())?)?;
    for sub in cmd.get_subcommands() {
        let name = format!("anacomp-{}", sub.get_name());
        let p = dir.join(format!("{name}.1"));
        let sub = sub
            .clone()
            .bin_name(format!("anacomp {}", sub.get_name()))
            .version(env!("CARGO_PKG_VERSION"))
            .display_name(name);
        anacomp_recorder::write_atomic(&p, &page(sub)?)?;
        written.push(p);
    }
    eprintln!("wrote {} pages in {}", written.len(), dir.display());
    Ok(ExitCode::SUCCESS)
}

/// The old spellings a command line used, each with its warning: `--output`
/// for the observed amplifier (now `--observe`) or for one file (now
/// `-o`/`--output-file`), `--out` for one file (a folder's flag), and `-o`
/// for `run`'s and `spice`'s folder (now `--out`). They still work
/// (docs/cli.md). Arguments after `--` belong to another command line.
fn deprecations(cmd: &Command, argv: &[String]) -> Vec<String> {
    let used = |flag: &str| {
        argv.iter()
            .take_while(|a| a.as_str() != "--")
            .any(|a| a == flag || a.starts_with(&format!("{flag}=")))
    };
    let short_o = argv
        .iter()
        .take_while(|a| a.as_str() != "--")
        .any(|a| a.starts_with("-o"));
    let warn = |old: &str, new: &str| {
        format!(
            "warning: `{old}` is deprecated here; use {new} (docs/cli.md: one name, one meaning)"
        )
    };
    let mut w = Vec::new();
    match cmd {
        Command::Adjoint(_) | Command::Stats(_) | Command::Sweep(_) | Command::Console(_) => {
            if used("--output") {
                w.push(warn(
                    "--output",
                    "`--observe AMPLIFIER` for the observed amplifier",
                ));
            }
        }
        Command::Draw(_) | Command::Scale(_) => {
            if used("--output") {
                w.push(warn("--output", "`-o`/`--output-file FILE`"));
            }
        }
        Command::Run(_) | Command::Spice(_) => {
            if short_o {
                w.push(warn("-o", "`--out DIR` for the folder of results"));
            }
        }
        Command::Check(_)
        | Command::Claims(_)
        | Command::Pots(_)
        | Command::Optimize(_)
        | Command::Merge(_)
        | Command::Slurm(_)
        | Command::Variants(_)
        | Command::Completions { .. }
        | Command::Man { .. } => {}
    }
    if matches!(
        cmd,
        Command::Stats(_) | Command::Sweep(_) | Command::Merge(_)
    ) && used("--out")
    {
        w.push(warn(
            "--out",
            "`-o`/`--output-file FILE` (`--out` names a folder)",
        ));
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    fn warnings(line: &str) -> Vec<String> {
        let argv: Vec<String> = line.split_whitespace().map(String::from).collect();
        let cli = Cli::try_parse_from(std::iter::once("anacomp".to_string()).chain(argv.clone()))
            .unwrap();
        deprecations(&cli.command, &argv)
    }

    #[test]
    fn old_spellings_warn_and_new_ones_do_not() {
        assert!(warnings("stats p.yaml --input I --observe BM").is_empty());
        assert_eq!(warnings("stats p.yaml --input I --output BM").len(), 1);
        assert_eq!(
            warnings("adjoint p.yaml --input I --output=BM -o a.yaml").len(),
            1
        );
        assert!(warnings("adjoint p.yaml --input I --observe BM --output-file a.yaml").is_empty());
        assert_eq!(warnings("draw p.yaml --output d.svg").len(), 1);
        assert!(warnings("draw p.yaml -o d.svg").is_empty());
        assert_eq!(warnings("run p.yaml -o out").len(), 1);
        assert!(warnings("run p.yaml --out out").is_empty());
        assert_eq!(warnings("merge a.json --out r.json").len(), 1);
        assert!(warnings("merge a.json -o r.json").is_empty());
        // The run after `--` warns itself when it runs.
        assert!(warnings(
            "slurm --shards 2 -- stats p.yaml --input I --output BM --method monte-carlo"
        )
        .is_empty());
    }
}
