//! The simulation's WGSL sources, embedded at compile time. Every kernel is
//! the constants of `sim::contract` (emitted as WGSL), `common.wgsl`, its
//! own file (in its pass folder, `sim::passes`) and the helper files it
//! calls (WGSL has no include).

use crate::gpu::{Binding, Kernel};

use crate::sim::passes::lattice::{COMMON, DISTANCE, MOTION, SPLAT, SURFACE};
use crate::sim::passes::whitewater::DIFFUSE;

/// Helper files appended to the kernels that call one of their functions.
pub const HELPERS: &[&str] = &[SURFACE, DISTANCE, SPLAT, MOTION, DIFFUSE];

/// (name, source) of every kernel file (`sim::passes`' groups), for
/// pipelines and for validation.
pub fn kernels() -> impl Iterator<Item = (&'static str, &'static str)> {
    crate::sim::passes::GROUPS
        .iter()
        .flat_map(|g| g.iter().copied())
}

/// Whether a kernel calls a function of the helper file `helper`.
fn uses(helper: &str, body: &str) -> bool {
    helper
        .split("fn ")
        .skip(1)
        .filter_map(|f| f.split('(').next())
        .any(|name| body.contains(&format!("{name}(")))
}

/// Full source of kernel `name`: the common prelude, the kernel, and the
/// helper files (free surface, distance field) whose functions it calls
/// (WGSL resolves module-scope names in any order, so they may follow the
/// bindings they read).
pub fn source(name: &str) -> String {
    let body = kernels()
        .find(|(n, _)| *n == name)
        .map(|(_, s)| s)
        .unwrap_or_else(|| panic!("unknown kernel {name}: add it to its group's WGSL table"));
    let mut src = format!("{}{COMMON}\n{body}", crate::sim::contract::wgsl_prelude());
    // A helper may call another's functions (motion.wgsl's push_out calls
    // distance.wgsl's): take what the kernel or any helper taken calls, to
    // a fixed point, each once, in the table's order.
    let mut taken = [false; HELPERS.len()];
    let mut calls = body.to_string();
    while let Some(i) = (0..HELPERS.len()).find(|&i| !taken[i] && uses(HELPERS[i], &calls)) {
        taken[i] = true;
        calls.push_str(HELPERS[i]);
    }
    for (h, _) in HELPERS.iter().zip(taken).filter(|(_, t)| *t) {
        src.push('\n');
        src.push_str(h);
    }
    src
}

/// The simulation's kernel `name` (its full source, `source`), with its
/// bindings 1.. (`gpu::Kernel::new`).
pub fn kernel(device: &wgpu::Device, name: &'static str, buffers: &[Binding]) -> Kernel {
    Kernel::new(device, name, &source(name), buffers)
}
