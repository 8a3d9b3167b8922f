//! The content hash of a map that `plan.json` records (`map.content_sha256`): `isoc send` refuses
//! to drive a plan on a map other than the one it was planned on.
//!
//! It hashes what the planner sees, not the file's bytes: the same occupancy grid saved as PNG,
//! PGM or a ROS YAML map hashes the same, and a re-saved file with other metadata too. SHA-256
//! (the `sha2` crate) over
//! `b"isoc-map 1\n"`, the width and the height (`u32`, little-endian), then the free flags row by
//! row, 8 pixels a byte, least significant bit first (bit set = free, a partial last byte of a
//! row padded with zeros), as 64 lower-case hex digits. The map is the one read from the file,
//! before `--min-obstacle-area` removes specks.

use sha2::{Digest, Sha256};

use crate::maps::Map;

/// The content hash of `map` (see the module docs).
pub fn content_sha256(map: &Map) -> String {
    let mut h = Sha256::new();
    h.update(b"isoc-map 1\n");
    h.update((map.width() as u32).to_le_bytes());
    h.update((map.height() as u32).to_le_bytes());
    let mut row = Vec::with_capacity(map.width().div_ceil(8));
    for y in 0..map.height() {
        row.clear();
        row.resize(map.width().div_ceil(8), 0u8);
        for x in 0..map.width() {
            if map.free()[y * map.width() + x] {
                row[x / 8] |= 1 << (x % 8);
            }
        }
        h.update(&row);
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hash_follows_the_grid() {
        let a = Map::from_ascii("..#\n#..");
        let b = Map::from_ascii("..#\n#..");
        assert_eq!(content_sha256(&a), content_sha256(&b));
        assert_eq!(content_sha256(&a).len(), 64);
        // One pixel, or the shape, changes it.
        assert_ne!(content_sha256(&a), content_sha256(&Map::from_ascii("..#\n...")));
        assert_ne!(content_sha256(&a), content_sha256(&Map::from_ascii("..#.\n#...")));
        assert_ne!(
            content_sha256(&Map::from_ascii("..\n..\n..")),
            content_sha256(&Map::from_ascii("...\n..."))
        );
    }

    #[test]
    fn hash_is_pinned() {
        // Computed independently (Python hashlib) from the byte layout of the module docs:
        // header, 3 and 2 as u32 LE, rows 0b011 and 0b110.
        let m = Map::from_ascii("..#\n#..");
        assert_eq!(
            content_sha256(&m),
            "33b2a7a92f8a33025f6e3c7e9217ca5b8b7a6616176fada6a36121ddb321544d"
        );
    }
}
