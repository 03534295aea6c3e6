//! `granum`: command-line front end. Argument parsing, dispatch and display
//! only; all logic lives in the library crates.

mod args;
mod cmd_bench;
mod cmd_bench_point;
mod cmd_bench_ranks;
mod cmd_cg;
mod cmd_convert;
mod cmd_run;
mod cmd_study;
mod progress;
mod ranks;

use args::{Cli, Cmd};
use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let r = match Cli::parse().cmd {
        Cmd::Run(a) => cmd_run::run(a),
        Cmd::Preset(a) => cmd_run::preset(a),
        Cmd::Cg(a) => cmd_cg::cg(a),
        Cmd::Analyze(a) => cmd_cg::analyze(a),
        Cmd::Study(a) => match cmd_study::study(a) {
            Ok(code) => return code,
            Err(e) => Err(e),
        },
        Cmd::RunPoint(a) => cmd_study::run_point(a),
        Cmd::Convert(a) => cmd_convert::convert(a),
        Cmd::Bench { what } => cmd_bench::bench(what),
    };
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", error_text(&e));
            ExitCode::FAILURE
        }
    }
}

/// The error and its causes on one line, each cause left out when the text so far
/// already says it (most error types here show their cause in their own message).
fn error_text(e: &anyhow::Error) -> String {
    let mut text = e.to_string();
    for cause in e.chain().skip(1) {
        let c = cause.to_string();
        if !text.contains(&c) {
            text.push_str(": ");
            text.push_str(&c);
        }
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn causes_are_shown_once() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
        let e = anyhow::Error::new(granum_run::run::RunError::Io {
            path: "x/run.json".into(),
            source: io,
        })
        .context("run in x");
        assert_eq!(error_text(&e), "run in x: x/run.json: no such file");
    }
}
