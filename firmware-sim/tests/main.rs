//! The integration tests of khepera-sim in one test binary (one link instead of one a file), one
//! module a file: `cargo test -p khepera-sim --test sim world::` runs the tests of `world.rs`.
//! `scripts/run-tests.sh` runs each module in its own process, as separate binaries ran before.
//! Every file of this folder is a module here or its own `[[test]]` in Cargo.toml
//! (`onboard_640.rs`: a counting global allocator needs its own process); `scripts/check.sh`
//! fails on a file that is neither. `#[path]` keeps the helper folder `common/` beside the files
//! that use it.

// Each file that uses a helper folder declares it itself, as when it was a crate of its own:
// one copy of the helper a file, which this lint would have shared.
#![allow(clippy::duplicate_mod)]

#[path = "faults.rs"]
mod faults;
#[path = "manual_client.rs"]
mod manual_client;
#[path = "onboard.rs"]
mod onboard;
#[path = "perf_collision.rs"]
mod perf_collision;
#[path = "pty_binary.rs"]
mod pty_binary;
#[path = "sensors.rs"]
mod sensors;
#[path = "serve_pty.rs"]
mod serve_pty;
#[path = "world.rs"]
mod world;
