//! Surface meshes: any bytes give a mesh or an error; every accepted face
//! indexes an existing vertex.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    if let Ok(m) = flip::cache::ply::mesh_from_bytes(data, Path::new("fuzz.ply")) {
        let n = m.positions.len() as u64;
        assert!(m.triangles.iter().flatten().all(|&i| (i as u64) < n));
    }
});
