//! Copies GPU buffers back to the CPU. Only what a frame writes (particles)
//! and a few scalars (max speed, residual) ever come back.

use crate::error::GpuError;

/// Copies `size` bytes of `src` into a fresh staging buffer and waits for it.
pub fn read_buffer(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    src: &wgpu::Buffer,
    size: u64,
) -> Result<Vec<u8>, GpuError> {
    Ok(read_buffers(device, queue, &[(src, size)])?.remove(0))
}

/// Reads several buffers back through one staging buffer and one wait, so a
/// frame's positions and velocities cost a single GPU round trip.
pub fn read_buffers(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    sources: &[(&wgpu::Buffer, u64)],
) -> Result<Vec<Vec<u8>>, GpuError> {
    // Copy offsets must be multiples of 4 (COPY_BUFFER_ALIGNMENT).
    let offsets: Vec<u64> = sources
        .iter()
        .scan(0u64, |at, &(_, size)| {
            let o = *at;
            *at += size.div_ceil(4) * 4;
            Some(o)
        })
        .collect();
    let total = sources
        .iter()
        .map(|&(_, size)| size.div_ceil(4) * 4)
        .sum::<u64>()
        .max(4);
    let staging = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: total,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("readback"),
    });
    for (&(src, size), &o) in sources.iter().zip(&offsets) {
        enc.copy_buffer_to_buffer(src, 0, &staging, o, size);
    }
    crate::gpu::counters::submit(queue, enc.finish());
    let bytes = map_staging(device, &staging, total)?;
    Ok(sources
        .iter()
        .zip(&offsets)
        .map(|(&(_, size), &o)| bytes[o as usize..(o + size) as usize].to_vec())
        .collect())
}

/// Maps an already-filled staging buffer and returns its bytes.
pub fn map_staging(
    device: &wgpu::Device,
    staging: &wgpu::Buffer,
    size: u64,
) -> Result<Vec<u8>, GpuError> {
    let slice = staging.slice(..size);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| GpuError::Readback(Box::new(e)))?;
    rx.recv()
        .map_err(|e| GpuError::Readback(Box::new(e)))?
        .map_err(|e| GpuError::Readback(Box::new(e)))?;
    super::counters::synced(size);
    let bytes = slice
        .get_mapped_range()
        .map_err(|e| GpuError::Readback(Box::new(e)))?
        .to_vec();
    staging.unmap();
    Ok(bytes)
}
