//! The `isoc` subcommands, one module each.

pub mod bench;
pub mod calibrate;
pub mod drive_args;
pub mod export;
pub mod plan;
pub mod send;
pub mod stop_signals;
