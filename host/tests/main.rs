//! The integration tests of isoc-host in one test binary (one link instead of one a file), one
//! module a file: `cargo test -p isoc-host --test host cli::` runs the tests of `cli.rs`.
//! `scripts/run-tests.sh` runs each module in its own process, as separate binaries ran before.
//! Every file of this folder is a module here; `scripts/check.sh` fails on a file that is not.

#[path = "bad_inputs.rs"]
mod bad_inputs;
#[path = "bench.rs"]
mod bench;
#[path = "body_clear.rs"]
mod body_clear;
#[path = "calibrate_cli.rs"]
mod calibrate_cli;
#[path = "cli.rs"]
mod cli;
#[path = "module_cycles.rs"]
mod module_cycles;
#[path = "parsers.rs"]
mod parsers;
#[path = "plan_random.rs"]
mod plan_random;
#[path = "regions.rs"]
mod regions;
#[path = "ros_map_frame.rs"]
mod ros_map_frame;
#[path = "safety_cli.rs"]
mod safety_cli;
