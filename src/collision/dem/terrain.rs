//! A DEM as the grid sees it, straight from the heightfield.
//!
//! **Ground.** `g(x, y)` is the bilinear interpolation of the DEM samples
//! (times `z_scale`), clamped to the outer samples in the half cell around
//! the raster's edge; it is defined on the raster's extent (intersected
//! with `clip`) and undefined elsewhere. Everything is in grid-local f64
//! coordinates: the DEM's georeference has the scene's world offset
//! subtracted before any value is used.
//!
//! **Solid.** Cell (i, j, k) is solid when its centre lies below the
//! ground: `z_c < g(x_c, y_c)`. Columns where `g` is undefined hold no solid.
//!
//! **Distance.** With `v = z_c - g(x_c, y_c)` (the vertical distance):
//! - where `|v| <= 2 h` (the band particles are pushed out in) it is the
//!   exact Euclidean distance to the ground sampled on a lattice of spacing
//!   `h / 2`, each lattice square split into two planar triangles on the fly
//!   in a window of radius `|v| + h / 2` around the cell (the nearest ground
//!   point is never farther sideways than the point straight below), so
//!   curved ground (a valley floor, a dam crest) is measured, not guessed;
//! - farther out it is `|v| cos(theta)`, `cos(theta) = 1 / sqrt(1 + |grad g|^2)`,
//!   the distance to the tangent plane under the cell: exact on planar
//!   ground, cheap, and only used where the field merely has to point the
//!   right way.
//!
//! The sign is the solid mask's: negative exactly on solid cells.

use super::Dem;
use crate::collision::sdf::{point_triangle_distance2, EXACT_BAND_CELLS};
use crate::collision::voxelize::Voxels;
use crate::collision::FAR;
use crate::error::DemError;
use crate::grid::Grid;
use crate::scene::Clip;
use rayon::prelude::*;
use std::path::Path;

/// Where a DEM goes: the scene's world offset (subtracted), the elevation
/// factor and the plan window (grid-local, as `Scene::to_local` leaves it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    pub world_offset: [f64; 3],
    pub z_scale: f64,
    pub clip: Option<Clip>,
}

/// The ground surface in grid-local coordinates.
pub struct Ground<'a> {
    dem: &'a Dem,
    x0: f64,
    y0: f64,
    /// Covered plan window: raster extent intersected with the clip.
    lo: [f64; 2],
    hi: [f64; 2],
    z_scale: f64,
    z_off: f64,
}

impl<'a> Ground<'a> {
    /// Fails (naming `path` and the clip) when the clip window misses the
    /// raster.
    pub fn new(dem: &'a Dem, p: &Placement, path: &Path) -> Result<Ground<'a>, DemError> {
        let o = p.world_offset;
        let e = dem.extent();
        let mut lo = [e[0] - o[0], e[1] - o[1]];
        let mut hi = [e[2] - o[0], e[3] - o[1]];
        if let Some(c) = &p.clip {
            for a in 0..2 {
                lo[a] = lo[a].max(c.min[a]);
                hi[a] = hi[a].min(c.max[a]);
            }
            if hi[0] <= lo[0] || hi[1] <= lo[1] {
                let w = |v: [f64; 2]| [v[0] + o[0], v[1] + o[1]];
                return Err(DemError::invalid(
                    path,
                    "clip",
                    format!(
                        "the window {:?}..{:?} lies outside the DEM's extent [{}, {}]..[{}, {}] (world coordinates)",
                        w(c.min), w(c.max), e[0], e[1], e[2], e[3]
                    ),
                ));
            }
        }
        Ok(Ground {
            dem,
            x0: dem.x0 - o[0],
            y0: dem.y0 - o[1],
            lo,
            hi,
            z_scale: p.z_scale,
            z_off: o[2],
        })
    }

    /// `g(x, y)`, or None outside the covered window.
    pub fn height(&self, x: f64, y: f64) -> Option<f64> {
        if !(x >= self.lo[0] && x <= self.hi[0] && y >= self.lo[1] && y <= self.hi[1]) {
            return None;
        }
        let d = self.dem;
        let axis = |t: f64, n: usize| -> (usize, f64) {
            if n < 2 {
                return (0, 0.0);
            }
            let u = t.clamp(0.0, (n - 1) as f64);
            let i = (u.floor() as usize).min(n - 2);
            (i, u - i as f64)
        };
        let (i, fx) = axis((x - self.x0) / d.dx, d.ncols);
        let (j, fy) = axis((y - self.y0) / d.dy, d.nrows);
        let at = |a: usize, b: usize| d.z[a.min(d.ncols - 1) + d.ncols * b.min(d.nrows - 1)];
        let z = (1.0 - fy) * ((1.0 - fx) * at(i, j) + fx * at(i + 1, j))
            + fy * ((1.0 - fx) * at(i, j + 1) + fx * at(i + 1, j + 1));
        Some(z * self.z_scale - self.z_off)
    }
}

/// Ground heights on the lattice of spacing h/2 that the distance uses:
/// node (m, n) at (origin + (m - M) s, origin + (n - M) s); column (i, j)'s
/// centre is node (2i + 1 + M, 2j + 1 + M). NaN where the ground is undefined.
struct Lattice {
    s: f64,
    margin: usize,
    nx: usize,
    ny: usize,
    ox: f64,
    oy: f64,
    z: Vec<f64>,
}

impl Lattice {
    fn new(grid: &Grid, ground: &Ground) -> Lattice {
        let s = 0.5 * grid.cell_size;
        let margin = (EXACT_BAND_CELLS * 2.0).ceil() as usize + 2;
        let nx = 2 * grid.dims[0] as usize + 1 + 2 * margin;
        let ny = 2 * grid.dims[1] as usize + 1 + 2 * margin;
        let ox = grid.origin[0] - margin as f64 * s;
        let oy = grid.origin[1] - margin as f64 * s;
        let z = (0..nx * ny)
            .into_par_iter()
            .map(|c| {
                let (m, n) = (c % nx, c / nx);
                ground
                    .height(ox + m as f64 * s, oy + n as f64 * s)
                    .unwrap_or(f64::NAN)
            })
            .collect();
        Lattice {
            s,
            margin,
            nx,
            ny,
            ox,
            oy,
            z,
        }
    }

    fn at(&self, m: usize, n: usize) -> f64 {
        self.z[m + self.nx * n]
    }

    fn node(&self, m: usize, n: usize) -> [f64; 3] {
        [
            self.ox + m as f64 * self.s,
            self.oy + n as f64 * self.s,
            self.at(m, n),
        ]
    }

    /// Node of the centre of column (i, j).
    fn centre(&self, i: usize, j: usize) -> (usize, usize) {
        (2 * i + 1 + self.margin, 2 * j + 1 + self.margin)
    }

    /// 1 / sqrt(1 + |grad g|^2) at node (m, n), by central differences
    /// (one-sided at the edge of the covered ground).
    fn cos_slope(&self, m: usize, n: usize) -> f64 {
        let c = self.at(m, n);
        let slope = |a: f64, b: f64, span: f64| {
            if a.is_finite() && b.is_finite() {
                (b - a) / span
            } else {
                0.0
            }
        };
        let side = |lo: Option<f64>, hi: Option<f64>| match (
            lo.filter(|v| v.is_finite()),
            hi.filter(|v| v.is_finite()),
        ) {
            (Some(a), Some(b)) => slope(a, b, 2.0 * self.s),
            (Some(a), None) => slope(a, c, self.s),
            (None, Some(b)) => slope(c, b, self.s),
            (None, None) => 0.0,
        };
        let gx = side(
            m.checked_sub(1).map(|a| self.at(a, n)),
            (m + 1 < self.nx).then(|| self.at(m + 1, n)),
        );
        let gy = side(
            n.checked_sub(1).map(|b| self.at(m, b)),
            (n + 1 < self.ny).then(|| self.at(m, n + 1)),
        );
        1.0 / (1.0 + gx * gx + gy * gy).sqrt()
    }

    /// Distance from `p` to the triangulated lattice within horizontal
    /// radius `r` of it (infinite if no covered square lies there).
    fn distance(&self, p: [f64; 3], r: f64) -> f64 {
        let range = |c: f64, o: f64, n: usize| {
            let a = ((c - r - o) / self.s).floor().max(0.0) as usize;
            let b = (((c + r - o) / self.s).ceil() as usize).min(n - 1);
            (a, b)
        };
        let (m0, m1) = range(p[0], self.ox, self.nx);
        let (n0, n1) = range(p[1], self.oy, self.ny);
        let mut best = f64::INFINITY;
        for n in n0..n1 {
            for m in m0..m1 {
                let q = [
                    self.node(m, n),
                    self.node(m + 1, n),
                    self.node(m + 1, n + 1),
                    self.node(m, n + 1),
                ];
                if q.iter().any(|v| !v[2].is_finite()) {
                    continue;
                }
                for t in [[q[0], q[1], q[2]], [q[0], q[2], q[3]]] {
                    best = best.min(point_triangle_distance2(p, &t));
                }
            }
        }
        best.sqrt()
    }
}

/// The DEM's solid on the cut cells' finer grid (`cut::fine_grid`): the
/// same rule, `z < g(x, y)` at each fine cell's centre. None for grids over
/// `voxelize::FINE_MAX_CELLS` (the faces are then closed whole).
pub fn fine_solid(grid: &Grid, ground: &Ground) -> Option<Vec<u8>> {
    if grid.cell_count() > crate::collision::voxelize::FINE_MAX_CELLS {
        return None;
    }
    let fine = crate::collision::cut::fine_grid(grid);
    let [nx, ny, nz] = fine.dims.map(|n| n as usize);
    let h = fine.cell_size;
    let g: Vec<f64> = (0..nx * ny)
        .into_par_iter()
        .map(|c| {
            let (i, j) = (c % nx, c / nx);
            ground
                .height(
                    fine.origin[0] + (i as f64 + 0.5) * h,
                    fine.origin[1] + (j as f64 + 0.5) * h,
                )
                .unwrap_or(f64::NEG_INFINITY)
        })
        .collect();
    let mut solid = vec![0u8; nx * ny * nz];
    solid
        .par_chunks_mut(nx * ny)
        .enumerate()
        .for_each(|(k, plane)| {
            let z = fine.origin[2] + (k as f64 + 0.5) * h;
            for (s, &gz) in plane.iter_mut().zip(&g) {
                *s = u8::from(z < gz);
            }
        });
    Some(solid)
}

/// Solid cells and signed distances of one DEM on `grid`, and how many
/// columns it covers.
pub fn voxelize(grid: &Grid, ground: &Ground) -> (Voxels, usize) {
    let lat = Lattice::new(grid, ground);
    let [nx, ny, nz] = grid.dims.map(|n| n as usize);
    let h = grid.cell_size;
    let band = EXACT_BAND_CELLS * h;
    let tiny = 1e-6 * h;
    let plane = nx * ny;
    let mut solid = vec![0u8; plane * nz];
    let mut sdf = vec![FAR; plane * nz];
    solid
        .par_chunks_mut(plane)
        .zip(sdf.par_chunks_mut(plane))
        .enumerate()
        .for_each(|(k, (solid, sdf))| {
            let zc = grid.origin[2] + (k as f64 + 0.5) * h;
            for j in 0..ny {
                for i in 0..nx {
                    let (m, n) = lat.centre(i, j);
                    let g = lat.at(m, n);
                    if !g.is_finite() {
                        continue;
                    }
                    let c = i + nx * j;
                    let v = zc - g;
                    let inside = v < 0.0;
                    let d = if v.abs() <= band {
                        let p = [lat.ox + m as f64 * lat.s, lat.oy + n as f64 * lat.s, zc];
                        lat.distance(p, v.abs() + lat.s).min(v.abs())
                    } else {
                        v.abs() * lat.cos_slope(m, n)
                    };
                    solid[c] = u8::from(inside);
                    sdf[c] = if inside {
                        -(d.max(tiny).min(FAR as f64)) as f32
                    } else {
                        d.min(FAR as f64) as f32
                    };
                }
            }
        });
    let covered = (0..ny)
        .flat_map(|j| (0..nx).map(move |i| (i, j)))
        .filter(|&(i, j)| {
            let (m, n) = lat.centre(i, j);
            lat.at(m, n).is_finite()
        })
        .count();
    (Voxels { solid, sdf }, covered)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A DEM of z = a x + b y + c sampled at `step`, placed at `x0, y0`.
    fn plane_dem(a: f64, b: f64, c: f64, x0: f64, y0: f64, step: f64, n: usize) -> Dem {
        let mut z = Vec::new();
        for j in 0..n {
            for i in 0..n {
                z.push(a * (x0 + i as f64 * step) + b * (y0 + j as f64 * step) + c);
            }
        }
        Dem {
            ncols: n,
            nrows: n,
            x0,
            y0,
            dx: step,
            dy: step,
            z,
            crs: None,
        }
    }

    #[test]
    fn a_sloping_plane_gives_its_exact_distance_and_mask() {
        let grid = Grid {
            origin: [0.0; 3],
            cell_size: 0.1,
            dims: [12, 10, 16],
        };
        // z = 0.3 x + 0.2 y + 0.4, sampled beyond the domain.
        let dem = plane_dem(0.3, 0.2, 0.4, -0.5, -0.5, 0.25, 12);
        let p = Placement {
            world_offset: [0.0; 3],
            z_scale: 1.0,
            clip: None,
        };
        let ground = Ground::new(&dem, &p, Path::new("p.asc")).unwrap();
        let (v, covered) = voxelize(&grid, &ground);
        assert_eq!(covered, 120);
        let norm = (1.0f64 + 0.09 + 0.04).sqrt();
        let mut worst = 0.0f64;
        for k in 0..16 {
            for j in 0..10 {
                for i in 0..12 {
                    let c = grid.center(i, j, k);
                    let want = (c[2] - (0.3 * c[0] + 0.2 * c[1] + 0.4)) / norm;
                    let idx = grid.index(i, j, k);
                    assert_eq!(v.solid[idx] == 1, want < 0.0, "cell {i} {j} {k}");
                    assert_eq!(v.solid[idx] == 1, v.sdf[idx] < 0.0);
                    worst = worst.max((v.sdf[idx] as f64 - want).abs());
                }
            }
        }
        assert!(worst < 1e-5, "worst distance error {worst}");
    }

    #[test]
    fn a_far_dem_with_its_offset_matches_one_at_the_origin() {
        let grid = Grid {
            origin: [0.0; 3],
            cell_size: 0.5,
            dims: [8, 8, 8],
        };
        let near = plane_dem(0.1, 0.0, 1.0, 0.25, 0.25, 0.5, 8);
        let mut far = near.clone();
        far.x0 += 500_000.0;
        far.y0 += 4_000_000.0;
        for z in &mut far.z {
            *z += 300.0;
        }
        let at = |dem: &Dem, o: [f64; 3]| {
            let p = Placement {
                world_offset: o,
                z_scale: 1.0,
                clip: None,
            };
            voxelize(&grid, &Ground::new(dem, &p, Path::new("d.asc")).unwrap()).0
        };
        let a = at(&near, [0.0; 3]);
        let b = at(&far, [500_000.0, 4_000_000.0, 300.0]);
        assert_eq!(a.solid, b.solid);
        let worst = a
            .sdf
            .iter()
            .zip(&b.sdf)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f32::max);
        assert!(worst < 1e-4, "{worst}");
    }

    #[test]
    fn z_scale_multiplies_world_elevations_and_clip_bounds_the_ground() {
        let dem = plane_dem(0.0, 0.0, 3.0, 10.0, 20.0, 1.0, 4);
        let p = Placement {
            world_offset: [10.0, 20.0, 1.0],
            z_scale: 2.0,
            clip: Some(Clip {
                min: [0.0, 0.0],
                max: [1.0, 4.0],
            }),
        };
        let g = Ground::new(&dem, &p, Path::new("z.asc")).unwrap();
        // 3 m in the file, doubled, less the 1 m offset.
        assert_eq!(g.height(0.5, 0.5), Some(5.0));
        // Inside the raster (extent -0.5..3.5 locally) but outside the clip.
        assert_eq!(g.height(2.0, 0.5), None);
        assert_eq!(g.height(0.5, -0.6), None);
    }

    #[test]
    fn clip_outside_the_raster_is_an_error_naming_it() {
        let dem = plane_dem(0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 4);
        let p = Placement {
            world_offset: [0.0; 3],
            z_scale: 1.0,
            clip: Some(Clip {
                min: [10.0, 10.0],
                max: [12.0, 12.0],
            }),
        };
        let e = Ground::new(&dem, &p, Path::new("v.asc"))
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("v.asc") && e.contains("clip"), "{e}");
    }
}
