//! `isoc send` as its own program, for the end-to-end tests that kill or interrupt the sender
//! (integration tests only get the binaries of their own package). It runs exactly the code
//! behind `isoc send`: `isoc_host::cmd::send::main`.

use std::process::ExitCode;

use clap::Parser;
use isoc_host::cmd::send::SendArgs;

#[derive(Parser)]
#[command(name = "isoc-send")]
struct Cli {
    #[command(flatten)]
    args: SendArgs,
}

fn main() -> ExitCode {
    isoc_host::cmd::send::main(&Cli::parse().args)
}
