//! STL bytes through stl_io, as the obstacle loader reads them (stl_io does
//! not reserve memory from the binary header's triangle count, so a lying
//! count only makes it read to the end). The project's own STL module,
//! src/collision/stl.rs, is still to come: point this target at its
//! from-bytes entry once it lands.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(mesh) = stl_io::read_stl(&mut std::io::Cursor::new(data)) {
        let n = mesh.vertices.len();
        assert!(mesh.faces.iter().all(|f| f.vertices.iter().all(|&i| i < n)));
    }
});
