//! `flip gpu`: which adapter the engine finds, and its limits.

use flip::gpu::GpuContext;

pub fn run_gpu() -> anyhow::Result<()> {
    let gpu = GpuContext::new()?;
    println!("adapter: {}", gpu.describe());
    println!(
        "timestamp queries: {}",
        if gpu.timestamps { "yes" } else { "no" }
    );
    println!(
        "limits: max_buffer_size {} MiB, max_storage_buffer_binding_size {} MiB, storage buffers per stage {}",
        gpu.limits.max_buffer_size >> 20,
        gpu.limits.max_storage_buffer_binding_size >> 20,
        gpu.limits.max_storage_buffers_per_shader_stage
    );
    Ok(())
}
