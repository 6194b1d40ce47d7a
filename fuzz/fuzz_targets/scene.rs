//! Scene JSON: parse then validate must return Ok or Err, never panic, and
//! an accepted scene must survive a serialise/parse round trip.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let p = Path::new("fuzz.json");
    let Ok(scene) = flip::scene::Scene::parse(text, p) else {
        return;
    };
    if scene.validate(p).is_ok() {
        let back = serde_json::to_string(&scene).expect("a parsed scene serialises");
        let again = flip::scene::Scene::parse(&back, p).expect("a serialised scene parses");
        again
            .validate(p)
            .expect("a valid scene stays valid after a round trip");
        // The budget estimate runs on every accepted scene before any GPU work.
        let _ = flip::budget::estimate(&again);
    }
});
