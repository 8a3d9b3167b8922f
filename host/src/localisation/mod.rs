//! `isoc send --localize`: a mission that knows where the robot is, and stops it when it does
//! not.
//!
//! - [`range_map`]: the map as the sensors see it (ray casts, clearances, in mm);
//! - [`sensors`]: the Khepera III's IR and ultrasound sensors as the host models them, and the
//!   likelihood of a stop's readings;
//! - [`filter`]: the pose estimator (pose, wheel base and diameter ratio) on those readings;
//! - [`guard`]: the safety layer, the IR sensors' word on the way ahead whatever the estimate;
//! - [`detour`]: obstacles the map lacks, marked in a working copy, and the way around them;
//! - [`unseen`]: the ground around those obstacles the sensors have not yet seen free;
//! - [`escape`]: the sensed way out of that ground when the robot stands in it;
//! - [`start_search`]: where the robot was put down, searched before the first move;
//! - [`journal`]: the journal a localized mission is resumed from;
//! - [`reading`]: a stop's readings, read over the link;
//! - [`mission`]: the plan driven move by move from the estimate, with a stop and a reading
//!   after each;
//! - [`outcome`]: what a mission tells (its stops), returns (its report) and why it stops.
//!
//! The command's messages, progress and exit codes are `isoc send`'s
//! ([`crate::cmd::send::localize`]).
//!
//! Pure apart from [`reading`] and [`mission`], which talk to the robot through a
//! [`crate::robot::Link`]; nothing here opens a file or a port.

pub mod detour;
pub mod escape;
pub mod filter;
mod gauss;
pub mod guard;
pub mod journal;
pub mod mission;
pub mod outcome;
pub mod range_map;
pub mod reading;
pub mod sensors;
pub mod start_search;
pub mod unseen;

pub use filter::{Estimate, LocalizeConfig, LocalizeError, Localizer, UpdateInfo};
pub use range_map::RangeMap;
pub use sensors::{Readings, SensorModel};
