//! Zero normal velocity at solid faces, faces inside solids left to the
//! extrapolation (shaders/boundary_enforce.wgsl).

use crate::gpu::kernel::{Kernel, RO, RW};
use crate::sim::state::SimState;

pub struct BoundaryEnforce {
    kernel: Kernel,
    group: wgpu::BindGroup,
}

impl BoundaryEnforce {
    pub fn new(device: &wgpu::Device, s: &SimState) -> Self {
        let kernel = Kernel::new(device, "boundary_enforce", &[RW, RO, RW]);
        let group = kernel.bind(device, &s.params, &[&s.faces, &s.cell_type, &s.valid]);
        BoundaryEnforce { kernel, group }
    }

    pub fn record(&self, pass: &mut wgpu::ComputePass<'_>, s: &SimState) {
        self.kernel.dispatch(pass, &self.group, s.faces_n);
    }
}
