//! The map as pixels: bit planes, row-wise morphology, the configuration space of a disc robot
//! and the exact obstacle geometry it is checked against, regions and flood fills (the paper's
//! Step A: the map matrix M of eq. (1) and the robot's footprint).

pub mod bitplane;
pub mod cspace;
pub mod flood;
pub mod morph;
pub mod obstacles;
pub mod regions;
pub mod runrows;
