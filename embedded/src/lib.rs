//! isoc-mcu: the planner core on a Cortex-M, measured. Shared parts of the images in `src/bin/`:
//! the embedded map ([`map`]), the painted stack ([`stack`]), the instruction counter
//! ([`clock`]) and the waypoint hash ([`hash`]).
#![no_std]

pub mod clock;
pub mod hash;
pub mod map;
pub mod stack;
