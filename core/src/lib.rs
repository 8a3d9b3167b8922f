//! isoc-core: the ISOC coverage path planner (Horváth, Pozna, Precup), `no_std`, no allocator.
//!
//! All memory is the caller's (a [`workspace::Workspace`] carved from caller slices) or
//! fixed-capacity (`heapless`, named constants).
#![no_std]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod auto;
pub mod bcdc;
pub mod beam;
mod build;
pub mod completion;
pub mod error;
pub mod geometry;
pub mod grid;
mod params;
mod path;
pub mod plan;
pub mod route;
pub mod segments;
pub mod tour;
pub mod workspace;

pub use geometry::Point;
