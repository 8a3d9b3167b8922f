//! khepera-protocol: the Khepera III serial command set, `no_std`, no allocator.
//!
//! - [`text`]: typed requests and replies of the ASCII command table, encode / parse;
//! - [`line`]: incremental, bounded line splitter for both directions;
//! - [`motion`]: plan → wheel-position commands compiler and drive-train helpers;
//! - [`frame`]: compact, CRC-checked binary frames for missions and maps (`Q` lines).
#![no_std]
#![deny(missing_docs)]

pub mod frame;
pub mod line;
pub mod motion;
pub mod text;
