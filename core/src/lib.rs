//! isoc-core: the ISOC coverage path planner (Horváth, Pozna, Precup), `no_std`, no allocator.
//!
//! All memory is the caller's (a [`workspace::Workspace`] carved from caller slices) or
//! fixed-capacity (`heapless`, named constants).
#![no_std]
#![warn(missing_docs)]

pub mod bitplane;
pub mod cspace;
pub mod geometry;
pub mod order;
pub mod route;

pub use geometry::Point;
