//! The map chosen at build time (`ISOC_MCU_MAP`, see `build.rs`), as the planner's bit plane in
//! flash: the bytes `build.rs` wrote, turned into `u64` words at compile time.

use isoc_core::bitplane::plane_words;

include!(concat!(env!("OUT_DIR"), "/map.rs"));

/// `u64` words of the map's plane.
pub const MAP_WORDS: usize = plane_words(MAP_WIDTH, MAP_HEIGHT);

const BYTES: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/map.bin"));

const _: () = assert!(BYTES.len() == MAP_WORDS * 8, "map.bin does not match the map's size");

const fn words() -> [u64; MAP_WORDS] {
    let mut out = [0u64; MAP_WORDS];
    let mut i = 0;
    while i < MAP_WORDS {
        let mut b = [0u8; 8];
        let mut k = 0;
        while k < 8 {
            b[k] = BYTES[8 * i + k];
            k += 1;
        }
        out[i] = u64::from_le_bytes(b);
        i += 1;
    }
    out
}

/// The free-space plane (bit = 1 free), in flash.
pub static MAP: [u64; MAP_WORDS] = words();
