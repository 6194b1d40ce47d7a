//! Grid-to-particle FLIP/PIC blend (shaders/g2p_gather.wgsl).

use crate::gpu::kernel::{Kernel, RO, RW};
use crate::sim::state::SimState;

pub struct G2pGather {
    kernel: Kernel,
    group: wgpu::BindGroup,
}

impl G2pGather {
    pub fn new(device: &wgpu::Device, s: &SimState) -> Self {
        let kernel = Kernel::new(device, "g2p_gather", &[RO, RW, RO, RO]);
        let group = kernel.bind(device, &s.params, &[&s.pos, &s.vel, &s.faces, &s.faces_old]);
        G2pGather { kernel, group }
    }

    pub fn record(&self, pass: &mut wgpu::ComputePass<'_>, s: &SimState) {
        self.kernel.dispatch(pass, &self.group, s.particles);
    }
}
