//! What a frame's particles measure, defined once: the liquid volume the bake
//! writes into `cache.json` and `flip inspect` recomputes from the files, the
//! particle mass and the kinetic energy.

use crate::frame::PointFrame;
use crate::grid::Grid;

/// Density of water, kg/m^3.
pub const WATER_DENSITY: f64 = 1000.0;

/// Volume of liquid: h^3 * sum over cells of min(1, rho / rho0), where rho
/// is the particles' trilinear density at cell centres (weights clamped at
/// the walls, as the GPU's density correction does) and rho0 the seeding
/// density. Over-packed cells show as lost volume; the smoothing makes the
/// figure insensitive to particles merely shuffling across cell faces, which
/// a raw count per cell is not (it reads +-8% on an incompressible flow).
pub fn fluid_volume(points: &PointFrame, grid: &Grid, ppc: u32) -> f64 {
    let mut rho = vec![0f64; grid.cell_count()];
    let d = grid.dims.map(|n| n as i64);
    for p in &points.positions {
        let g: [f64; 3] = [0, 1, 2].map(|a| (p[a] as f64 - grid.origin[a]) / grid.cell_size - 0.5);
        let b = g.map(|x| x.floor());
        for k in 0..8u32 {
            let mut w = 1.0;
            let mut c = [0u32; 3];
            for a in 0..3 {
                let o = ((k >> a) & 1) as f64;
                let f = g[a] - b[a];
                w *= if o == 1.0 { f } else { 1.0 - f };
                c[a] = (b[a] as i64 + o as i64).clamp(0, d[a] - 1) as u32;
            }
            rho[grid.index(c[0], c[1], c[2])] += w;
        }
    }
    let full: f64 = rho.iter().map(|&r| (r / ppc as f64).min(1.0)).sum();
    full * grid.cell_size.powi(3)
}

/// Mass of one particle, kg: water filling a cell, shared by `ppc` particles.
pub fn particle_mass(cell_size: f64, ppc: u32) -> f64 {
    WATER_DENSITY * cell_size * cell_size * cell_size / ppc.max(1) as f64
}

/// |v|^2 of one particle, in f64.
pub fn speed_squared(v: &[f32; 3]) -> f64 {
    v.iter().map(|&x| (x as f64) * (x as f64)).sum()
}

/// Kinetic energy, J: 0.5 * m * |v|^2 summed over the particles, with the
/// mass of [`particle_mass`].
pub fn kinetic_energy(points: &PointFrame, cell_size: f64, ppc: u32) -> f64 {
    let v2: f64 = points.velocities.iter().map(speed_squared).sum();
    0.5 * particle_mass(cell_size, ppc) * v2
}
