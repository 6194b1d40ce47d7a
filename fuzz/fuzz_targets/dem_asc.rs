//! ESRI ASCII grid text through the DEM reader's parser
//! (src/collision/dem/asc.rs, also behind `flip floodmap`'s readers): any
//! text is an error or a grid whose body matches its header, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(f) = flip::collision::dem::asc::parse(text) {
        assert_eq!(f.values.len(), f.ncols * f.nrows);
        assert!(f.cellsize > 0.0 && f.values.iter().all(|v| v.is_finite()));
    }
});
