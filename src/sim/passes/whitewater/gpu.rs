//! The whitewater on the adapter: its three kernels over one binding list
//! (diffuse.wgsl), its buffers (the parameters, the diffuse particles'
//! slots, the allocator and the cells' counts); a substep reads its
//! allocator back with the step's other figures (the slots in use bound the
//! next advance).

use super::{Diffuse, WhitewaterParams, DIFFUSE_BYTES};
use crate::error::GpuError;
use crate::gpu::kernel::{Kernel, RO, RW};
use crate::gpu::readback::read_buffer;
use crate::sim::state::SimState;

pub struct WhitewaterGpu {
    potential: Kernel,
    emit: Kernel,
    advance: Kernel,
    groups: [wgpu::BindGroup; 3],
    params: wgpu::Buffer,
    pub diffuse: wgpu::Buffer,
    state: wgpu::Buffer,
    pub capacity: u32,
    /// Slots in use at the substep's start (the advance's threads).
    count: u32,
}

impl WhitewaterGpu {
    /// Binding list of the three kernels (diffuse.wgsl, bindings 1..).
    const BINDINGS: [crate::gpu::Binding; 11] = [RO, RW, RW, RW, RO, RO, RO, RO, RO, RO, RO];

    pub fn new(device: &wgpu::Device, s: &SimState, capacity: u32) -> Self {
        let buf = |label: &str, size: u64, usage: wgpu::BufferUsages| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size.max(16),
                usage,
                mapped_at_creation: false,
            })
        };
        let rw = wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_SRC
            | wgpu::BufferUsages::COPY_DST;
        let params = buf(
            "whitewater params",
            std::mem::size_of::<WhitewaterParams>() as u64,
            rw,
        );
        let diffuse = buf("diffuse", capacity as u64 * DIFFUSE_BYTES, rw);
        let state = buf("whitewater allocator", 16, rw);
        let count = buf("whitewater counts", s.cells_n as u64 * 4, rw);
        let buffers = [
            &params,
            &diffuse,
            &state,
            &count,
            &s.faces,
            &s.density,
            &s.cell_type,
            &s.solid,
            &s.sdf,
            &s.sink,
            &s.solid_vel,
        ];
        let kernel = |name| crate::sim::shaders::kernel(device, name, &Self::BINDINGS);
        let (potential, emit, advance) = (
            kernel("whitewater_potential"),
            kernel("whitewater_emit"),
            kernel("whitewater_advance"),
        );
        let groups = [&potential, &emit, &advance].map(|k| k.bind(device, &s.params, &buffers));
        WhitewaterGpu {
            potential,
            emit,
            advance,
            groups,
            params,
            diffuse,
            state,
            capacity,
            count: 0,
        }
    }

    /// This substep's parameters, and the allocator set to the slots in use
    /// with nothing requested yet (written before the commands recorded
    /// after it run: the next submission's queue writes come first).
    pub fn begin(&mut self, queue: &wgpu::Queue, w: &WhitewaterParams) {
        queue.write_buffer(&self.params, 0, bytemuck::bytes_of(w));
        queue.write_buffer(&self.state, 0, bytemuck::cast_slice(&[w.count, 0u32, 0, 0]));
        self.count = w.count;
    }

    /// The advance over the slots in use, then the potentials and the
    /// emission over the cells.
    pub fn record(&self, pass: &mut wgpu::ComputePass<'_>, s: &SimState) {
        if self.count > 0 {
            self.advance.dispatch(pass, &self.groups[2], self.count);
        }
        self.potential.dispatch(pass, &self.groups[0], s.cells_n);
        self.emit.dispatch(pass, &self.groups[1], s.cells_n);
    }

    /// Bytes of the allocator the substep's readback carries.
    pub const READBACK: u64 = 16;

    /// Copies the allocator into the substep's readback `staging` at `at`
    /// (`slots_in_use` reads it there).
    pub fn copy_out(&self, enc: &mut wgpu::CommandEncoder, staging: &wgpu::Buffer, at: u64) {
        enc.copy_buffer_to_buffer(&self.state, 0, staging, at, Self::READBACK);
    }

    /// The slots in use from the allocator's copied bytes (never past the
    /// capacity: a block that did not fit was cut at it).
    pub fn slots_in_use(&self, bytes: &[u8]) -> u32 {
        u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]).min(self.capacity)
    }

    /// The first `n` slots.
    pub fn read(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        n: u32,
    ) -> Result<Vec<Diffuse>, GpuError> {
        if n == 0 {
            return Ok(Vec::new());
        }
        let raw = read_buffer(device, queue, &self.diffuse, n as u64 * DIFFUSE_BYTES)?;
        Ok(bytemuck::pod_collect_to_vec(&raw))
    }

    /// Loads `d` into slots 0.. (a frame's compaction, a checkpoint).
    pub fn write(&mut self, queue: &wgpu::Queue, d: &[Diffuse]) -> Result<(), GpuError> {
        if d.len() > self.capacity as usize {
            return Err(GpuError::TooLarge {
                what: "whitewater particles".into(),
                needed: d.len().to_string(),
                limit: self.capacity.to_string(),
            });
        }
        if !d.is_empty() {
            queue.write_buffer(&self.diffuse, 0, bytemuck::cast_slice(d));
        }
        self.count = d.len() as u32;
        Ok(())
    }
}
