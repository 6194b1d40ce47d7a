//! Distance from cell centres to a mesh surface. Near the surface (within
//! `EXACT_BAND_CELLS`) it is the exact point-triangle distance, because that
//! is where particles are pushed out and a staircase would show in the
//! splash. Farther out, closest surface points are swept through the grid
//! (each cell offers its closest point to the next cell along x, y, z, both
//! ways), a vector variant of fast sweeping: unlike a first-order Eikonal
//! solve it stays within a few hundredths of a cell of the true distance
//! even where fronts converge (the inside of a sphere), and each pass runs
//! in parallel over rows, slabs or planes.

use super::bvh::Bvh;
use super::stl::{cross, dot, sub, Triangle};
use super::FAR;
use crate::grid::Grid;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};

/// Half-width, in cells, of the band of exact distances.
pub const EXACT_BAND_CELLS: f64 = 2.0;

/// Unsigned distance (metres) from every cell centre to the nearest triangle,
/// capped at `FAR`; `FAR` everywhere when no triangle comes near the grid.
pub fn surface_distance(grid: &Grid, triangles: &[Triangle]) -> Vec<f32> {
    let (mut dist, mut closest, frozen) = exact_band(grid, triangles);
    if frozen.iter().any(|&f| f) {
        sweep(grid, &mut dist, &mut closest, &frozen);
    }
    for d in &mut dist {
        *d = d.min(FAR);
    }
    dist
}

/// Negative on solid cells. A solid centre lying exactly on the surface gets
/// a tiny negative value so that `solid == (sdf < 0)` holds everywhere.
pub fn signed(dist: &[f32], solid: &[u8], cell_size: f64) -> Vec<f32> {
    let tiny = (1e-6 * cell_size) as f32;
    dist.par_iter()
        .zip(solid)
        .map(|(&d, &s)| if s != 0 { -d.max(tiny) } else { d })
        .collect()
}

/// Exact distances within the band, the closest surface points, and which
/// cells got one. Candidates are marked by a cheap scatter (cells in each
/// triangle's grown bounds that lie near its plane); each candidate then asks
/// the BVH for its nearest triangle.
fn exact_band(grid: &Grid, triangles: &[Triangle]) -> (Vec<f32>, Vec<[f32; 3]>, Vec<bool>) {
    let h = grid.cell_size;
    let band = EXACT_BAND_CELLS * h;
    let d = grid.dims.map(|n| n as usize);
    let marks: Vec<AtomicBool> = (0..grid.cell_count())
        .map(|_| AtomicBool::new(false))
        .collect();
    triangles.par_iter().for_each(|t| {
        let ranges = [0, 1, 2].map(|a| {
            let lo = t[0][a].min(t[1][a]).min(t[2][a]) - band;
            let hi = t[0][a].max(t[1][a]).max(t[2][a]) + band;
            let first = ((lo - grid.origin[a]) / h - 0.5).ceil().max(0.0);
            let last = ((hi - grid.origin[a]) / h - 0.5)
                .floor()
                .min(d[a] as f64 - 1.0);
            (first as usize, last as usize, last >= first)
        });
        if ranges.iter().any(|r| !r.2) {
            return;
        }
        let n = cross(sub(t[1], t[0]), sub(t[2], t[0]));
        let n = n.map(|c| c / dot(n, n).sqrt());
        for k in ranges[2].0..=ranges[2].1 {
            for j in ranges[1].0..=ranges[1].1 {
                for i in ranges[0].0..=ranges[0].1 {
                    let p = grid.center(i as u32, j as u32, k as u32);
                    let m = &marks[i + d[0] * (j + d[1] * k)];
                    if !m.load(Ordering::Relaxed) && dot(n, sub(p, t[0])).abs() <= band {
                        m.store(true, Ordering::Relaxed);
                    }
                }
            }
        }
    });
    let bvh = Bvh::build(triangles);
    let mut dist = vec![f32::INFINITY; marks.len()];
    let mut closest = vec![[0.0f32; 3]; marks.len()];
    let mut frozen = vec![false; marks.len()];
    dist.par_chunks_mut(d[0])
        .zip(closest.par_chunks_mut(d[0]))
        .zip(frozen.par_chunks_mut(d[0]))
        .enumerate()
        .for_each(|(row, ((dist, closest), frozen))| {
            let (j, k) = (row % d[1], row / d[1]);
            let mut hint = None;
            for i in 0..d[0] {
                if !marks[i + d[0] * row].load(Ordering::Relaxed) {
                    continue;
                }
                if let Some(hit) =
                    bvh.nearest_from(grid.center(i as u32, j as u32, k as u32), band, hint)
                {
                    hint = Some(hit.triangle);
                    dist[i] = hit.distance as f32;
                    closest[i] = hit.point.map(|x| x as f32);
                    frozen[i] = true;
                }
            }
        });
    (dist, closest, frozen)
}

/// Rounds of the six directional passes. On a sphere 32 cells across the
/// worst error is 0.18 cell after two rounds and 0.12 after three; the
/// collision response only needs the field near the surface, where it is
/// exact, so two it is.
const SWEEP_ROUNDS: usize = 2;

/// Offers `from`'s closest point to cell `to` (centre `p`). Distances are
/// squared while sweeping: a square root in the loop-carried chain of the x
/// pass made it latency-bound.
#[inline]
fn offer(p: [f32; 3], from: (f32, [f32; 3]), to_dist2: &mut f32, to_closest: &mut [f32; 3]) {
    if from.0.is_finite() {
        let e = [p[0] - from.1[0], p[1] - from.1[1], p[2] - from.1[2]];
        let d2 = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
        if d2 < *to_dist2 {
            *to_dist2 = d2;
            *to_closest = from.1;
        }
    }
}

/// Closest-point sweeping along x (per row), y (per z slab) and z (per
/// plane), forward and back, each pass parallel across independent lines;
/// a cell hears from its line neighbour (x), the three cells of the previous
/// row (y) and the nine of the previous plane (z), so every direction of the
/// 26-neighbourhood carries closest points.
fn sweep(grid: &Grid, dist: &mut [f32], closest: &mut [[f32; 3]], frozen: &[bool]) {
    let [nx, ny, nz] = grid.dims.map(|n| n as usize);
    let plane = nx * ny;
    let axis = |a: usize| -> Vec<f32> {
        (0..grid.dims[a])
            .map(|i| (grid.origin[a] + (i as f64 + 0.5) * grid.cell_size) as f32)
            .collect()
    };
    let (xs, ys, zs) = (axis(0), axis(1), axis(2));
    let centre = |i: usize, j: usize, k: usize| [xs[i], ys[j], zs[k]];
    dist.par_iter_mut().for_each(|d| *d *= *d);
    for _ in 0..SWEEP_ROUNDS {
        dist.par_chunks_mut(nx)
            .zip(closest.par_chunks_mut(nx))
            .zip(frozen.par_chunks(nx))
            .enumerate()
            .for_each(|(row, ((d, c), f))| {
                let (j, k) = (row % ny, row / ny);
                for i in 1..nx {
                    if !f[i] {
                        offer(centre(i, j, k), (d[i - 1], c[i - 1]), &mut d[i], &mut c[i]);
                    }
                }
                for i in (0..nx.saturating_sub(1)).rev() {
                    if !f[i] {
                        offer(centre(i, j, k), (d[i + 1], c[i + 1]), &mut d[i], &mut c[i]);
                    }
                }
            });
        dist.par_chunks_mut(plane)
            .zip(closest.par_chunks_mut(plane))
            .zip(frozen.par_chunks(plane))
            .enumerate()
            .for_each(|(k, ((d, c), f))| {
                let rows = (1..ny).chain((0..ny.saturating_sub(1)).rev().map(|j| j + ny));
                for r in rows {
                    // r < ny: forward pass over j = r; else backward over j = r - ny.
                    let (j, from) = if r < ny {
                        (r, r - 1)
                    } else {
                        (r - ny, r - ny + 1)
                    };
                    for i in 0..nx {
                        let a = i + nx * j;
                        if f[a] {
                            continue;
                        }
                        let p = centre(i, j, k);
                        // The three cells of the previous row, not just the
                        // one in line: axis-only paths miss diagonal fronts.
                        for ii in i.saturating_sub(1)..(i + 2).min(nx) {
                            let b = ii + nx * from;
                            let (db, cb) = (d[b], c[b]);
                            offer(p, (db, cb), &mut d[a], &mut c[a]);
                        }
                    }
                }
            });
        let layers: Vec<(usize, usize)> = (1..nz)
            .map(|k| (k, k - 1))
            .chain((0..nz.saturating_sub(1)).rev().map(|k| (k, k + 1)))
            .collect();
        for (k, from) in layers {
            let (cur_d, prev_d, cur_c, prev_c) = two_planes(dist, closest, k, from, plane);
            let f = &frozen[k * plane..(k + 1) * plane];
            cur_d
                .par_chunks_mut(nx)
                .zip(cur_c.par_chunks_mut(nx))
                .enumerate()
                .with_min_len(8)
                .for_each(|(j, (d, c))| {
                    for i in 0..nx {
                        if f[i + nx * j] {
                            continue;
                        }
                        let p = centre(i, j, k);
                        // The nine cells of the previous plane around this one.
                        for jj in j.saturating_sub(1)..(j + 2).min(ny) {
                            for ii in i.saturating_sub(1)..(i + 2).min(nx) {
                                let b = ii + nx * jj;
                                offer(p, (prev_d[b], prev_c[b]), &mut d[i], &mut c[i]);
                            }
                        }
                    }
                });
        }
    }
    // Exact band values come back within an ulp of what they were.
    dist.par_iter_mut().for_each(|d| *d = d.sqrt());
}

/// Plane `k` of both arrays mutably and plane `from` (a neighbour) shared.
#[allow(clippy::type_complexity)]
fn two_planes<'a>(
    dist: &'a mut [f32],
    closest: &'a mut [[f32; 3]],
    k: usize,
    from: usize,
    plane: usize,
) -> (&'a mut [f32], &'a [f32], &'a mut [[f32; 3]], &'a [[f32; 3]]) {
    if from < k {
        let (lo_d, hi_d) = dist.split_at_mut(k * plane);
        let (lo_c, hi_c) = closest.split_at_mut(k * plane);
        (
            &mut hi_d[..plane],
            &lo_d[from * plane..],
            &mut hi_c[..plane],
            &lo_c[from * plane..],
        )
    } else {
        let (lo_d, hi_d) = dist.split_at_mut(from * plane);
        let (lo_c, hi_c) = closest.split_at_mut(from * plane);
        (
            &mut lo_d[k * plane..],
            &hi_d[..plane],
            &mut lo_c[k * plane..],
            &hi_c[..plane],
        )
    }
}

/// Squared distance from `p` to triangle `t`.
pub fn point_triangle_distance2(p: [f64; 3], t: &Triangle) -> f64 {
    let e = sub(p, closest_point(p, t));
    dot(e, e)
}

/// Closest point of triangle `t` to `p` (Ericson, Real-Time Collision
/// Detection, 5.1.5).
pub fn closest_point(p: [f64; 3], t: &Triangle) -> [f64; 3] {
    let (a, b, c) = (t[0], t[1], t[2]);
    let ab = sub(b, a);
    let ac = sub(c, a);
    let ap = sub(p, a);
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        a
    } else {
        let bp = sub(p, b);
        let d3 = dot(ab, bp);
        let d4 = dot(ac, bp);
        if d3 >= 0.0 && d4 <= d3 {
            b
        } else {
            let vc = d1 * d4 - d3 * d2;
            if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
                let v = d1 / (d1 - d3);
                [a[0] + v * ab[0], a[1] + v * ab[1], a[2] + v * ab[2]]
            } else {
                let cp = sub(p, c);
                let d5 = dot(ab, cp);
                let d6 = dot(ac, cp);
                if d6 >= 0.0 && d5 <= d6 {
                    c
                } else {
                    let vb = d5 * d2 - d1 * d6;
                    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
                        let w = d2 / (d2 - d6);
                        [a[0] + w * ac[0], a[1] + w * ac[1], a[2] + w * ac[2]]
                    } else {
                        let va = d3 * d6 - d5 * d4;
                        if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
                            let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
                            [
                                b[0] + w * (c[0] - b[0]),
                                b[1] + w * (c[1] - b[1]),
                                b[2] + w * (c[2] - b[2]),
                            ]
                        } else {
                            let denom = 1.0 / (va + vb + vc);
                            let v = vb * denom;
                            let w = vc * denom;
                            [0, 1, 2].map(|i| a[i] + ab[i] * v + ac[i] * w)
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const T: Triangle = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];

    #[test]
    fn point_triangle_distance_in_each_region() {
        let d = |p| point_triangle_distance2(p, &T).sqrt();
        assert!((d([0.2, 0.2, 0.5]) - 0.5).abs() < 1e-12); // face
        assert!((d([-1.0, -1.0, 0.0]) - 2f64.sqrt()).abs() < 1e-12); // vertex a
        assert!((d([0.5, -2.0, 0.0]) - 2.0).abs() < 1e-12); // edge ab
        assert!((d([1.0, 1.0, 0.0]) - 0.5f64.sqrt()).abs() < 1e-12); // edge bc
        assert!((d([3.0, 0.0, 4.0]) - 20f64.sqrt()).abs() < 1e-12); // vertex b
    }

    #[test]
    fn sweeping_reaches_far_cells_of_a_plane() {
        // A plane z = 0.05 under a 1 x 1 x 2 column: distance is z - 0.05.
        let g = Grid {
            origin: [0.0; 3],
            cell_size: 0.1,
            dims: [4, 4, 20],
        };
        let plane = [
            [[-1.0, -1.0, 0.05], [3.0, -1.0, 0.05], [-1.0, 3.0, 0.05]],
            [[3.0, -1.0, 0.05], [3.0, 3.0, 0.05], [-1.0, 3.0, 0.05]],
        ];
        let d = surface_distance(&g, &plane);
        for k in 0..20 {
            let want = (k as f64 + 0.5) * 0.1 - 0.05;
            let got = d[g.index(1, 2, k)] as f64;
            assert!((got - want).abs() < 1e-5, "k {k}: {got} vs {want}");
        }
    }
}
