//! `cavity-qed`: steady-state coefficients as CSV, the antinode maps as SVG, the trap at
//! an antinode, the detection-efficiency calibration, and timings of the physics core.
//!
//! ```text
//! cavity-qed coefficients --drive 0.3 --g 0.3,0.6,0.85,0.95
//! cavity-qed coefficients --drive 0.05,0.15,0.3,0.6 --plot fig2b.svg
//! cavity-qed trap --drive 0.05,0.15,0.3,0.6
//! ```
//!
//! Parsing (clap) is separated from validation ([`args`]), and both from the commands
//! ([`commands`]), which only call the library and format its results.

mod args;
mod commands;
mod plot;

use cli_support as cli;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli: args::Cli = cli::parse("cavity-qed");
    cli::finish("cavity-qed", commands::run(cli.command))
}
