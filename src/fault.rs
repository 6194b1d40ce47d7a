//! Fault injection for the crash tests, compiled in only with the
//! `fault-injection` feature (the test suite turns it on through the
//! self dev-dependency in Cargo.toml; a normal build has no hook and reads
//! no variable). `FLIP_TEST_KILL_AT=POINT:FRAME` makes the process
//! abort (as a `kill -9` would, no unwinding, no destructors) at a named point
//! of the bake, so tests can interrupt it at exactly the moment they mean to:
//! a real signal's timing is too flaky to hit "half-way through a checkpoint".
//!
//! Points: `frame` (a frame's particle file is written to its temporary name
//! but not yet renamed), `unlisted` (the file is in place, the manifest does
//! not list it yet), `checkpoint` (half of a checkpoint is on disk under its
//! temporary name), `after` (the frame and its checkpoint are done).

#[cfg(feature = "fault-injection")]
use std::sync::OnceLock;

pub const ENV: &str = "FLIP_TEST_KILL_AT";

#[cfg(feature = "fault-injection")]
fn target() -> Option<&'static (String, u32)> {
    static T: OnceLock<Option<(String, u32)>> = OnceLock::new();
    T.get_or_init(|| {
        let v = std::env::var(ENV).ok()?;
        let (p, f) = v.split_once(':')?;
        Some((p.trim().to_owned(), f.trim().parse().ok()?))
    })
    .as_ref()
}

/// Whether the process is asked to die at `point` of `frame`.
#[cfg(feature = "fault-injection")]
pub fn armed(point: &str, frame: u32) -> bool {
    target().is_some_and(|(p, f)| p == point && *f == frame)
}

/// Never, without the `fault-injection` feature.
#[cfg(not(feature = "fault-injection"))]
#[inline(always)]
pub fn armed(_point: &str, _frame: u32) -> bool {
    false
}

/// Aborts the process if it is asked to die here.
pub fn at(point: &str, frame: u32) {
    if armed(point, frame) {
        eprintln!("{ENV}: aborting at {point}:{frame}");
        std::process::abort();
    }
}
