//! cells_classify.wgsl and cells_ghost.wgsl in native code, written in the
//! same operations and order.

use crate::sim::passes::lattice::{
    is_air, Cells, Lattice, AIR, FLUID, FLUID_MIN_DENSITY, MIN_LEN, SOLID, SPRAY,
};
use rayon::prelude::*;

/// The fixed fields a classify reads.
pub struct ClassifyIn<'a> {
    pub solid: &'a [u32],
    pub count: &'a [u32],
    pub rest_target: &'a [f32],
    pub density_scale: &'a [f32],
    pub face_open: &'a [f32],
}

/// cells_classify.wgsl: cut cells' density scaled, the cell types written;
/// returns (1 + highest fluid layer, nz - lowest), 0 when no cell is fluid.
pub fn cells_classify(
    lat: &Lattice,
    i: &ClassifyIn<'_>,
    density: &mut [i32],
    cell_type: &mut [u32],
) -> (u32, u32) {
    let p = &lat.p;
    let wet_neighbour = |c| {
        (0..6u32).any(|k| match lat.neighbour_cell(c, k) {
            Some(j) => i.face_open[lat.neighbour_face(c, k)] != 0.0 && i.count[j] > 0,
            None => false,
        })
    };
    // cells_classify.wgsl `covered`: liquid above, or a ceiling above
    // (the top face closed) with liquid below.
    let covered = |c| {
        lat.neighbour_cell(c, 5).is_some_and(|j| i.count[j] > 0)
            || (i.face_open[lat.neighbour_face(c, 5)] == 0.0
                && i.face_open[lat.neighbour_face(c, 4)] != 0.0
                && lat.neighbour_cell(c, 4).is_some_and(|j| i.count[j] > 0))
    };
    let plane = (p.dims[0] * p.dims[1]) as usize;
    density
        .par_iter_mut()
        .zip(cell_type.par_iter_mut())
        .enumerate()
        .with_min_len(MIN_LEN)
        .map(|(c, (rho, ty))| {
            let scale = i.density_scale[c];
            if scale != 1.0 {
                *rho = crate::sim::passes::lattice::round(*rho as f32 * scale) as i32;
            }
            let count = i.count[c];
            let t = if i.solid[c] != 0 {
                SOLID
            } else if p.relax_to_target != 0.0 {
                if count > 0 || i.rest_target[c] > 1.0e-3 {
                    FLUID
                } else {
                    AIR
                }
            } else if scale > 1.0
                && (count > 0 || (wet_neighbour(lat.cell_decode(c)) && covered(lat.cell_decode(c))))
            {
                FLUID
            } else if count > 0 {
                if lat.density_ratio(*rho) >= FLUID_MIN_DENSITY {
                    FLUID
                } else {
                    SPRAY
                }
            } else {
                AIR
            };
            *ty = t;
            if t == FLUID {
                let k = (c / plane) as u32;
                (k + 1, p.dims[2] - k)
            } else {
                (0, 0)
            }
        })
        .reduce(|| (0, 0), |a, b| (a.0.max(b.0), a.1.max(b.1)))
}

/// cells_ghost.wgsl: the ghost-fluid extra diagonal of each fluid cell.
pub fn cells_ghost(lat: &Lattice, cells: Cells<'_>, face_open: &[f32], ghost: &mut [f32]) {
    ghost
        .par_iter_mut()
        .enumerate()
        .with_min_len(MIN_LEN)
        .for_each(|(i, g)| {
            if cells.cell_type[i] != FLUID {
                *g = 0.0;
                return;
            }
            let c = lat.cell_decode(i);
            let mut extra = 0.0f32;
            for k in 0..6u32 {
                let Some(j) = lat.neighbour_cell(c, k) else {
                    if lat.beyond_open(Lattice::neighbour(c, k)) {
                        extra += face_open[lat.neighbour_face(c, k)];
                    }
                    continue;
                };
                let w = face_open[lat.neighbour_face(c, k)];
                if !is_air(cells.cell_type[j]) || w == 0.0 {
                    continue;
                }
                let theta = cells.surface_theta_at(c, lat.cell_decode(j), (k / 2) as usize);
                extra += w * (1.0 / theta - 1.0);
            }
            *g = extra;
        });
}
