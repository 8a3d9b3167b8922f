//! The files isoc reads and writes, shared by the `isoc` tool and the simulated robot:
//! occupancy maps and their frame ([`maps`]), the plan file ([`planfile`]), and the way every
//! output is written without losing an older file ([`safe_write`]).
//!
//! No pictures, fonts, serial port or command line here: `khepera-sim` reads the same maps and
//! plans as `isoc` through this crate alone, and talks to the host only over the wire.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod maps;
pub mod planfile;
pub mod safe_write;
