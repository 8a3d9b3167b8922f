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
    /// Drive a Khepera III through a plan over its serial port.
    Send(cmd::send::SendArgs),
    /// Measure the wheel base and diameter ratio of a robot (UMBmark) for `isoc send`.
    Calibrate(cmd::calibrate::CalibrateArgs),
    /// Benchmark the approaches on maps: length, coverage, time, collisions, ratios to BCDC.
    Bench(cmd::bench::BenchArgs),
    /// Write a plan's path for other tools: CSV, a ROS nav_msgs/Path YAML, GeoJSON.
    Export(cmd::export::ExportArgs),
}

fn run(cli: Cli) -> Result<(), Error> {
    match cli.command {
        Command::Plan(args) => cmd::plan::run(&args),
        Command::Bench(args) => cmd::bench::run(&args),
        Command::Export(args) => cmd::export::run(&args),
        // Dispatched in `main` (its own exit codes).
        Command::Send(_) | Command::Calibrate(_) => Ok(()),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if let Command::Send(args) = &cli.command {
        return cmd::send::main(args);
    }
    if let Command::Calibrate(args) = &cli.command {
        return cmd::calibrate::main(args);
    }
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprint_line(&format!("error: {e}"));
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
