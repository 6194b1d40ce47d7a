//! Particle-to-grid: fixed-point scatter, then normalisation by the weights
//! (shaders/p2g_scatter.wgsl, shaders/p2g_normalize.wgsl).

use crate::gpu::kernel::{Kernel, RO, RW};
use crate::sim::state::SimState;

pub struct P2gScatter {
    kernel: Kernel,
    group: wgpu::BindGroup,
}

impl P2gScatter {
    pub fn new(device: &wgpu::Device, s: &SimState) -> Self {
        let kernel = Kernel::new(device, "p2g_scatter", &[RO, RO, RW, RW, RW, RW, RO, RW]);
        let group = kernel.bind(
            device,
            &s.params,
            &[
                &s.pos, &s.vel, &s.mom, &s.wsum, &s.density, &s.count, &s.solid, &s.reduce,
            ],
        );
        P2gScatter { kernel, group }
    }

    pub fn record(&self, pass: &mut wgpu::ComputePass<'_>, s: &SimState) {
        self.kernel.dispatch(pass, &self.group, s.particles);
    }
}
pub struct P2gNormalize {
    kernel: Kernel,
    group: wgpu::BindGroup,
}

impl P2gNormalize {
    pub fn new(device: &wgpu::Device, s: &SimState) -> Self {
        let kernel = Kernel::new(device, "p2g_normalize", &[RO, RO, RW, RW]);
        let group = kernel.bind(device, &s.params, &[&s.mom, &s.wsum, &s.faces, &s.valid]);
        P2gNormalize { kernel, group }
    }

    pub fn record(&self, pass: &mut wgpu::ComputePass<'_>, s: &SimState) {
        self.kernel.dispatch(pass, &self.group, s.faces_n);
    }
}
