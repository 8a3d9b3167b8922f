//! The host side of isoc: map loading, plan files, pictures, an independent path checker, and
//! the `isoc` subcommands built on them.
//!
//! One folder per concept: [`maps`] (map files, the map frame, what a robot can reach),
//! [`planfile`] (plan.json, its validation, its export), [`planner`] (the core run on a map, the
//! drive model), [`checker`] (the independent checker), [`pictures`] (SVG and PNG), [`bench`]
//! (the measurements and their report), [`robot`] (the serial link and the mission runner),
//! [`localisation`] (`isoc send --localize`: the pose filter, the IR guard, unmapped obstacles,
//! its journal), [`outputs`] (output files that never lose an input or an older file) and
//! [`cmd`] (one module per subcommand).

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod bench;
pub mod checker;
pub mod cmd;
pub mod error;
pub mod localisation;
pub mod maps;
pub mod outputs;
pub mod pictures;
pub mod planfile;
pub mod planner;
pub mod robot;
pub mod units;
