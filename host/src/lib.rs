//! The host side of isoc: map loading, plan files, pictures, an independent path checker, and
//! the `isoc` subcommands built on them.

#![warn(missing_docs)]

pub mod bench;
pub mod check;
pub mod cmd;
pub mod error;
pub mod journal;
pub mod localize;
pub mod localized_mission;
pub mod mapio;
pub mod planio;
pub mod planning;
pub mod raster;
pub mod robot;
pub mod scene;
pub mod svg;
pub mod umbmark;
pub mod units;

mod font;
