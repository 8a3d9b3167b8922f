//! Consistent Overhead Byte Stuffing: removes every `0x00` from a frame so `0x00` can delimit
//! frames on a binary link. Standard COBS (groups of at most 254 data bytes).

/// Worst-case COBS length of `n` input bytes, delimiter excluded.
pub const fn max_encoded_len(n: usize) -> usize {
    n + n / 254 + 1
}

/// COBS failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CobsError {
    /// The output buffer is too small.
    BufferTooSmall,
    /// The input is not valid COBS (empty, a `0x00` inside, or a group running past the end).
    Invalid,
}

/// COBS-encode `src` into `dst` (no delimiter); returns the encoded length.
/// Needs `dst.len() >= max_encoded_len(src.len())`.
pub fn encode(src: &[u8], dst: &mut [u8]) -> Result<usize, CobsError> {
    if dst.len() < max_encoded_len(src.len()) {
        return Err(CobsError::BufferTooSmall);
    }
    let mut code_idx = 0;
    let mut out = 1;
    let mut code: u8 = 1;
    for &b in src {
        if b == 0 {
            dst[code_idx] = code;
            code_idx = out;
            out += 1;
            code = 1;
        } else {
            dst[out] = b;
            out += 1;
            code += 1;
            if code == 0xFF {
                dst[code_idx] = code;
                code_idx = out;
                out += 1;
                code = 1;
            }
        }
    }
    dst[code_idx] = code;
    Ok(out)
}

/// Decode COBS `src` (no delimiter) into `dst`; returns the decoded length.
pub fn decode(src: &[u8], dst: &mut [u8]) -> Result<usize, CobsError> {
    if src.is_empty() {
        return Err(CobsError::Invalid);
    }
    let mut i = 0;
    let mut out = 0;
    while i < src.len() {
        let code = src[i];
        if code == 0 {
            return Err(CobsError::Invalid);
        }
        i += 1;
        let n = usize::from(code) - 1;
        let group = src.get(i..i + n).ok_or(CobsError::Invalid)?;
        if group.contains(&0) {
            return Err(CobsError::Invalid);
        }
        dst.get_mut(out..out + n).ok_or(CobsError::BufferTooSmall)?.copy_from_slice(group);
        out += n;
        i += n;
        if code != 0xFF && i < src.len() {
            *dst.get_mut(out).ok_or(CobsError::BufferTooSmall)? = 0;
            out += 1;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_vectors() {
        let cases: [(&[u8], &[u8]); 5] = [
            (&[0], &[1, 1]),
            (&[0, 0], &[1, 1, 1]),
            (&[0x11, 0x22, 0x00, 0x33], &[3, 0x11, 0x22, 2, 0x33]),
            (&[0x11, 0x00, 0x00, 0x00], &[2, 0x11, 1, 1, 1]),
            (&[], &[1]),
        ];
        for (raw, enc) in cases {
            let mut b = [0u8; 16];
            let n = encode(raw, &mut b).unwrap();
            assert_eq!(&b[..n], enc);
            let mut d = [0u8; 16];
            let m = decode(enc, &mut d).unwrap();
            assert_eq!(&d[..m], raw);
        }
    }

    #[test]
    fn long_groups() {
        for len in [253usize, 254, 255, 508, 509, 600] {
            let raw: [u8; 600] = core::array::from_fn(|i| (i % 255) as u8 + 1);
            let raw = &raw[..len];
            let mut e = [0u8; 700];
            let n = encode(raw, &mut e).unwrap();
            assert!(n <= max_encoded_len(len));
            assert!(!e[..n].contains(&0));
            let mut d = [0u8; 700];
            let m = decode(&e[..n], &mut d).unwrap();
            assert_eq!(&d[..m], raw);
        }
    }

    #[test]
    fn invalid() {
        let mut d = [0u8; 8];
        assert_eq!(decode(&[], &mut d), Err(CobsError::Invalid));
        assert_eq!(decode(&[3, 1], &mut d), Err(CobsError::Invalid));
        assert_eq!(decode(&[2, 0], &mut d), Err(CobsError::Invalid));
        assert_eq!(decode(&[0], &mut d), Err(CobsError::Invalid));
        let mut small = [0u8; 1];
        assert_eq!(decode(&[3, 1, 2], &mut small), Err(CobsError::BufferTooSmall));
        assert_eq!(encode(&[1, 2], &mut small), Err(CobsError::BufferTooSmall));
    }
}
