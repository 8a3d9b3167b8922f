//! The `isoc` subcommands, one module each.

pub mod plan;
pub mod send;
