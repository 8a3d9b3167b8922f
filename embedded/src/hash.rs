//! The waypoint hash the images print and the suite recomputes on the host
//! (`tests/tests/mcu.rs`): FNV-1a (64 bit) over every waypoint in order, each as the
//! little-endian bytes of `x.to_bits()`, of `y.to_bits()` (`f32`) and one byte for the kind of
//! leg that ends there (0 main, 1 auxiliary). Equal hashes mean bit-identical paths.

use isoc_core::plan::{LegKind, Waypoint};

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

/// The hash of `path`.
pub fn waypoint_hash(path: &[Waypoint]) -> u64 {
    let mut h = FNV_OFFSET;
    let mut eat = |b: u8| {
        h ^= u64::from(b);
        h = h.wrapping_mul(FNV_PRIME);
    };
    for w in path {
        w.p.x.to_bits().to_le_bytes().into_iter().for_each(&mut eat);
        w.p.y.to_bits().to_le_bytes().into_iter().for_each(&mut eat);
        eat(match w.leg {
            LegKind::Main => 0,
            LegKind::Auxiliary => 1,
        });
    }
    h
}
