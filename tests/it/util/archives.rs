//! Archive files as the tests compare them.

use std::path::Path;

/// The archive file without its timing line (`elapsed_s`, the only one that depends on the
/// machine).
pub fn without_timing(path: &Path) -> String {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with("elapsed_s"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// 64-bit FNV-1a, written out from its definition (offset basis, then per byte: xor, times
/// the prime), to check the checksums coopnav writes.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
    }
    h
}
