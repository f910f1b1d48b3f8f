//! `gp-train`: the command-line front end. All logic lives in the `gp_train` library; this
//! only parses the command line, dispatches it and prints the error chain.

use std::process::ExitCode;

use clap::Parser;
use gp_train::cli::{run, Cli};

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli, &mut std::io::stdout().lock()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("gp-train: error: {e}");
            let mut source = std::error::Error::source(&e);
            while let Some(s) = source {
                eprintln!("  caused by: {s}");
                source = s.source();
            }
            ExitCode::FAILURE
        }
    }
}
