//! The `fuzzyc` command.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// FCL compiler, interpreter, code generator and drive simulator.
#[derive(Debug, Parser)]
#[command(name = "fuzzyc", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {}
}
