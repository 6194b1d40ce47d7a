//! Manning bed friction on the horizontal faces of the water column
//! (shaders/bed_friction.wgsl). Owns the one buffer only it reads: Manning's
//! n per solid cell (the roughness of a bed made of that cell), built once
//! from the scene; the domain floor's n is `Params::manning_n`.

use crate::collision::SolidField;
use crate::gpu::kernel::{Kernel, RO, RW};
use crate::scene::Scene;
use crate::sim::state::SimState;
use wgpu::util::DeviceExt;

pub struct BedFriction {
    kernel: Kernel,
    group: wgpu::BindGroup,
    _bed_n: wgpu::Buffer,
}

/// Manning's n per cell: the roughness raster of the DEM that makes the
/// cell solid, else the `manning_n` of the obstacle that does (box, STL or
/// DEM: `SolidField::owner`), else `physics.manning_n`.
pub fn bed_roughness(scene: &Scene, solids: &SolidField) -> Vec<f32> {
    let uniform = scene.physics.manning_n;
    solids
        .owner
        .iter()
        .zip(&solids.bed_n)
        .map(|(&o, &raster)| {
            let ob = (o > 0)
                .then(|| scene.obstacles.get(o as usize - 1))
                .flatten();
            // A DEM's roughness raster, where that DEM owns the cell.
            if ob.is_some_and(|ob| ob.manning_n_raster.is_some()) && raster.is_finite() {
                return raster;
            }
            ob.and_then(|ob| ob.manning_n).unwrap_or(uniform) as f32
        })
        .collect()
}

impl BedFriction {
    /// `None` when no bed is rough (free slip everywhere): the pass is not
    /// recorded, so such scenes run as before.
    pub fn new(
        device: &wgpu::Device,
        s: &SimState,
        scene: &Scene,
        solids: &SolidField,
    ) -> Option<Self> {
        let rough = scene.physics.manning_n > 0.0
            || scene
                .obstacles
                .iter()
                .any(|o| o.manning_n.is_some_and(|n| n > 0.0) || o.manning_n_raster.is_some());
        if !rough {
            return None;
        }
        let n = bed_roughness(scene, solids);
        let bed_n = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("bed manning n"),
            contents: bytemuck::cast_slice(&n),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let kernel = Kernel::new(device, "bed_friction", &[RW, RO, RO, RO, RO]);
        let group = kernel.bind(
            device,
            &s.params,
            &[&s.faces, &s.cell_type, &s.density, &bed_n, &s.faces_old],
        );
        Some(BedFriction {
            kernel,
            group,
            _bed_n: bed_n,
        })
    }

    pub fn record(&self, pass: &mut wgpu::ComputePass<'_>, s: &SimState) {
        self.kernel.dispatch(pass, &self.group, s.faces_n);
    }
}
