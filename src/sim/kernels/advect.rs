//! RK2 advection, the density projection's displacement and collisions
//! (shaders/particles_advect.wgsl).

use crate::gpu::kernel::{Kernel, RO, RW};
use crate::sim::state::SimState;

pub struct ParticlesAdvect {
    kernel: Kernel,
    group: wgpu::BindGroup,
}

impl ParticlesAdvect {
    pub fn new(device: &wgpu::Device, s: &SimState) -> Self {
        let kernel = Kernel::new(
            device,
            "particles_advect",
            &[RW, RW, RO, RO, RO, RW, RO, RO],
        );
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
                &s.faces_tmp,
            ],
        );
        ParticlesAdvect { kernel, group }
    }

    pub fn record(&self, pass: &mut wgpu::ComputePass<'_>, s: &SimState) {
        self.kernel.dispatch(pass, &self.group, s.particles);
    }
}

/// The density projection's displacement grad psi on the faces, into the
/// extrapolation's scratch buffer (free once G2P has run)
/// (shaders/faces_psi_gradient.wgsl).
pub struct FacesPsiGradient {
    kernel: Kernel,
    group: wgpu::BindGroup,
}

impl FacesPsiGradient {
    pub fn new(device: &wgpu::Device, s: &SimState) -> Self {
        let kernel = Kernel::new(device, "faces_psi_gradient", &[RO, RO, RO, RW]);
        let group = kernel.bind(
            device,
            &s.params,
            &[&s.psi, &s.cell_type, &s.density, &s.faces_tmp],
        );
        FacesPsiGradient { kernel, group }
    }

    pub fn record(&self, pass: &mut wgpu::ComputePass<'_>, s: &SimState) {
        self.kernel.dispatch(pass, &self.group, s.faces_n);
    }
}
