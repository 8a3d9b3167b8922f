//! The maps embedded at build time (see `build.rs`): one module per `src/bin/plan_<stem>.rs`
//! with the map's size and its free-space plane's bytes, turned into `u64` words in flash at
//! compile time by [`words`].

include!(concat!(env!("OUT_DIR"), "/maps.rs"));

/// The `N` little-endian `u64` words of `bytes` (compile time: `bytes` must hold `8 N`).
pub const fn words<const N: usize>(bytes: &[u8]) -> [u64; N] {
    assert!(bytes.len() == 8 * N, "the plane's bytes do not match the map's size");
    let mut out = [0u64; N];
    let mut i = 0;
    while i < N {
        let mut b = [0u8; 8];
        let mut k = 0;
        while k < 8 {
            b[k] = bytes[8 * i + k];
            k += 1;
        }
        out[i] = u64::from_le_bytes(b);
        i += 1;
    }
    out
}
