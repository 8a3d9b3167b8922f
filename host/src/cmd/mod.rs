//! The `isoc` subcommands, one module each.

pub mod bench;
pub mod calibrate;
pub mod export;
pub mod plan;
pub mod send;
pub mod stop_signals;
pub mod summary;
