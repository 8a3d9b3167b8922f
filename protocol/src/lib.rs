//! khepera-protocol: the Khepera III serial command set, `no_std`, no allocator.
#![no_std]
