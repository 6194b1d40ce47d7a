//! Gravity on every face (shaders/forces_apply.wgsl).

use crate::gpu::kernel::{Kernel, RW};
use crate::sim::state::SimState;

pub struct ForcesApply {
    kernel: Kernel,
    group: wgpu::BindGroup,
}

impl ForcesApply {
    pub fn new(device: &wgpu::Device, s: &SimState) -> Self {
        let kernel = Kernel::new(device, "forces_apply", &[RW]);
        let group = kernel.bind(device, &s.params, &[&s.faces]);
        ForcesApply { kernel, group }
    }

    pub fn record(&self, pass: &mut wgpu::ComputePass<'_>, s: &SimState) {
        self.kernel.dispatch(pass, &self.group, s.faces_n);
    }
}
