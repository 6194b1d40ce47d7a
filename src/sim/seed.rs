//! Initial particles: `particles_per_cell` per cell of each fluid block, on
//! a regular lattice. No jitter: a regular lattice is exactly at rest
//! density, so the density correction leaves a tank at rest; with jitter it
//! reads the lattice noise as compression and stirs the water (measured
//! 0.07 m/s in a 0.25 m tank).

use crate::collision::SolidField;
use crate::scene::Scene;

pub struct Seeded {
    pub positions: Vec<[f32; 4]>,
    pub velocities: Vec<[f32; 4]>,
}

/// Seeds every fluid block; points in solid cells or already covered by an
/// earlier block are skipped.
pub fn seed_particles(scene: &Scene, solids: &SolidField) -> Seeded {
    let grid = &solids.grid;
    let per_axis = (scene.physics.particles_per_cell as f64).cbrt().round() as i64;
    let h = grid.cell_size;
    let s = h / per_axis as f64;
    let mut out = Seeded {
        positions: Vec::new(),
        velocities: Vec::new(),
    };
    let sub = [0, 1, 2].map(|a| grid.dims[a] as i64 * per_axis);
    for (bi, block) in scene.fluid.iter().enumerate() {
        let b = &block.aabb;
        // Sub-lattice points (centres of sub-cells) whose centre lies in the box.
        let lo = [0, 1, 2].map(|a| (((b.min[a] - grid.origin[a]) / s - 0.5).ceil() as i64).max(0));
        let hi = [0, 1, 2]
            .map(|a| (((b.max[a] - grid.origin[a]) / s - 0.5).floor() as i64).min(sub[a] - 1));
        for k in lo[2]..=hi[2] {
            for j in lo[1]..=hi[1] {
                for i in lo[0]..=hi[0] {
                    let c = [i, j, k];
                    let cell = [0, 1, 2].map(|a| (c[a] / per_axis) as u32);
                    if solids.solid[grid.index(cell[0], cell[1], cell[2])] != 0 {
                        continue;
                    }
                    let p = [0, 1, 2].map(|a| grid.origin[a] + (c[a] as f64 + 0.5) * s);
                    if scene.fluid[..bi].iter().any(|o| o.aabb.contains(p)) {
                        continue;
                    }
                    let v = block.velocity;
                    out.positions
                        .push([p[0] as f32, p[1] as f32, p[2] as f32, 0.0]);
                    out.velocities
                        .push([v[0] as f32, v[1] as f32, v[2] as f32, 0.0]);
                }
            }
        }
    }
    out
}
