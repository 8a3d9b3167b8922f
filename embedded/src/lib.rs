//! isoc-mcu: the planner core on a Cortex-M, measured. Shared parts of the images in `src/bin/`:
//! the embedded maps ([`map`]), the plan image ([`plan_image!`]), the painted stack
//! ([`stack`]), the instruction counter ([`clock`]), the waypoint hash ([`hash`]), the regions'
//! high-water marks ([`usage`]) and the board's UART ([`uart`]) the serve image answers on.
#![no_std]

pub mod clock;
pub mod hash;
pub mod image;
pub mod map;
pub mod stack;
pub mod uart;
pub mod usage;
