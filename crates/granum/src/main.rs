//! `granum`: command-line front end. Argument parsing, dispatch and progress
//! display only; all logic lives in the library crates.

mod cmd_bench;
mod cmd_convert;
mod cmd_run;
mod progress;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "granum",
    version,
    about = "Granular micromechanics: DEM shear cell, coarse graining, parameter study"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run (or continue) a split-bottom shear cell: walls, fill, shear.
    Run {
        /// Scenario file (TOML). Omit it to use --preset.
        scenario: Option<PathBuf>,
        /// Built-in scenario: smoke, quick or paper.
        #[arg(long, conflicts_with = "scenario")]
        preset: Option<String>,
        /// Run directory (created if missing; an unfinished run there is continued).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Continue the run in this directory from its last checkpoint.
        #[arg(long, conflicts_with_all = ["scenario", "preset", "out"])]
        resume: Option<PathBuf>,
        /// Worker threads.
        #[arg(long, default_value_t = 1)]
        threads: usize,
        /// Friction coefficients overriding the scenario's (mu_s,mu_r,mu_t).
        #[arg(long, value_delimiter = ',', num_args = 3)]
        mu: Option<Vec<f64>>,
    },
    /// Print a built-in scenario as a commented TOML file.
    Preset {
        /// smoke, quick or paper.
        name: String,
    },
    /// Convert LAMMPS data files and granum checkpoints (.data, .bin -> .data, .vtu).
    Convert { input: PathBuf, output: PathBuf },
    /// Benchmarks.
    Bench {
        #[command(subcommand)]
        what: cmd_bench::BenchCmd,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let r = match cli.cmd {
        Cmd::Run {
            scenario,
            preset,
            out,
            resume,
            threads,
            mu,
        } => cmd_run::run(scenario, preset, out, resume, threads, mu),
        Cmd::Preset { name } => cmd_run::preset(&name),
        Cmd::Bench { what } => cmd_bench::bench(what),
        Cmd::Convert { input, output } => cmd_convert::convert(&input, &output),
    };
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
