//! Initial particles: `particles_per_cell` per cell of each fluid block, on
//! a regular lattice (see `JITTER`); any jitter is a deterministic hash so
//! bakes stay reproducible.

use crate::collision::SolidField;
use crate::scene::Scene;

/// Jitter amplitude as a fraction of the sub-cell spacing. Zero: a regular
/// lattice is exactly at rest density, so the density correction leaves a
/// tank at rest (with jitter it reads the lattice noise as compression and
/// stirs the water).
const JITTER: f64 = 0.0;

pub struct Seeded {
    pub positions: Vec<[f32; 4]>,
    pub velocities: Vec<[f32; 4]>,
}

/// Hash of a lattice point to [-0.5, 0.5), stable across runs and platforms.
fn jitter(i: u64, salt: u64) -> f64 {
    let mut x = i.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ salt.wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    x ^= x >> 33;
    x = x.wrapping_mul(0xFF51_AFD7_ED55_8CCD);
    x ^= x >> 33;
    (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
}

/// Seeds every fluid block; points in solid cells or already covered by an
/// earlier block are skipped.
pub fn seed_particles(scene: &Scene, solids: &SolidField) -> Seeded {
    let grid = &solids.grid;
    let per_axis = (scene.physics.particles_per_cell as f64).cbrt().round() as i64;
    let h = grid.cell_size;
    let s = h / per_axis as f64;
    let amp = JITTER * s;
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
                    if scene.fluid[..bi].iter().any(|o| {
                        let p = [0, 1, 2].map(|a| grid.origin[a] + (c[a] as f64 + 0.5) * s);
                        o.aabb.contains(p)
                    }) {
                        continue;
                    }
                    let lin = (i + sub[0] * (j + sub[1] * k)) as u64;
                    let p = [0, 1, 2].map(|a| {
                        grid.origin[a] + (c[a] as f64 + 0.5) * s + amp * jitter(lin, a as u64 + 1)
                    });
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
