//! The liquid's implicit surface, sampled on a lattice finer than the
//! simulation grid: an SPH colour field (normalised particle density, as
//! splashsurf does) turned into a pseudo-distance, then clipped by the domain
//! walls and the obstacles.
//!
//! Why density rather than Zhu & Bridson's average position: on a regular
//! seeding the density field crosses half the rest density exactly half a
//! particle spacing beyond the outer particles (the midpoint rule of the
//! kernel's integral), so a flat face lands where the liquid's volume ends and
//! meshes keep their volume; the average-position surface sits inside it.
//!
//! Walls: particles within a kernel radius of a domain wall are mirrored
//! across it, so the field does not fade at the wall. The lattice's outermost
//! nodes lie half a sample outside the domain and take the wall's distance
//! (positive: outside the liquid), so every surface closes; the vertex on a
//! lattice edge through a wall is put on the wall. Water resting on the floor
//! thus ends in a flat cap exactly on the floor, and the mesh's volume is the
//! liquid's.
//!
//! Obstacles cut the field (`max(phi, -sdf)`) but are not mirrored: a mirror
//! image inside a thin plate would push density through it and grow a film
//! of phantom liquid on its dry side. The price is a slight rounding of the
//! surface along the line where it meets an obstacle.
//!
//! The lattice is processed in blocks (parallel, memory-bounded, and empty
//! blocks cost nothing); a node shared by two blocks gets the same value in
//! both, bit for bit, because both sum the same particles in the same order.

use crate::collision::boxes::box_sdf;
use crate::collision::SolidField;
use crate::frame::PointFrame;
use crate::grid::Grid;
use rayon::prelude::*;

/// Cells per block edge.
pub const BLOCK: u32 = 32;

/// Sample nodes at `origin + n * spacing`, `n` in `0..count` per axis. Node 0
/// lies half a sample below the domain minimum and the last node half a
/// sample beyond the maximum: the spacing is adjusted per axis (by less than
/// half a sample over the domain) so that every wall falls exactly midway
/// between two nodes, never on one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lattice {
    pub origin: [f64; 3],
    pub spacing: [f64; 3],
    pub count: [u32; 3],
}

impl Lattice {
    pub fn over(grid: &Grid, resolution: f64) -> Lattice {
        let target = grid.cell_size / resolution;
        let cells = [0, 1, 2].map(|a| {
            (grid.dims[a] as f64 * grid.cell_size / target)
                .round()
                .max(1.0)
        });
        let spacing = [0, 1, 2].map(|a| grid.dims[a] as f64 * grid.cell_size / cells[a]);
        Lattice {
            origin: [0, 1, 2].map(|a| grid.origin[a] - 0.5 * spacing[a]),
            spacing,
            count: cells.map(|c| c as u32 + 2),
        }
    }

    /// The smallest of the three spacings.
    pub fn min_spacing(&self) -> f64 {
        self.spacing.iter().copied().fold(f64::INFINITY, f64::min)
    }

    pub fn node_pos(&self, n: [u32; 3]) -> [f64; 3] {
        [0, 1, 2].map(|a| self.origin[a] + n[a] as f64 * self.spacing[a])
    }

    pub fn node_index(&self, n: [u32; 3]) -> u64 {
        n[0] as u64 + self.count[0] as u64 * (n[1] as u64 + self.count[1] as u64 * n[2] as u64)
    }

    /// Blocks along each axis.
    pub fn blocks(&self) -> [u32; 3] {
        self.count.map(|c| (c - 1).div_ceil(BLOCK))
    }

    /// First node and node count (inclusive of the far face) of block `b`.
    pub fn block_nodes(&self, b: [u32; 3]) -> ([u32; 3], [u32; 3]) {
        let n0 = b.map(|x| x * BLOCK);
        let size = [0, 1, 2].map(|a| (n0[a] + BLOCK).min(self.count[a] - 1) - n0[a] + 1);
        (n0, size)
    }
}

/// The particles the field is built from: the frame's own, then their mirror
/// images across the domain walls they are near.
pub struct Sources {
    pub pos: Vec<[f32; 3]>,
    pub vel: Vec<[f32; 3]>,
}

impl Sources {
    /// `support` is the kernel radius (metres). Particles that cannot touch
    /// the domain (non-finite, or more than `support` outside it) are left out.
    pub fn with_mirrors(points: &PointFrame, grid: &Grid, support: f64) -> Sources {
        let (lo, hi) = (grid.origin, grid.max());
        let mut pos = Vec::with_capacity(points.len());
        let mut vel = Vec::with_capacity(points.len());
        let zero = [0.0f32; 3];
        for (i, p) in points.positions.iter().enumerate() {
            let near = (0..3).all(|a| {
                let x = f64::from(p[a]);
                x.is_finite() && x > lo[a] - support && x < hi[a] + support
            });
            if near {
                pos.push(*p);
                let v = points.velocities.get(i).copied().unwrap_or(zero);
                vel.push(if v.iter().all(|x| x.is_finite()) {
                    v
                } else {
                    zero
                });
            }
        }
        let real = pos.len();
        for i in 0..real {
            let p = pos[i].map(|x| x as f64);
            // Per axis: the coordinate itself, then its images.
            let mut opts: [[Option<f64>; 3]; 3] = [[None; 3]; 3];
            for a in 0..3 {
                opts[a][0] = Some(p[a]);
                if p[a] >= lo[a] && p[a] - lo[a] < support {
                    opts[a][1] = Some(2.0 * lo[a] - p[a]);
                }
                if p[a] <= hi[a] && hi[a] - p[a] < support {
                    opts[a][2] = Some(2.0 * hi[a] - p[a]);
                }
            }
            if opts.iter().all(|o| o[1].is_none() && o[2].is_none()) {
                continue;
            }
            for ox in 0..3 {
                for oy in 0..3 {
                    for oz in 0..3 {
                        if ox + oy + oz == 0 {
                            continue;
                        }
                        let pick = [ox, oy, oz];
                        if let (Some(x), Some(y), Some(z)) = (opts[0][ox], opts[1][oy], opts[2][oz])
                        {
                            let mut v = vel[i];
                            for a in 0..3 {
                                if pick[a] != 0 {
                                    v[a] = -v[a];
                                }
                            }
                            pos.push([x as f32, y as f32, z as f32]);
                            vel.push(v);
                        }
                    }
                }
            }
        }
        Sources { pos, vel }
    }
}

/// The normalised poly6 kernel: `W(d) = 315 / (64 pi R^3) (1 - d^2/R^2)^3`,
/// smooth and without a square root.
#[derive(Debug, Clone, Copy)]
pub struct Kernel {
    pub support: f64,
    /// Particle volume times the kernel's normalisation.
    pub scale: f64,
}

impl Kernel {
    pub fn new(support: f64, particle_radius: f64) -> Kernel {
        let volume = (2.0 * particle_radius).powi(3);
        Kernel {
            support,
            scale: volume * 315.0 / (64.0 * std::f64::consts::PI * support.powi(3)),
        }
    }
}

/// What cuts the liquid's field: the domain box and the obstacles.
pub struct Clip<'a> {
    pub domain_min: [f64; 3],
    pub domain_max: [f64; 3],
    pub solid: Option<&'a SolidField>,
}

impl Clip<'_> {
    /// The cut at `p`, positive where the liquid may not be. Inside the domain
    /// only obstacles cut: the mirrored field needs no help there, and a wall
    /// distance would bend the free surface next to the wall. Outside, the
    /// wall distance makes every padding node positive; the crossing on an
    /// edge through a wall is then put on the wall by [`Clip::wall_on_edge`].
    pub fn at(&self, p: [f64; 3]) -> f64 {
        let wall = box_sdf(p, self.domain_min, self.domain_max);
        if wall > 0.0 {
            return wall;
        }
        match self.solid {
            Some(s) => -s.sdf_at(p),
            None => f64::NEG_INFINITY,
        }
    }

    /// The wall that the lattice edge from `a` to `a + len` along `axis`
    /// crosses, if any.
    pub fn wall_on_edge(&self, a: f64, len: f64, axis: usize) -> Option<f64> {
        let (lo, hi) = (self.domain_min[axis], self.domain_max[axis]);
        if a < lo && a + len > lo {
            Some(lo)
        } else if a < hi && a + len > hi {
            Some(hi)
        } else {
            None
        }
    }
}

/// Particle indices grouped by the blocks their kernel reaches: `(block, list)`.
pub fn bin_into_blocks(lat: &Lattice, src: &Sources, support: f64) -> Vec<([u32; 3], Vec<u32>)> {
    let nb = lat.blocks();
    let rn = lat.spacing.map(|h| support / h);
    let mut pairs: Vec<u64> = src
        .pos
        .par_iter()
        .enumerate()
        .fold(Vec::new, |mut out, (i, p)| {
            let mut br = [(0u32, 0u32); 3];
            for a in 0..3 {
                let u = (p[a] as f64 - lat.origin[a]) / lat.spacing[a];
                let n0 = (u - rn[a]).ceil().max(0.0);
                let n1 = (u + rn[a]).floor().min((lat.count[a] - 1) as f64);
                if n1 < n0 {
                    return out;
                }
                let (n0, n1) = (n0 as u32, n1 as u32);
                let b0 = if n0 == 0 { 0 } else { (n0 - 1) / BLOCK };
                let b1 = (n1 / BLOCK).min(nb[a] - 1);
                br[a] = (b0, b1);
            }
            for bz in br[2].0..=br[2].1 {
                for by in br[1].0..=br[1].1 {
                    for bx in br[0].0..=br[0].1 {
                        let b = bx as u64 + nb[0] as u64 * (by as u64 + nb[1] as u64 * bz as u64);
                        out.push(b << 32 | i as u64);
                    }
                }
            }
            out
        })
        .reduce(Vec::new, |mut a, mut b| {
            a.append(&mut b);
            a
        });
    pairs.par_sort_unstable();
    let mut groups = Vec::new();
    let mut start = 0;
    while start < pairs.len() {
        let b = pairs[start] >> 32;
        let mut end = start;
        while end < pairs.len() && pairs[end] >> 32 == b {
            end += 1;
        }
        let list = pairs[start..end].iter().map(|&x| x as u32).collect();
        let bx = (b % nb[0] as u64) as u32;
        let by = ((b / nb[0] as u64) % nb[1] as u64) as u32;
        let bz = (b / (nb[0] as u64 * nb[1] as u64)) as u32;
        groups.push(([bx, by, bz], list));
        start = end;
    }
    groups
}

/// The field on one block's nodes (x fastest): negative inside the liquid.
pub struct BlockField {
    pub n0: [u32; 3],
    pub size: [u32; 3],
    pub phi: Vec<f32>,
}

impl BlockField {
    pub fn at(&self, l: [u32; 3]) -> f32 {
        self.phi[(l[0] + self.size[0] * (l[1] + self.size[1] * l[2])) as usize]
    }
}

/// Scatters the block's particles into its nodes, then turns density into a
/// pseudo-distance `(iso - density) * support` and applies the clip.
pub fn block_field(
    lat: &Lattice,
    block: [u32; 3],
    list: &[u32],
    src: &Sources,
    k: &Kernel,
    iso: f64,
    clip: &Clip,
) -> BlockField {
    let (n0, size) = lat.block_nodes(block);
    let [sx, sy, sz] = size.map(|s| s as usize);
    let mut rho = vec![0f32; sx * sy * sz];
    let rn = lat.spacing.map(|h| k.support / h);
    let inv_rn2 = rn.map(|r| (1.0 / (r * r)) as f32);
    let scale = k.scale as f32;
    let span = 2 * rn.iter().copied().fold(0.0, f64::max).ceil() as usize + 2;
    let mut q2 = vec![vec![0f32; span]; 3];
    for &i in list {
        let p = src.pos[i as usize];
        let mut lo = [0usize; 3];
        let mut hi = [0usize; 3];
        let mut empty = false;
        for a in 0..3 {
            let u = (p[a] as f64 - lat.origin[a]) / lat.spacing[a] - n0[a] as f64;
            let l = (u - rn[a]).ceil().max(0.0);
            let h = (u + rn[a])
                .floor()
                .min((size[a] - 1) as f64)
                .min(l + (span - 1) as f64);
            if h < l {
                empty = true;
                break;
            }
            lo[a] = l as usize;
            hi[a] = h as usize;
            for n in lo[a]..=hi[a] {
                let d = (n as f64 - u) as f32;
                q2[a][n - lo[a]] = d * d * inv_rn2[a];
            }
        }
        if empty {
            continue;
        }
        for z in lo[2]..=hi[2] {
            let qz = q2[2][z - lo[2]];
            if qz >= 1.0 {
                continue;
            }
            for y in lo[1]..=hi[1] {
                let qyz = qz + q2[1][y - lo[1]];
                if qyz >= 1.0 {
                    continue;
                }
                let row = sx * (y + sy * z);
                // Branch-free over the whole row (nodes outside the kernel
                // get weight 0, which adds nothing): short rows vectorise.
                let dst = &mut rho[row + lo[0]..=row + hi[0]];
                for (r, &qx) in dst.iter_mut().zip(&q2[0]) {
                    let w = (1.0 - qyz - qx).max(0.0);
                    *r += scale * w * w * w;
                }
            }
        }
    }
    let (iso, support) = (iso as f32, k.support as f32);
    let mut phi = rho;
    for z in 0..sz {
        for y in 0..sy {
            for x in 0..sx {
                let idx = x + sx * (y + sy * z);
                let n = [n0[0] + x as u32, n0[1] + y as u32, n0[2] + z as u32];
                let liquid = (iso - phi[idx]) * support;
                phi[idx] = liquid.max(clip.at(lat.node_pos(n)) as f32);
                if phi[idx] == 0.0 {
                    // Nudged off zero so that `< 0` is the same test as "inside"
                    // in every cube and no vertex lands on a node.
                    phi[idx] = f32::MIN_POSITIVE;
                }
            }
        }
    }
    BlockField { n0, size, phi }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> Grid {
        Grid {
            origin: [0.0; 3],
            cell_size: 0.1,
            dims: [10, 6, 4],
        }
    }

    #[test]
    fn lattice_pads_the_domain_on_both_sides() {
        let l = Lattice::over(&grid(), 2.0);
        assert_eq!(l.count, [22, 14, 10]);
        let first = l.node_pos([0, 0, 0]);
        let last = l.node_pos([21, 13, 9]);
        assert!((first[0] + 0.025).abs() < 1e-12);
        assert!((last[0] - 1.025).abs() < 1e-12 && (last[2] - 0.425).abs() < 1e-12);
        let (n0, size) = l.block_nodes([0, 0, 0]);
        assert_eq!((n0, size), ([0; 3], [22, 14, 10]));
    }

    #[test]
    fn mirrors_appear_only_near_walls() {
        let g = grid();
        let f = PointFrame {
            positions: vec![
                [0.5, 0.3, 0.2],
                [0.01, 0.3, 0.01],
                [f32::NAN, 0.0, 0.0],
                [1e30, 0.3, 0.2],
            ],
            velocities: vec![[1.0, 2.0, 3.0]; 4],
            ids: vec![0, 1, 2, 3],
        };
        let s = Sources::with_mirrors(&f, &g, 0.05);
        // The corner particle has an image across x, across z, and across both.
        assert_eq!(s.pos.len(), 2 + 3);
        assert!(s
            .pos
            .iter()
            .any(|p| (p[0] + 0.01).abs() < 1e-6 && (p[2] + 0.01).abs() < 1e-6));
        assert!(s.vel[2..]
            .iter()
            .all(|v| v[1] == 2.0 && (v[0] == -1.0 || v[2] == -3.0)));
    }

    #[test]
    fn interior_density_is_the_rest_density() {
        // Particles on a lattice of spacing 2r fill space: density 1 inside.
        let g = Grid {
            origin: [0.0; 3],
            cell_size: 0.1,
            dims: [8, 8, 8],
        };
        let r = 0.025;
        let mut f = PointFrame::default();
        for k in 0..32 {
            for j in 0..32 {
                for i in 0..32 {
                    f.positions
                        .push([i, j, k].map(|n| (2.0 * r * (n as f64 + 0.5)) as f32));
                    f.velocities.push([0.0; 3]);
                    f.ids.push(f.ids.len() as u32);
                }
            }
        }
        let support = 4.0 * r;
        let src = Sources::with_mirrors(&f, &g, support);
        let lat = Lattice::over(&g, 2.0);
        let clip = Clip {
            domain_min: [-1.0; 3],
            domain_max: [2.0; 3],
            solid: None,
        };
        let k = Kernel::new(support, r);
        let groups = bin_into_blocks(&lat, &src, support);
        assert_eq!(groups.len(), 1);
        let b = block_field(&lat, groups[0].0, &groups[0].1, &src, &k, 0.5, &clip);
        // phi = (0.5 - rho) * support, so rho = 0.5 - phi / support.
        let rho = 0.5 - b.at([8, 8, 8]) as f64 / support;
        assert!((rho - 1.0).abs() < 0.02, "{rho}");
    }

    #[test]
    fn solid_distance_interpolates_between_centres() {
        let g = Grid {
            origin: [0.0; 3],
            cell_size: 1.0,
            dims: [2, 1, 1],
        };
        let s = SolidField {
            solid: vec![1, 0],
            sdf: vec![-0.5, 0.5],
            ..SolidField::empty(g)
        };
        assert!((s.sdf_at([1.0, 0.5, 0.5])).abs() < 1e-12);
        assert!((s.sdf_at([1.25, 0.5, 0.5]) - 0.25).abs() < 1e-12);
        assert!((s.sdf_at([9.0, 0.5, 0.5]) - 0.5).abs() < 1e-12);
    }
}
