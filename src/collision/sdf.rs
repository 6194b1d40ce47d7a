//! Distance from cell centres to a mesh surface. Near the surface (within
//! `EXACT_BAND_CELLS`) it is the exact point-triangle distance, because that
//! is where particles are pushed out and a staircase would show in the
//! splash; farther out a fast-sweeping Eikonal solve fills in the rest,
//! which only has to be roughly right and monotone.

use super::stl::{cross, dot, sub, Triangle};
use super::FAR;
use crate::grid::Grid;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU32, Ordering};

/// Half-width, in cells, of the band of exact distances.
pub const EXACT_BAND_CELLS: f64 = 2.0;

/// Unsigned distance (metres) from every cell centre to the nearest triangle,
/// capped at `FAR`; `FAR` everywhere when no triangle comes near the grid.
pub fn surface_distance(grid: &Grid, triangles: &[Triangle]) -> Vec<f32> {
    let (mut dist, frozen) = exact_band(grid, triangles);
    if frozen.iter().any(|&f| f) {
        sweep(grid, &mut dist, &frozen);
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
    dist.par_iter().zip(solid).map(|(&d, &s)| if s != 0 { -d.max(tiny) } else { d }).collect()
}

/// Exact distances within the band (by scattering each triangle onto the
/// cells near it, in parallel, keeping the minimum) and which cells got one.
fn exact_band(grid: &Grid, triangles: &[Triangle]) -> (Vec<f32>, Vec<bool>) {
    let h = grid.cell_size;
    let band = EXACT_BAND_CELLS * h;
    let best: Vec<AtomicU32> = (0..grid.cell_count()).map(|_| AtomicU32::new(f32::INFINITY.to_bits())).collect();
    let d = grid.dims.map(|n| n as usize);
    triangles.par_iter().for_each(|t| {
        let ranges = [0, 1, 2].map(|a| {
            let lo = t[0][a].min(t[1][a]).min(t[2][a]) - band;
            let hi = t[0][a].max(t[1][a]).max(t[2][a]) + band;
            let first = ((lo - grid.origin[a]) / h - 0.5).ceil().max(0.0);
            let last = ((hi - grid.origin[a]) / h - 0.5).floor().min(d[a] as f64 - 1.0);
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
                    if dot(n, sub(p, t[0])).abs() > band {
                        continue;
                    }
                    let d2 = point_triangle_distance2(p, t);
                    if d2 <= band * band {
                        let bits = (d2.sqrt() as f32).to_bits();
                        // Non-negative floats order like their bit patterns.
                        best[i + d[0] * (j + d[1] * k)].fetch_min(bits, Ordering::Relaxed);
                    }
                }
            }
        }
    });
    let dist: Vec<f32> = best.into_iter().map(|b| f32::from_bits(b.into_inner())).collect();
    let frozen = dist.iter().map(|d| d.is_finite()).collect();
    (dist, frozen)
}

/// Fast sweeping (Zhao 2005): Gauss-Seidel passes of the Godunov upwind
/// update of |grad d| = 1 in the eight diagonal orders, repeated until a
/// round changes nothing by more than a thousandth of a cell.
fn sweep(grid: &Grid, dist: &mut [f32], frozen: &[bool]) {
    let d = grid.dims.map(|n| n as usize);
    let h = grid.cell_size as f32;
    let at = |i: usize, j: usize, k: usize| i + d[0] * (j + d[1] * k);
    for _round in 0..4 {
        let mut change = 0.0f32;
        for dir in 0..8 {
            let flip = |x: usize, n: usize, bit: usize| if dir & bit != 0 { n - 1 - x } else { x };
            for kk in 0..d[2] {
                let k = flip(kk, d[2], 4);
                for jj in 0..d[1] {
                    let j = flip(jj, d[1], 2);
                    for ii in 0..d[0] {
                        let i = flip(ii, d[0], 1);
                        let c = at(i, j, k);
                        if frozen[c] {
                            continue;
                        }
                        let nb = |lo: Option<usize>, hi: Option<usize>| {
                            let a = lo.map_or(f32::INFINITY, |x| dist[x]);
                            let b = hi.map_or(f32::INFINITY, |x| dist[x]);
                            a.min(b)
                        };
                        let a = nb((i > 0).then(|| c - 1), (i + 1 < d[0]).then(|| c + 1));
                        let b = nb((j > 0).then(|| c - d[0]), (j + 1 < d[1]).then(|| c + d[0]));
                        let e = nb((k > 0).then(|| c - d[0] * d[1]), (k + 1 < d[2]).then(|| c + d[0] * d[1]));
                        let new = godunov(a, b, e, h);
                        if new < dist[c] {
                            change = change.max(if dist[c].is_finite() { dist[c] - new } else { f32::INFINITY });
                            dist[c] = new;
                        }
                    }
                }
            }
        }
        if change <= 1e-3 * h {
            break;
        }
    }
}

/// Upwind solution of |grad d| = 1 from the smallest neighbour per axis.
fn godunov(a: f32, b: f32, c: f32, h: f32) -> f32 {
    let mut s = [a, b, c];
    s.sort_unstable_by(|x, y| x.total_cmp(y));
    let [a, b, c] = s;
    if !a.is_finite() {
        return f32::INFINITY;
    }
    let x = a + h;
    if x <= b {
        return x;
    }
    let x = 0.5 * (a + b + (2.0 * h * h - (a - b) * (a - b)).sqrt());
    if x <= c {
        return x;
    }
    let sum = a + b + c;
    let disc = sum * sum - 3.0 * (a * a + b * b + c * c - h * h);
    (sum + disc.max(0.0).sqrt()) / 3.0
}

/// Squared distance from `p` to the closest point of triangle `t`
/// (Ericson, Real-Time Collision Detection, 5.1.5).
pub fn point_triangle_distance2(p: [f64; 3], t: &Triangle) -> f64 {
    let (a, b, c) = (t[0], t[1], t[2]);
    let ab = sub(b, a);
    let ac = sub(c, a);
    let ap = sub(p, a);
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    let q = if d1 <= 0.0 && d2 <= 0.0 {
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
                            [b[0] + w * (c[0] - b[0]), b[1] + w * (c[1] - b[1]), b[2] + w * (c[2] - b[2])]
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
    };
    let e = sub(p, q);
    dot(e, e)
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
        let g = Grid { origin: [0.0; 3], cell_size: 0.1, dims: [4, 4, 20] };
        let plane = [[[-1.0, -1.0, 0.05], [3.0, -1.0, 0.05], [-1.0, 3.0, 0.05]], [[3.0, -1.0, 0.05], [3.0, 3.0, 0.05], [-1.0, 3.0, 0.05]]];
        let d = surface_distance(&g, &plane);
        for k in 0..20 {
            let want = (k as f64 + 0.5) * 0.1 - 0.05;
            let got = d[g.index(1, 2, k)] as f64;
            assert!((got - want).abs() < 1e-5, "k {k}: {got} vs {want}");
        }
    }
}
