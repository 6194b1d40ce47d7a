//! Checkpoints: any bytes decode or are refused; an accepted one encodes
//! back to exactly the same bytes.
#![no_main]
use flip::cache::checkpoint::{decode, encode};
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    if let Ok(c) = decode(data, Path::new("fuzz.bin")) {
        assert_eq!(encode(&c), data);
    }
});
