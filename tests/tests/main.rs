//! The end-to-end tests of isoc-e2e in one test binary (one link instead of one a file), one
//! module a file: `cargo test -p isoc-e2e --test e2e readme::` runs the tests of `readme.rs`.
//! `scripts/run-tests.sh` runs each module in its own process, as separate binaries ran before.
//! Every file of this folder is a module here or its own `[[test]]` in Cargo.toml (`mcu.rs`:
//! the Cortex-M images); `scripts/check.sh` fails on a file that is neither. `#[path]` keeps
//! the helper folders (`localize_support/`) beside the files that use them.

// Each file that uses a helper folder declares it itself, as when it was a crate of its own:
// one copy of the helper a file, which this lint would have shared.
#![allow(clippy::duplicate_mod)]

#[path = "all_maps.rs"]
mod all_maps;
#[path = "calibrate.rs"]
mod calibrate;
#[path = "drive_margin.rs"]
mod drive_margin;
#[path = "errors.rs"]
mod errors;
#[path = "localize.rs"]
mod localize;
#[path = "localize_matrix.rs"]
mod localize_matrix;
#[path = "localize_obstacle.rs"]
mod localize_obstacle;
#[path = "localize_resume.rs"]
mod localize_resume;
#[path = "localize_start.rs"]
mod localize_start;
#[path = "localize_turn.rs"]
mod localize_turn;
#[path = "mission.rs"]
mod mission;
#[path = "onboard_send.rs"]
mod onboard_send;
#[path = "readme.rs"]
mod readme;
#[path = "readme_quickstart.rs"]
mod readme_quickstart;
#[path = "resume.rs"]
mod resume;
#[path = "runtime.rs"]
mod runtime;
#[path = "safety.rs"]
mod safety;
