//! Right-hand sides of the two solves per step: the velocity divergence
//! (shaders/pressure_rhs.wgsl) and the density error of the position
//! projection (shaders/density_rhs.wgsl).

use crate::gpu::kernel::{Kernel, RO, RW};
use crate::sim::state::SimState;

pub struct PressureRhs {
    kernel: Kernel,
    group: wgpu::BindGroup,
}

impl PressureRhs {
    pub fn new(device: &wgpu::Device, s: &SimState) -> Self {
        let kernel = Kernel::new(device, "pressure_rhs", &[RO, RO, RW, RW]);
        let group = kernel.bind(
            device,
            &s.params,
            &[&s.faces, &s.cell_type, &s.rhs, &s.reduce],
        );
        PressureRhs { kernel, group }
    }

    pub fn record(&self, pass: &mut wgpu::ComputePass<'_>, s: &SimState) {
        self.kernel.dispatch(pass, &self.group, s.cells_n);
    }
}

pub struct DensityRhs {
    kernel: Kernel,
    group: wgpu::BindGroup,
}

impl DensityRhs {
    pub fn new(device: &wgpu::Device, s: &SimState) -> Self {
        let kernel = Kernel::new(device, "density_rhs", &[RO, RO, RW, RW, RO]);
        let group = kernel.bind(
            device,
            &s.params,
            &[&s.cell_type, &s.density, &s.rhs, &s.reduce, &s.psi_target],
        );
        DensityRhs { kernel, group }
    }

    pub fn record(&self, pass: &mut wgpu::ComputePass<'_>, s: &SimState) {
        self.kernel.dispatch(pass, &self.group, s.cells_n);
    }
}
