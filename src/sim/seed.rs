//! Initial particles: `particles_per_cell` per cell of each fluid block, one
//! in each sub-cell of a regular lattice, jittered uniformly inside its
//! sub-cell. A regular lattice aliases with the grid in FLIP (every particle
//! sees the same stencil weights, so modes the lattice cannot represent
//! never damp); jitter breaks that. The old velocity-based density
//! correction read the jitter as compression and stirred the water; the
//! density projection now moves positions only (docs/method.md). The jitter
//! is a hash of the sub-cell index: the same scene seeds the same particles
//! on every machine.

use crate::collision::SolidField;
use crate::scene::Scene;

pub struct Seeded {
    pub positions: Vec<[f32; 4]>,
    pub velocities: Vec<[f32; 4]>,
    /// Particles each fluid block got (0: it lies wholly inside solids,
    /// outside the domain or inside earlier blocks; the bake refuses that).
    pub per_block: Vec<usize>,
}

/// Seeds every fluid block; points in closed cells, closer to a solid than
/// the collision margin (the open part of a cut cell is seeded), or
/// already covered by an earlier block are skipped. A box block takes the
/// sub-cells whose centres its box holds, a level block those whose
/// centres lie below its level inside its polygon, a mesh block those
/// whose centres lie inside its mesh (`solids.regions`, collision::regions; a mesh block
/// without them seeds nothing). Without `jitter`, each particle sits at its
/// sub-cell's centre (the density a block should have: `FlipWorld::relax`).
pub fn seed_particles(scene: &Scene, solids: &SolidField, jitter: bool) -> Seeded {
    seed(scene, solids, jitter, false)
}

/// Whether each fluid block seeds at least one particle: the seeding's
/// walk, each block stopped at its first particle (cheap even for a scene
/// too large to seed; the bake refuses a block that seeds none).
pub fn blocks_seeding_any(scene: &Scene, solids: &SolidField) -> Vec<bool> {
    let s = seed(scene, solids, true, true);
    s.per_block.iter().map(|&n| n > 0).collect()
}

/// The seeding walk; `first_only` stops each block at its first particle.
fn seed(scene: &Scene, solids: &SolidField, jitter: bool, first_only: bool) -> Seeded {
    let grid = &solids.grid;
    let per_axis = (scene.physics.particles_per_cell as f64).cbrt().round() as i64;
    let h = grid.cell_size;
    let s = h / per_axis as f64;
    let mut out = Seeded {
        positions: Vec::new(),
        velocities: Vec::new(),
        per_block: Vec::new(),
    };
    let mask_of = |bi: usize| solids.regions.fluid.get(bi).and_then(Option::as_ref);
    let sub = [0, 1, 2].map(|a| grid.dims[a] as i64 * per_axis);
    let amplitude = scene.physics.jitter;
    let closed = solids.closed();
    let margin = crate::collision::cut::MARGIN_CELLS * h;
    for (bi, block) in scene.fluid.iter().enumerate() {
        let before = out.positions.len();
        let mask = mask_of(bi);
        // Sub-lattice points (centres of sub-cells) whose centre lies in the
        // box, or the index box of the mesh's samples.
        let (lo, hi) = match (&block.bounds(&scene.domain), mask) {
            (Some(b), _) => (
                [0, 1, 2].map(|a| (((b.min[a] - grid.origin[a]) / s - 0.5).ceil() as i64).max(0)),
                [0, 1, 2].map(|a| {
                    (((b.max[a] - grid.origin[a]) / s - 0.5).floor() as i64).min(sub[a] - 1)
                }),
            ),
            (None, Some(m)) => (
                m.lo,
                [0, 1, 2].map(|a| (m.lo[a] + m.dims[a] as i64 - 1).min(sub[a] - 1)),
            ),
            (None, None) => ([0; 3], [-1; 3]),
        };
        'walk: for k in lo[2]..=hi[2] {
            for j in lo[1]..=hi[1] {
                for i in lo[0]..=hi[0] {
                    if first_only && out.positions.len() > before {
                        break 'walk;
                    }
                    let c = [i, j, k];
                    // A box takes every sample of its index box; a level
                    // block the samples whose centre lies under its level
                    // inside its polygon; a mesh those its mask holds.
                    let inside = block.aabb.is_some()
                        || match block
                            .holds([0, 1, 2].map(|a| grid.origin[a] + (c[a] as f64 + 0.5) * s))
                        {
                            Some(b) => b,
                            None => mask.is_some_and(|m| m.contains(c)),
                        };
                    if !inside {
                        continue;
                    }
                    let cell = [0, 1, 2].map(|a| (c[a] / per_axis) as u32);
                    let ci = grid.index(cell[0], cell[1], cell[2]);
                    if closed[ci] != 0 {
                        continue;
                    }
                    // Only cells near a surface need the distance test.
                    let centre = [0, 1, 2].map(|a| grid.origin[a] + (c[a] as f64 + 0.5) * s);
                    if (solids.sdf[ci] as f64) < 2.0 * h && solids.sdf_at(centre) < margin {
                        continue;
                    }
                    let r = if jitter {
                        jitter_of([i as u64, j as u64, k as u64], bi as u64, amplitude)
                    } else {
                        [0.5; 3]
                    };
                    let p = [0, 1, 2].map(|a| grid.origin[a] + (c[a] as f64 + r[a]) * s);
                    // A box's particles stay in the box; a mesh's in their
                    // sub-cell, whose centre is inside the mesh.
                    // (A level block's, under its level.)
                    let p = match (&block.aabb, block.level) {
                        (Some(b), _) => [0, 1, 2].map(|a| p[a].clamp(b.min[a], b.max[a])),
                        (None, Some(l)) => [p[0], p[1], p[2].min(l)],
                        (None, None) => p,
                    };
                    let earlier =
                        scene.fluid[..bi]
                            .iter()
                            .enumerate()
                            .any(|(oi, o)| match o.holds(p) {
                                Some(b) => b,
                                None => mask_of(oi).is_some_and(|m| m.contains(c)),
                            });
                    if earlier {
                        continue;
                    }
                    let v = block.velocity;
                    out.positions
                        .push([p[0] as f32, p[1] as f32, p[2] as f32, 0.0]);
                    // vel.w: -(block + 1), the particle's origin (the
                    // render attribute `source`; sources' are s + 1).
                    out.velocities.push([
                        v[0] as f32,
                        v[1] as f32,
                        v[2] as f32,
                        -(bi as f32 + 1.0),
                    ]);
                }
            }
        }
        out.per_block.push(out.positions.len() - before);
    }
    out
}

/// The fluid block a seeded position `x` belongs to: the first box or
/// level block that holds it, or the first mesh whose sample (sub-cell)
/// holds it.
pub(crate) fn block_of(scene: &Scene, solids: &SolidField, x: [f64; 3]) -> Option<usize> {
    let grid = &solids.grid;
    let per_axis = crate::collision::regions::per_axis(scene.physics.particles_per_cell);
    let s = grid.cell_size / per_axis as f64;
    let c = [0, 1, 2].map(|a| ((x[a] - grid.origin[a]) / s).floor() as i64);
    scene
        .fluid
        .iter()
        .enumerate()
        .position(|(bi, b)| match b.holds(x) {
            Some(inside) => inside,
            None => solids
                .regions
                .fluid
                .get(bi)
                .and_then(Option::as_ref)
                .is_some_and(|m| m.contains(c)),
        })
}

/// A point of the unit cube from a sub-cell index (splitmix64 of the index),
/// within `amplitude` / 2 of the centre (at most 0.45: no particle starts on
/// a sub-cell face).
pub(crate) fn jitter_of(c: [u64; 3], block: u64, amplitude: f64) -> [f64; 3] {
    let mut x = c[0].wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ c[1].wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ c[2].wrapping_mul(0x1656_67B1_9E37_79F9)
        ^ block.wrapping_mul(0x27D4_EB2F_1656_67C5);
    [0, 1, 2].map(|_| {
        x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = x;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        0.5 + amplitude * ((z >> 11) as f64 / (1u64 << 53) as f64 - 0.5)
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn jitter_stays_in_its_sub_cell_and_varies() {
        let a = super::jitter_of([1, 2, 3], 0, 0.9);
        let b = super::jitter_of([2, 2, 3], 0, 0.9);
        assert!(a.iter().all(|x| (0.05..=0.95).contains(x)));
        assert_ne!(a, b);
        assert_eq!(a, super::jitter_of([1, 2, 3], 0, 0.9));
        assert_eq!(super::jitter_of([1, 2, 3], 0, 0.0), [0.5; 3]);
    }
}
