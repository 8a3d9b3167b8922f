//! The plan file: read and written by `isoc-files` ([`isoc_files::planfile`], re-exported here);
//! the host adds what `isoc send` checks before the first byte ([`validate`]) and the path's
//! export for other tools ([`export`]).

pub use isoc_files::planfile::*;

pub mod export;
#[cfg(test)]
pub(crate) mod fixture;
pub mod validate;
