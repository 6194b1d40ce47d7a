//! The passes of a substep, one folder per group of passes (the phases of
//! `sim::substep` call them): each folder holds its WGSL kernels, `gpu.rs`
//! (their bindings, buffers and dispatch sizes) and `native.rs` (the same
//! rules in native code, in the same operations and order), with any
//! native schedule beside them (`transfer::order`, `faces::spans`, the
//! SSE2 lanes of `lattice`). The schedules that drive them are
//! `sim::wgsl::GpuPasses` and `sim::native::NativePasses`; tests/passes.rs
//! holds each phase's two sides together.
//!
//! The native files (`native.rs`, `spans.rs`, `order.rs`, `lattice/`,
//! `pressure/native/`) name nothing of the GPU (tests/architecture.rs).

// The passes index xyz lanes by axis, as the WGSL does.
#![allow(clippy::needless_range_loop)]

pub mod bench;
pub mod cells;
pub mod density;
pub mod faces;
pub mod flood;
pub mod lattice;
pub mod particles;
pub mod pressure;
pub mod single;
pub mod transfer;
pub mod whitewater;

/// Every kernel file, group by group.
pub const GROUPS: &[&[(&str, &str)]] = &[
    transfer::WGSL,
    cells::WGSL,
    faces::WGSL,
    density::WGSL,
    pressure::WGSL,
    particles::WGSL,
    flood::WGSL,
    whitewater::WGSL,
    bench::WGSL,
];
