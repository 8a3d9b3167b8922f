//! `isoc`: coverage path planning for mobile robots (ISOC, iterative structured orientation).

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use isoc_host::cmd;
use isoc_host::error::{eprint_line, Error};

#[derive(Parser, Debug)]
#[command(name = "isoc", version, about = "Coverage path planning for mobile robots (ISOC)")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Plan a coverage path over a map.
    Plan(cmd::plan::PlanArgs),
}

fn run(cli: Cli) -> Result<(), Error> {
    match cli.command {
        Command::Plan(args) => cmd::plan::run(&args),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprint_line(&format!("error: {e}"));
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
