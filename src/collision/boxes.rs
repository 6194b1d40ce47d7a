//! Axis-aligned box obstacles. A box is snapped to the cells whose centres it
//! contains, and its distance field is that of the snapped box, so the solid
//! cells and the surface particles collide with are the same thing.

use crate::grid::Grid;
use crate::scene::Aabb;

/// Solid flags and signed distances (cell centres) of one box.
pub fn voxelize_box(grid: &Grid, b: &Aabb) -> (Vec<u8>, Vec<f32>) {
    let h = grid.cell_size;
    // Cells whose centre lies inside the box: c_i = origin + (i + 0.5) h.
    let lo: [i64; 3] = [0, 1, 2].map(|a| ((b.min[a] - grid.origin[a]) / h - 0.5).ceil() as i64);
    let hi: [i64; 3] = [0, 1, 2].map(|a| ((b.max[a] - grid.origin[a]) / h - 0.5).floor() as i64);
    let n = grid.cell_count();
    let mut solid = vec![0u8; n];
    let mut sdf = vec![super::FAR; n];
    if (0..3).any(|a| hi[a] < lo[a]) {
        return (solid, sdf);
    }
    // The snapped box spans whole cells [lo, hi + 1).
    let smin = [0, 1, 2].map(|a| grid.origin[a] + lo[a] as f64 * h);
    let smax = [0, 1, 2].map(|a| grid.origin[a] + (hi[a] + 1) as f64 * h);
    for k in 0..grid.dims[2] {
        for j in 0..grid.dims[1] {
            for i in 0..grid.dims[0] {
                let c = grid.center(i, j, k);
                let idx = grid.index(i, j, k);
                let d = box_sdf(c, smin, smax);
                sdf[idx] = d as f32;
                let ijk = [i as i64, j as i64, k as i64];
                if (0..3).all(|a| ijk[a] >= lo[a] && ijk[a] <= hi[a]) {
                    solid[idx] = 1;
                }
            }
        }
    }
    (solid, sdf)
}

/// Exact signed distance to an axis-aligned box.
pub fn box_sdf(p: [f64; 3], min: [f64; 3], max: [f64; 3]) -> f64 {
    let mut outside = 0.0;
    let mut inside = f64::NEG_INFINITY;
    for a in 0..3 {
        let c = 0.5 * (min[a] + max[a]);
        let e = 0.5 * (max[a] - min[a]);
        let q = (p[a] - c).abs() - e;
        outside += q.max(0.0).powi(2);
        inside = inside.max(q);
    }
    outside.sqrt() + inside.min(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_cells_and_distance_agree() {
        let g = Grid {
            origin: [0.0; 3],
            cell_size: 0.1,
            dims: [10, 10, 10],
        };
        let b = Aabb {
            min: [0.2, 0.2, 0.0],
            max: [0.5, 0.4, 0.3],
        };
        let (solid, sdf) = voxelize_box(&g, &b);
        assert_eq!(solid.iter().filter(|&&s| s == 1).count(), 3 * 2 * 3);
        for (s, d) in solid.iter().zip(&sdf) {
            assert_eq!(*s == 1, *d < 0.0);
        }
    }
}
