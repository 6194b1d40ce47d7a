//! Pressure-gradient subtraction (shaders/pressure_apply.wgsl).

use crate::gpu::kernel::{Kernel, RO, RW};
use crate::sim::state::SimState;

pub struct PressureApply {
    kernel: Kernel,
    group: wgpu::BindGroup,
}

impl PressureApply {
    pub fn new(device: &wgpu::Device, s: &SimState) -> Self {
        let kernel = Kernel::new(device, "pressure_apply", &[RW, RW, RO, RO, RO]);
        let group = kernel.bind(
            device,
            &s.params,
            &[&s.faces, &s.valid, &s.cell_type, &s.pressure, &s.density],
        );
        PressureApply { kernel, group }
    }

    pub fn record(&self, pass: &mut wgpu::ComputePass<'_>, s: &SimState) {
        self.kernel.dispatch(pass, &self.group, s.faces_n);
    }
}
