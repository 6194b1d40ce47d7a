//! One GPU context per test binary, shared by its tests (included with
//! `#[path]`): creating a device on lavapipe costs more than most tests.
#![allow(dead_code)]

use flip::gpu::GpuContext;
use std::sync::OnceLock;

pub fn gpu() -> &'static GpuContext {
    static GPU: OnceLock<GpuContext> = OnceLock::new();
    GPU.get_or_init(|| {
        GpuContext::new().expect("a GPU adapter (lavapipe: apt-get install mesa-vulkan-drivers)")
    })
}
