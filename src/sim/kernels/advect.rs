//! RK2 advection and collisions (shaders/particles_advect.wgsl).

use crate::gpu::kernel::{Kernel, RO, RW};
use crate::sim::state::SimState;

pub struct ParticlesAdvect {
    kernel: Kernel,
    group: wgpu::BindGroup,
}

impl ParticlesAdvect {
    pub fn new(device: &wgpu::Device, s: &SimState) -> Self {
        let kernel = Kernel::new(device, "particles_advect", &[RW, RW, RO, RO, RO, RW, RO]);
        let group = kernel.bind(
            device,
            &s.params,
            &[
                &s.pos,
                &s.vel,
                &s.faces,
                &s.faces_old,
                &s.sdf,
                &s.reduce,
                &s.solid,
            ],
        );
        ParticlesAdvect { kernel, group }
    }

    pub fn record(&self, pass: &mut wgpu::ComputePass<'_>, s: &SimState) {
        self.kernel.dispatch(pass, &self.group, s.particles);
    }
}
