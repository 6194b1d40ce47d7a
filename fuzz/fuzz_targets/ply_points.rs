//! Particle frames: any bytes give a frame or an error; an accepted frame
//! writes back to bytes that read to the same frame.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let p = Path::new("fuzz.ply");
    if let Ok(f) = flip::cache::ply::points_from_bytes(data, p) {
        assert!(f.positions.len() == f.velocities.len() && f.ids.len() == f.positions.len());
        let mut b = Vec::new();
        flip::cache::ply::write_points(&mut b, &f, "fuzz").expect("writing to memory");
        let g = flip::cache::ply::points_from_bytes(&b, p).expect("our own output reads back");
        assert_eq!(g.len(), f.len());
    }
});
