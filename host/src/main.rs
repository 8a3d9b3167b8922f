//! `isoc`: coverage path planning for mobile robots (ISOC, iterative structured orientation).

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use isoc_host::cmd;
use isoc_host::error::finish;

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

fn main() -> ExitCode {
    // Every subcommand ends the same way: 0, or its error on stderr and the exit code of the one
    // scheme (`isoc_host::error`; docs/reference.md, "Exit codes").
    match Cli::parse().command {
        Command::Plan(args) => finish(cmd::plan::run(&args)),
        Command::Send(args) => cmd::send::main(&args),
        Command::Calibrate(args) => cmd::calibrate::main(&args),
        Command::Bench(args) => finish(cmd::bench::run(&args)),
        Command::Export(args) => finish(cmd::export::run(&args)),
    }
}
