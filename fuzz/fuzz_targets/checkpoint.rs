//! Checkpoints: any bytes decode or are refused; an accepted one encodes
//! back to exactly the same bytes. Each input is tried as it is and with its
//! checksum recomputed, so the fuzzer gets past the checksum into the counts
//! and sections (which must never make the reader allocate what the bytes
//! cannot back).
#![no_main]
use flip::cache::checkpoint::{decode, encode, fnv1a64};
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let p = Path::new("fuzz.bin");
    if let Ok(c) = decode(data, p) {
        assert_eq!(encode(&c), data);
    }
    if data.len() >= 8 {
        let mut fixed = data.to_vec();
        let body = fixed.len() - 8;
        let sum = fnv1a64(&fixed[..body]);
        fixed[body..].copy_from_slice(&sum.to_le_bytes());
        if let Ok(c) = decode(&fixed, p) {
            assert_eq!(encode(&c), fixed);
        }
    }
});
