//! Cut cells: how much of each MAC face is open to the liquid (Batty,
//! Bertails and Bridson 2007, "A fast variational framework for accurate
//! solid-fluid coupling"). A voxel staircase closes whole faces, so water
//! sliding down a slope runs into a step at every cell; with open face
//! fractions the pressure solve sees the slope itself (docs/method.md).
//!
//! Each face is sampled on a 4 x 4 sub-grid. A sample is blocked when the
//! obstacle's own inside test says so on either side of the face, at an
//! eighth of a cell (the sub-cells of a 4x finer voxelisation, so what is
//! solid stays what the voxeliser says). Boxes and shells close whole faces
//! of their solid cells, as before; a face lying on a solid's surface is
//! closed, a face cut by it is partly open, and a thin wall closes the
//! faces it covers. Domain walls close the boundary faces.

use crate::grid::Grid;

/// Sub-samples per face side.
pub const SUB: usize = 4;
const ALL: u16 = u16::MAX;

/// Index of face (axis, c) in the MAC layout of `sim/passes/lattice/common.wgsl`
/// (u, then v, then w; x fastest in each).
pub fn face_index(grid: &Grid, axis: usize, c: [usize; 3]) -> usize {
    face_index_in(grid.dims.map(|n| n as usize), axis, c)
}

/// `face_index` for a grid of `d` cells.
fn face_index_in(d: [usize; 3], axis: usize, c: [usize; 3]) -> usize {
    let fd = face_grid(d, axis);
    face_offsets(d)[axis] + c[0] + fd[0] * (c[1] + fd[1] * c[2])
}

/// Start of the u, v and w faces in the MAC layout of a grid of `d` cells.
fn face_offsets(d: [usize; 3]) -> [usize; 3] {
    let n = |a: usize| face_grid(d, a).iter().product::<usize>();
    [0, n(0), n(0) + n(1)]
}

/// Dimensions of the face grid along `axis`.
pub fn face_grid(d: [usize; 3], axis: usize) -> [usize; 3] {
    let mut f = d;
    f[axis] += 1;
    f
}

pub fn face_count(grid: &Grid) -> usize {
    let d = grid.dims.map(|n| n as usize);
    face_offsets(d)[2] + face_grid(d, 2).iter().product::<usize>()
}

/// The blocked sub-samples of every face (bit s + 4 t), one obstacle after
/// another OR-ed in.
#[derive(Debug, Clone, PartialEq)]
pub struct FaceSamples {
    pub bits: Vec<u16>,
}

impl FaceSamples {
    /// Nothing blocked but the domain walls.
    pub fn walls(grid: &Grid) -> FaceSamples {
        let d = grid.dims.map(|n| n as usize);
        let mut bits = vec![0u16; face_count(grid)];
        for axis in 0..3 {
            let fd = face_grid(d, axis);
            for k in 0..fd[2] {
                for j in 0..fd[1] {
                    for i in 0..fd[0] {
                        let c = [i, j, k];
                        if c[axis] == 0 || c[axis] == d[axis] {
                            bits[face_index(grid, axis, c)] = ALL;
                        }
                    }
                }
            }
        }
        FaceSamples { bits }
    }

    /// Opens the boundary faces of the domain's face `2 * axis + side` (an
    /// open face, scene `boundaries`): no wall closes them; obstacles still
    /// block what they cover (`block_cells`, and `block_fine` from the
    /// inside). Call before the obstacles are added.
    pub fn open_boundary(&mut self, grid: &Grid, axis: usize, side: usize) {
        let d = grid.dims.map(|n| n as usize);
        let fd = face_grid(d, axis);
        let (t1, t2) = ((axis + 1) % 3, (axis + 2) % 3);
        for j in 0..fd[t2] {
            for i in 0..fd[t1] {
                let mut c = [0; 3];
                c[axis] = if side == 0 { 0 } else { d[axis] };
                c[t1] = i;
                c[t2] = j;
                self.bits[face_index(grid, axis, c)] = 0;
            }
        }
    }

    /// Closes every face of the cells `solid` marks (boxes, shells: their
    /// solid is exactly the cells).
    pub fn block_cells(&mut self, grid: &Grid, solid: &[u8]) {
        let d = grid.dims.map(|n| n as usize);
        for k in 0..d[2] {
            for j in 0..d[1] {
                for i in 0..d[0] {
                    if solid[i + d[0] * (j + d[1] * k)] == 0 {
                        continue;
                    }
                    for axis in 0..3 {
                        let mut c = [i, j, k];
                        self.bits[face_index(grid, axis, c)] = ALL;
                        c[axis] += 1;
                        self.bits[face_index(grid, axis, c)] = ALL;
                    }
                }
            }
        }
    }

    /// Blocks the samples a 4x finer voxelisation of one obstacle (`fine`,
    /// on `fine_grid(grid)`) marks solid next to each face.
    pub fn block_fine(&mut self, grid: &Grid, fine: &[u8]) {
        let d = grid.dims.map(|n| n as usize);
        let fd = d.map(|n| n * SUB);
        let at = |c: [usize; 3]| fine[c[0] + fd[0] * (c[1] + fd[1] * c[2])] != 0;
        for axis in 0..3 {
            let (t1, t2) = ((axis + 1) % 3, (axis + 2) % 3);
            let g = face_grid(d, axis);
            for k in 0..g[2] {
                for j in 0..g[1] {
                    for i in 0..g[0] {
                        let c = [i, j, k];
                        // A boundary face has one side in the grid: a wall
                        // closed it whole; an open face of the domain is
                        // blocked where the obstacle is on its inner side.
                        let (lower, upper) = (c[axis] > 0, c[axis] < d[axis]);
                        let f = face_index(grid, axis, c);
                        let mut bits = self.bits[f];
                        if bits == ALL {
                            continue;
                        }
                        for t in 0..SUB {
                            for s in 0..SUB {
                                let mut q = [0; 3];
                                q[t1] = c[t1] * SUB + s;
                                q[t2] = c[t2] * SUB + t;
                                q[axis] = c[axis] * SUB;
                                let after = upper && at(q);
                                let before = lower && {
                                    q[axis] -= 1;
                                    at(q)
                                };
                                if after || before {
                                    bits |= 1 << (s + SUB * t);
                                }
                            }
                        }
                        self.bits[f] = bits;
                    }
                }
            }
        }
    }

    /// Whether any face inside the domain is closed (an obstacle is there):
    /// without one, the solid condition of faces_constrain.wgsl has nothing
    /// to do.
    pub fn any_closed_inside(&self, grid: &Grid) -> bool {
        let d = grid.dims.map(|n| n as usize);
        for axis in 0..3 {
            let g = face_grid(d, axis);
            for k in 0..g[2] {
                for j in 0..g[1] {
                    for i in 0..g[0] {
                        let c = [i, j, k];
                        if c[axis] == 0 || c[axis] == d[axis] {
                            continue;
                        }
                        if self.bits[face_index(grid, axis, c)] == ALL {
                            return true;
                        }
                    }
                }
            }
        }
        false
    }

    /// Open share of every face, in [0, 1] (the pressure stencil's weights).
    pub fn open(&self) -> Vec<f32> {
        let n = (SUB * SUB) as f32;
        self.bits
            .iter()
            .map(|b| 1.0 - b.count_ones() as f32 / n)
            .collect()
    }

    /// Cells every face of which is closed: solid for the pressure, the
    /// density splat's mirror and the particles' wall marching. A cell the
    /// surface cuts keeps an open face and can hold liquid.
    pub fn closed_cells(&self, grid: &Grid) -> Vec<u8> {
        let d = grid.dims.map(|n| n as usize);
        let mut out = vec![0u8; grid.cell_count()];
        for k in 0..d[2] {
            for j in 0..d[1] {
                for i in 0..d[0] {
                    let closed = (0..3).all(|axis| {
                        let mut c = [i, j, k];
                        let lo = self.bits[face_index(grid, axis, c)] == ALL;
                        c[axis] += 1;
                        lo && self.bits[face_index(grid, axis, c)] == ALL
                    });
                    out[i + d[0] * (j + d[1] * k)] = u8::from(closed);
                }
            }
        }
        out
    }
}

/// The grid `SUB` times finer than `grid`, same origin and extent.
pub fn fine_grid(grid: &Grid) -> Grid {
    Grid {
        origin: grid.origin,
        cell_size: grid.cell_size / SUB as f64,
        dims: grid.dims.map(|n| n * SUB as u32),
    }
}

/// Open shares of the faces of the next coarser multigrid level (dims
/// `coarse`): the mean of the 2 x 2 finer faces each covers, those beyond
/// the finer grid closed, like the cells beyond it.
pub fn coarsen_open(fine: [usize; 3], open: &[f32], coarse: [usize; 3]) -> Vec<f32> {
    let total = face_offsets(coarse)[2] + face_grid(coarse, 2).iter().product::<usize>();
    let mut out = vec![0f32; total];
    for axis in 0..3 {
        let (t1, t2) = ((axis + 1) % 3, (axis + 2) % 3);
        let cg = face_grid(coarse, axis);
        let fg = face_grid(fine, axis);
        for k in 0..cg[2] {
            for j in 0..cg[1] {
                for i in 0..cg[0] {
                    let c = [i, j, k];
                    let mut sum = 0.0;
                    if c[axis] != 0 && c[axis] != coarse[axis] {
                        for (s, t) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                            let mut q = [0; 3];
                            q[axis] = 2 * c[axis];
                            q[t1] = 2 * c[t1] + s;
                            q[t2] = 2 * c[t2] + t;
                            if q[axis] >= fg[axis] || q[t1] >= fine[t1] || q[t2] >= fine[t2] {
                                continue;
                            }
                            sum += open[face_index_in(fine, axis, q)];
                        }
                    }
                    out[face_index_in(coarse, axis, c)] = sum / 4.0;
                }
            }
        }
    }
    out
}

/// Distance (metres) particles keep from solids, in cells (the GPU's
/// `collision_margin`).
pub const MARGIN_CELLS: f64 = 0.05;

/// Smallest fill share a cut cell's density is scaled up from: a sliver
/// reads at most 10x its particles.
const MIN_FILL: f64 = 0.1;

/// How much finer than the particles' lattice `density_scale` samples the
/// open space.
const FINE: usize = 2;

/// Factor that brings the density splat of a cut cell back to 1 where the
/// liquid fills all the space particles may take (the distance field at
/// least the collision margin): the splat of such a filling (the regular
/// `ppc` lattice, mirrored at closed cells as the GPU does) divided into 1.
/// Elsewhere 1, so walls, boxes and open water read as before. Without it a
/// cut cell under water would read light, be taken for the free surface,
/// and the density projection would pull particles into the solid.
pub fn density_scale(field: &super::SolidField, closed: &[u8], ppc: u32) -> Vec<f32> {
    let mut out = vec![1.0; field.grid.cell_count()];
    let d = field.grid.dims.map(|n| n as usize);
    density_scale_in(field, closed, ppc, [0; 3], d, &mut out);
    out
}

/// [`density_scale`] of the cells [lo, hi) only, into `out` (the rest left
/// as it is): a moving obstacle's band (`motion`). A cell's factor reads the
/// lattice points of the cells within one of it, which are taken in the
/// whole grid's order, so the values are the whole grid's to the bit.
pub fn density_scale_in(
    field: &super::SolidField,
    closed: &[u8],
    ppc: u32,
    lo: [usize; 3],
    hi: [usize; 3],
    out: &mut [f32],
) {
    let (grid, sdf) = (&field.grid, &field.sdf[..]);
    // The filling is sampled FINE times finer than the particles' lattice
    // (each point a FINE^-3 share of a particle): a sliver of open space
    // thinner than the lattice's quarter-cell offset would hold no lattice
    // point, yet particles sit there (down to the collision margin), and
    // the cell would read heavy at rest.
    let per_axis = (ppc as f64).cbrt().round().max(1.0) as usize * FINE;
    let h = grid.cell_size;
    let s = h / per_axis as f64;
    let margin = MARGIN_CELLS * h;
    let d = grid.dims.map(|n| n as usize);
    // Only cells near a surface can be cut; the lattice covers their
    // neighbourhood (the splat reaches one cell).
    let near = |i: usize| (sdf[i] as f64).abs() < 2.0 * h;
    let mut any = false;
    for k in lo[2]..hi[2] {
        for j in lo[1]..hi[1] {
            for i in lo[0]..hi[0] {
                let idx = i + d[0] * (j + d[1] * k);
                any |= near(idx) && closed[idx] == 0;
            }
        }
    }
    if !any {
        for k in lo[2]..hi[2] {
            for j in lo[1]..hi[1] {
                for i in lo[0]..hi[0] {
                    out[i + d[0] * (j + d[1] * k)] = 1.0;
                }
            }
        }
        return;
    }
    let (plo, phi) = (
        lo.map(|v| v.saturating_sub(1)),
        [0, 1, 2].map(|a| (hi[a] + 1).min(d[a])),
    );
    let mut pts = Vec::new();
    for k in plo[2]..phi[2] {
        for j in plo[1]..phi[1] {
            for i in plo[0]..phi[0] {
                let idx = i + d[0] * (j + d[1] * k);
                if closed[idx] != 0 || sdf[idx] as f64 > 3.0 * h {
                    continue;
                }
                for sk in 0..per_axis {
                    for sj in 0..per_axis {
                        for si in 0..per_axis {
                            let sub = [si, sj, sk];
                            let c = [i, j, k];
                            let p: [f64; 3] = [0, 1, 2].map(|a| {
                                grid.origin[a] + c[a] as f64 * h + (sub[a] as f64 + 0.5) * s
                            });
                            if field.sdf_at(p) >= margin {
                                pts.push([p[0] as f32, p[1] as f32, p[2] as f32]);
                            }
                        }
                    }
                }
            }
        }
    }
    let rho = crate::metrics::density(&pts, grid, Some(closed));
    let inv = 1.0 / (ppc.max(1) as f64 * (FINE * FINE * FINE) as f64);
    for k in lo[2]..hi[2] {
        for j in lo[1]..hi[1] {
            for i in lo[0]..hi[0] {
                let idx = i + d[0] * (j + d[1] * k);
                let fill = rho[idx] * inv;
                out[idx] = if closed[idx] == 0 && near(idx) && fill > 0.0 && fill < 0.999 {
                    (1.0 / fill.max(MIN_FILL)) as f32
                } else {
                    1.0
                };
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(n: u32) -> Grid {
        Grid {
            origin: [0.0; 3],
            cell_size: 1.0,
            dims: [n; 3],
        }
    }

    #[test]
    fn an_open_boundary_is_open_where_no_obstacle_blocks_it() {
        let g = grid(3);
        let mut s = FaceSamples::walls(&g);
        s.open_boundary(&g, 0, 1);
        // A solid cell in the boundary layer closes its boundary face.
        let mut solid = vec![0u8; 27];
        solid[2] = 1; // cell (2, 0, 0)
        s.block_cells(&g, &solid);
        // An obstacle's fine voxels on the inner side of the open face.
        let mut fine = vec![0u8; 12 * 12 * 12];
        let fi = |c: [usize; 3]| c[0] + 12 * (c[1] + 12 * c[2]);
        for t in 0..4 {
            for u in 0..2 {
                fine[fi([11, 4 + u, 8 + t])] = 1; // half of face (3, 1, 2)
            }
        }
        s.block_fine(&g, &fine);
        let open = s.open();
        assert_eq!(open[face_index(&g, 0, [3, 1, 1])], 1.0);
        assert_eq!(open[face_index(&g, 0, [3, 0, 0])], 0.0);
        assert_eq!(open[face_index(&g, 0, [3, 1, 2])], 0.5);
        // The other walls stay closed.
        assert_eq!(open[face_index(&g, 0, [0, 1, 1])], 0.0);
        assert_eq!(open[face_index(&g, 2, [1, 1, 3])], 0.0);
    }

    #[test]
    fn walls_close_only_the_boundary() {
        let g = grid(3);
        let s = FaceSamples::walls(&g);
        let open = s.open();
        assert_eq!(open[face_index(&g, 0, [0, 1, 1])], 0.0);
        assert_eq!(open[face_index(&g, 0, [3, 1, 1])], 0.0);
        assert_eq!(open[face_index(&g, 0, [1, 1, 1])], 1.0);
        assert!(s.closed_cells(&g).iter().all(|&c| c == 0));
        assert!(!s.any_closed_inside(&g));
        let mut t = s.clone();
        t.block_cells(&g, &{
            let mut m = vec![0u8; g.cell_count()];
            m[g.index(1, 1, 1)] = 1;
            m
        });
        assert!(t.any_closed_inside(&g));
    }

    #[test]
    fn a_half_plane_opens_the_faces_it_cuts_by_their_share() {
        // Solid below z = 1.25 (fine cells of size 1/4 with centres below it).
        let g = grid(3);
        let fg = fine_grid(&g);
        let d = fg.dims.map(|n| n as usize);
        let mut fine = vec![0u8; fg.cell_count()];
        for k in 0..d[2] {
            for j in 0..d[1] {
                for i in 0..d[0] {
                    let z = (k as f64 + 0.5) * fg.cell_size;
                    fine[i + d[0] * (j + d[1] * k)] = u8::from(z < 1.25);
                }
            }
        }
        let mut s = FaceSamples::walls(&g);
        s.block_fine(&g, &fine);
        let open = s.open();
        // A vertical face of the cut layer: a quarter of it is solid.
        assert_eq!(open[face_index(&g, 0, [1, 1, 1])], 0.75);
        // The face between the cut cell and the one below lies in the solid.
        assert_eq!(open[face_index(&g, 2, [1, 1, 1])], 0.0);
        assert_eq!(open[face_index(&g, 2, [1, 1, 2])], 1.0);
        let closed = s.closed_cells(&g);
        assert_eq!(closed[g.index(1, 1, 0)], 1);
        assert_eq!(closed[g.index(1, 1, 1)], 0);
    }

    #[test]
    fn coarse_faces_average_their_children() {
        let fine = [4, 4, 4];
        let n: usize = (0..3)
            .map(|a| face_grid(fine, a).iter().product::<usize>())
            .sum();
        let open = vec![1.0f32; n];
        let c = coarsen_open(fine, &open, [2, 2, 2]);
        let g = Grid {
            origin: [0.0; 3],
            cell_size: 2.0,
            dims: [2; 3],
        };
        assert_eq!(c[face_index(&g, 1, [1, 1, 1])], 1.0);
        assert_eq!(c[face_index(&g, 1, [1, 0, 1])], 0.0);
        // An odd fine side: the coarse face half beyond it is half open.
        let fine = [3, 3, 3];
        let n: usize = (0..3)
            .map(|a| face_grid(fine, a).iter().product::<usize>())
            .sum();
        let c = coarsen_open(fine, &vec![1.0; n], [2, 2, 2]);
        assert_eq!(c[face_index(&g, 0, [1, 1, 0])], 0.5);
    }
}
