//! isoc-core: the ISOC coverage path planner (Horváth, Pozna, Precup), `no_std`, no allocator.
//!
//! All memory is the caller's (a [`workspace::Workspace`] split from one caller arena) or
//! fixed-capacity (`heapless`, named constants); a buffer that runs out says which and by how
//! much ([`error::CapacityError`]).
//!
//! The layout follows the paper, one concept a module:
//! - [`grid`]: the map matrix M (eq. 1) as bit planes, the robot's configuration space and the
//!   exact obstacle geometry it is checked against, regions (Step A);
//! - [`beam`]: the beam of main lines (eq. 2-3), `Gamma` (eq. 6) and the three approaches to
//!   orient it (eq. 5-13), with `auto`'s anchored beam and wall directions (Step B);
//! - [`segments`]: the main segments (Fig. 7, Step B);
//! - [`tour`]: the visiting order over the graph of eq. 14-16, and the cell-tour engine it
//!   shares with BCDC (Step C);
//! - [`route`]: the auxiliary segments around obstacles (Step C);
//! - [`plan`]: the algorithm, Steps A-C, and its inputs and outputs; one orientation's path is
//!   put together in `build.rs`, `auto.rs` orients the beam by the complete path;
//! - [`completion`]: what the lanes leave uncovered, added as wall pieces, boundary pieces,
//!   point targets and spurs;
//! - [`bcdc`]: the baseline;
//! - [`workspace`], [`error`]: the memory and its limits.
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
mod lane_memo;
mod params;
mod path;
pub mod plan;
pub mod route;
pub mod segments;
pub mod tour;
pub mod workspace;

pub use geometry::Point;
