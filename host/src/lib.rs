//! The host side of isoc: map loading, plan files, pictures, an independent path checker, and
//! the `isoc` subcommands built on them.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod anatomy;
pub mod bench;
pub mod bound;
pub mod check;
pub mod cmd;
pub mod drive_constants;
pub mod error;
pub mod export;
pub mod fonts;
pub mod frame;
pub mod furnish;
pub mod journal;
pub mod localize;
pub mod localized_mission;
pub mod maphash;
pub mod mapio;
pub mod outputs;
pub mod plancheck;
pub mod planio;
pub mod planning;
pub mod png;
pub mod preflight;
pub mod regions;
pub mod robot;
pub mod safe_write;
pub mod scene;
pub mod svg;
pub mod umbmark;
pub mod units;
