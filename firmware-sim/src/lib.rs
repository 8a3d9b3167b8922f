//! khepera-sim
