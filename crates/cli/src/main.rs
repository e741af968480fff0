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

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "anacomp",
    version,
    about = "A virtual analog computer: load a patchboard, run it, record its traces",
    after_help = "Examples:\n  anacomp run patchboards/er1193-fig16.yaml --out out\n  anacomp check patchboards/er1193-fig16.yaml\n  anacomp variants patchboards/er1193-fig16.yaml\n  anacomp pots patchboards/er1193-fig16.yaml\n  anacomp scale forward --set g2=0.023\n  anacomp stats PATCH … --method monte-carlo --shard 0/4 -o part-0.json   (then `anacomp merge part-*.json -o result.json`)\n  anacomp console patchboards/er1193-fig16.yaml\n  anacomp slurm --shards 4 -- stats PATCH … --method monte-carlo   (a Slurm job array)\n\nSee `anacomp <command> --help` for each command."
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
}

fn main() -> ExitCode {
    // `anacomp run … | head` must end quietly when the pipe closes, as Unix
    // tools do, not panic on the next print.
    #[cfg(unix)]
    // SAFETY: restoring the default SIGPIPE disposition before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    let d = anacomp_guard::Budget::DEFAULT;
    anacomp_guard::Budget {
        max_steps: cli.max_steps.unwrap_or(d.max_steps),
        max_memory: cli.max_memory.unwrap_or(d.max_memory),
        max_points: cli.max_points.unwrap_or(d.max_points),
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
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("{}", common::render_error(&e));
            ExitCode::from(common::exit_code(&e))
        }
    }
}
