//! Maps: the files and the map frame are `isoc-files`' ([`isoc_files::maps`], re-exported here
//! so that the host names them as its own); the host adds what a robot can reach on a map
//! ([`reachable`]) and the furnished floor plans of the benchmark ([`furnished`]).

pub use isoc_files::maps::*;

pub mod furnished;
pub mod reachable;
