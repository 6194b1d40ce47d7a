//! The grid-to-particle gather, the advection and the seeding relaxation on the adapter.

use crate::gpu::kernel::{RO, RW};
use crate::sim::passes::single::{Over, SinglePass};
use crate::sim::state::SimState;

/// Grid to particles: FLIP/PIC blend.
pub fn g2p_gather(d: &wgpu::Device, s: &SimState) -> SinglePass {
    let b = [&s.pos, &s.vel, &s.faces, &s.faces_old];
    SinglePass::new(d, s, "g2p_gather", &[RO, RW, RO, RO], &b, Over::Particles)
}

/// RK2 advection in the end field plus the displacement, wall marching and collisions.
pub fn particles_advect(d: &wgpu::Device, s: &SimState) -> SinglePass {
    let b = [
        &s.pos,
        &s.vel,
        &s.faces,
        &s.sdf,
        &s.reduce,
        &s.solid,
        &s.faces_tmp,
        &s.sink,
        &s.solid_vel,
    ];
    SinglePass::new(
        d,
        s,
        "particles_advect",
        &[RW, RW, RO, RO, RW, RO, RO, RO, RO],
        &b,
        Over::Particles,
    )
}

/// One gradient step of the seeding's density error over the particle
/// positions (before the first frame only).
pub fn particles_relax(d: &wgpu::Device, s: &SimState) -> SinglePass {
    let b = [
        &s.pos,
        &s.density,
        &s.psi_target,
        &s.solid,
        &s.density_scale,
        &s.sdf,
    ];
    SinglePass::new(
        d,
        s,
        "particles_relax",
        &[RW, RO, RO, RO, RO, RO],
        &b,
        Over::Particles,
    )
}
