//! Triangles binned by grid column: for an axis `w`, the column (u, v) of
//! cell centres lists every triangle whose projection onto the (u, v) plane
//! may contain the column's line. A ray cast along a column then tests a few
//! triangles instead of the whole mesh, which is what makes a million
//! triangles voxelise in seconds; this flat layout (one sort, no tree) is
//! all that axis-aligned rays need.

use super::stl::Triangle;
use crate::grid::Grid;
use rayon::prelude::*;

/// The two axes across a ray along `w`, in cyclic order so (u, v, w) is
/// right-handed.
pub fn cross_axes(w: usize) -> (usize, usize) {
    ((w + 1) % 3, (w + 2) % 3)
}

pub struct ColumnBins {
    pub axis: usize,
    /// Columns along u and v.
    pub nu: usize,
    pub nv: usize,
    /// CSR: triangles of column c are `tris[start[c]..start[c + 1]]`.
    start: Vec<usize>,
    tris: Vec<u32>,
}

impl ColumnBins {
    pub fn build(grid: &Grid, triangles: &[Triangle], axis: usize) -> ColumnBins {
        let (u, v) = cross_axes(axis);
        let nu = grid.dims[u] as usize;
        let nv = grid.dims[v] as usize;
        let mut pairs: Vec<(u32, u32)> = triangles
            .par_iter()
            .enumerate()
            .flat_map_iter(|(t, tri)| {
                let ru = centre_range(grid, tri, u);
                let rv = centre_range(grid, tri, v);
                rv.flat_map(move |jv| ru.clone().map(move |ju| ((ju + nu * jv) as u32, t as u32)))
            })
            .collect();
        pairs.par_sort_unstable();
        let mut start = vec![0usize; nu * nv + 1];
        for &(c, _) in &pairs {
            start[c as usize + 1] += 1;
        }
        for c in 0..nu * nv {
            start[c + 1] += start[c];
        }
        let tris = pairs.into_iter().map(|(_, t)| t).collect();
        ColumnBins {
            axis,
            nu,
            nv,
            start,
            tris,
        }
    }

    pub fn column(&self, ju: usize, jv: usize) -> &[u32] {
        let c = ju + self.nu * jv;
        &self.tris[self.start[c]..self.start[c + 1]]
    }

    /// Triangle references stored, over all columns.
    pub fn len(&self) -> usize {
        self.tris.len()
    }

    pub fn is_empty(&self) -> bool {
        self.tris.is_empty()
    }
}

/// Cell indices along axis `a` whose centres lie within the triangle's
/// extent (inclusive, so a centre on the boundary is tested, not lost).
fn centre_range(grid: &Grid, tri: &Triangle, a: usize) -> std::ops::Range<usize> {
    let lo = tri[0][a].min(tri[1][a]).min(tri[2][a]);
    let hi = tri[0][a].max(tri[1][a]).max(tri[2][a]);
    let h = grid.cell_size;
    let first = ((lo - grid.origin[a]) / h - 0.5).ceil().max(0.0);
    let last = ((hi - grid.origin[a]) / h - 0.5)
        .floor()
        .min(grid.dims[a] as f64 - 1.0);
    if last < first {
        0..0
    } else {
        first as usize..last as usize + 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_triangle_lands_in_the_columns_its_bounds_cover() {
        let g = Grid {
            origin: [0.0; 3],
            cell_size: 1.0,
            dims: [4, 4, 4],
        };
        // Spans centres 0.5 and 1.5 along x, 2.5 along y.
        let t: Triangle = [[0.2, 2.1, 0.0], [1.7, 2.9, 0.0], [0.9, 2.4, 3.0]];
        let b = ColumnBins::build(&g, &[t], 2);
        let hit: Vec<(usize, usize)> = (0..4)
            .flat_map(|j| (0..4).map(move |i| (i, j)))
            .filter(|&(i, j)| !b.column(i, j).is_empty())
            .collect();
        // Axis z: u = x, v = y.
        assert_eq!(hit, vec![(0, 2), (1, 2)]);
        assert_eq!(b.len(), 2);
    }
}
