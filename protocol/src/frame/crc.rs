//! The format's two CRCs, taken from the `crc` crate's catalogue (no_std, no allocator): the
//! CRC-16 that ends every frame and the CRC-32 over a whole transfer. The lookup tables
//! (512 B and 1 KiB) are computed at compile time and live in read-only memory.

use crc::{Crc, Digest, CRC_16_IBM_3740, CRC_32_ISO_HDLC};

/// CRC-16/CCITT-FALSE, catalogued as CRC-16/IBM-3740 (poly 0x1021, init 0xFFFF, not
/// reflected, no final xor; check value 0x29B1). postcard's CRC flavour appends it.
pub(crate) static CRC16: Crc<u16> = Crc::<u16>::new(&CRC_16_IBM_3740);

/// CRC-32/ISO-HDLC, zlib's and Ethernet's (reflected poly 0xEDB88320, init and final xor
/// 0xFFFFFFFF; check value 0xCBF43926).
static CRC32: Crc<u32> = Crc::<u32>::new(&CRC_32_ISO_HDLC);

/// CRC-16/CCITT-FALSE of `data`: `crc16_ccitt(b"123456789") == 0x29B1`.
pub fn crc16_ccitt(data: &[u8]) -> u16 {
    CRC16.checksum(data)
}

/// Incremental CRC-32/ISO-HDLC, fed chunk by chunk as a transfer arrives.
#[derive(Clone)]
pub struct Crc32(Digest<'static, u32>);

impl Default for Crc32 {
    fn default() -> Self {
        Self::new()
    }
}

impl core::fmt::Debug for Crc32 {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_tuple("Crc32").field(&format_args!("{:#010x}", self.finish())).finish()
    }
}

impl Crc32 {
    /// A fresh CRC.
    pub const fn new() -> Self {
        Crc32(CRC32.digest())
    }

    /// Feed bytes.
    pub fn update(&mut self, data: &[u8]) {
        self.0.update(data);
    }

    /// The CRC of everything fed so far.
    pub fn finish(&self) -> u32 {
        self.0.clone().finalize()
    }
}

/// CRC-32/ISO-HDLC of `data` in one call: `crc32(b"123456789") == 0xCBF43926`.
pub fn crc32(data: &[u8]) -> u32 {
    CRC32.checksum(data)
}
