//! The per-cell passes in native code, each named and written like its
//! shader: cells_classify, cells_ghost, density_rhs, pressure_rhs.

use super::lattice::{is_air, Cells, Lattice, AIR, FLUID, FLUID_MIN_DENSITY, SOLID, SPRAY};
use rayon::prelude::*;

/// Cells per rayon task: small passes stay on few threads.
pub const MIN_LEN: usize = 4096;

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
    let wet_above = |c| lat.neighbour_cell(c, 5).is_some_and(|j| i.count[j] > 0);
    let plane = (p.dims[0] * p.dims[1]) as usize;
    density
        .par_iter_mut()
        .zip(cell_type.par_iter_mut())
        .enumerate()
        .with_min_len(MIN_LEN)
        .map(|(c, (rho, ty))| {
            let scale = i.density_scale[c];
            if scale != 1.0 {
                *rho = super::lattice::round(*rho as f32 * scale) as i32;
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
                && (count > 0
                    || (wet_neighbour(lat.cell_decode(c)) && wet_above(lat.cell_decode(c))))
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

/// density_rhs.wgsl: -h^2 s e, the density error e clamped (and at the
/// surface only compression). (The shader also reduces max|b|, which no
/// caller reads since the density projection's iterations stopped
/// depending on it.)
pub fn density_rhs(
    lat: &Lattice,
    cell_type: &[u32],
    density: &[i32],
    rest_target: &[f32],
    rhs: &mut [f32],
) {
    let p = &lat.p;
    rhs.par_iter_mut()
        .enumerate()
        .with_min_len(MIN_LEN)
        .for_each(|(i, r)| {
            if cell_type[i] != FLUID {
                *r = 0.0;
                return;
            }
            let c = lat.cell_decode(i);
            let surface = (0..6u32).any(|k| {
                lat.neighbour_cell(c, k)
                    .is_some_and(|j| is_air(cell_type[j]))
            });
            let ratio = lat.density_ratio(density[i]);
            let mut e = super::lattice::clampf(ratio - 1.0, -0.5, 0.5);
            if p.relax_to_target != 0.0 {
                e = super::lattice::clampf(ratio - rest_target[i], -0.5, 0.5);
            } else if surface {
                e = e.max(0.0);
            }
            *r = -p.h * p.h * p.density_correction * e;
        });
}

/// pressure_rhs.wgsl: -h div(u) / dt over the open face shares; returns max|b|.
pub fn pressure_rhs(
    lat: &Lattice,
    faces: &[f32],
    cell_type: &[u32],
    face_open: &[f32],
    rhs: &mut [f32],
) -> f32 {
    let p = &lat.p;
    rhs.par_iter_mut()
        .enumerate()
        .with_min_len(MIN_LEN)
        .map(|(i, r)| {
            if cell_type[i] != FLUID {
                *r = 0.0;
                return 0.0;
            }
            let c = lat.cell_decode(i);
            let mut div = 0.0f32;
            for a in 0..3 {
                let hi = lat.face_index(a, super::lattice::add(c, super::lattice::unit(a)));
                let lo = lat.face_index(a, c);
                div = div + face_open[hi] * faces[hi] - face_open[lo] * faces[lo];
            }
            let b = -p.h * div / p.dt;
            *r = b;
            b.abs()
        })
        .reduce(|| 0.0, f32::max)
}
