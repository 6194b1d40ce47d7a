//! Cell types: solid, fluid, air (shaders/cells_classify.wgsl).

use crate::gpu::kernel::{Kernel, RO, RW};
use crate::sim::state::SimState;

pub struct CellsClassify {
    kernel: Kernel,
    group: wgpu::BindGroup,
}

impl CellsClassify {
    pub fn new(device: &wgpu::Device, s: &SimState) -> Self {
        let kernel = Kernel::new(device, "cells_classify", &[RO, RO, RW, RO, RO]);
        let group = kernel.bind(
            device,
            &s.params,
            &[&s.solid, &s.count, &s.cell_type, &s.psi_target, &s.density],
        );
        CellsClassify { kernel, group }
    }

    pub fn record(&self, pass: &mut wgpu::ComputePass<'_>, s: &SimState) {
        self.kernel.dispatch(pass, &self.group, s.cells_n);
    }
}

/// Ghost-fluid weights of the free surface (shaders/cells_ghost.wgsl).
pub struct CellsGhost {
    kernel: Kernel,
    group: wgpu::BindGroup,
}

impl CellsGhost {
    pub fn new(device: &wgpu::Device, s: &SimState) -> Self {
        let kernel = Kernel::new(device, "cells_ghost", &[RO, RO, RW]);
        let group = kernel.bind(device, &s.params, &[&s.cell_type, &s.density, &s.ghost]);
        CellsGhost { kernel, group }
    }

    pub fn record(&self, pass: &mut wgpu::ComputePass<'_>, s: &SimState) {
        self.kernel.dispatch(pass, &self.group, s.cells_n);
    }
}
