//! Which cells an STL mesh makes solid, per fill mode.
//!
//! `solid` and `below` cast axis-aligned rays along grid columns through the
//! cell centres and count surface crossings ([`ColumnBins`] keeps the
//! per-column triangle lists short). `solid` votes over the three axes and
//! ignores any column whose crossing count is odd (a ray through a hole, a
//! crack or a missing triangle), so a small defect spoils one vote, not a
//! whole line of cells. `shell` needs no rays: it is a band of the exact
//! surface distance (see `sdf.rs`).

use super::bins::{cross_axes, ColumnBins};
use super::sdf;
use super::stl::Triangle;
use crate::grid::Grid;
use crate::scene::Fill;
use rayon::prelude::*;

/// Half a cell diagonal: a cell whose centre is this close to a triangle is
/// solid in `shell` mode, so every cell the surface passes through is solid
/// and a one-cell-thin shell has no gaps that liquid could leak through.
pub const SHELL_BAND_CELLS: f64 = 0.866_025_403_784_438_6;

/// Solid cells and signed distances of one mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct Voxels {
    pub solid: Vec<u8>,
    pub sdf: Vec<f32>,
}

/// Voxelises a (transformed) triangle soup into the grid.
pub fn voxelize(grid: &Grid, triangles: &[Triangle], fill: Fill) -> Voxels {
    let dist = sdf::surface_distance(grid, triangles);
    let h = grid.cell_size;
    let solid = match fill {
        Fill::Solid => classify_solid(grid, triangles),
        Fill::Below => classify_below(grid, triangles),
        Fill::Shell => dist
            .par_iter()
            .map(|&d| u8::from(f64::from(d) <= SHELL_BAND_CELLS * h))
            .collect(),
    };
    let sdf = match fill {
        // The shell's surface is the band's edge, so the field is negative
        // exactly on the solid cells and particles are pushed out of it.
        Fill::Shell => dist
            .iter()
            .map(|&d| {
                if d >= super::FAR {
                    d
                } else {
                    d - (SHELL_BAND_CELLS * h) as f32
                }
            })
            .collect(),
        Fill::Solid | Fill::Below => sdf::signed(&dist, &solid, h),
    };
    Voxels { solid, sdf }
}

/// Most cells a grid may have for the 4x finer voxelisation of the cut
/// cells (64 bytes per cell while it lasts).
pub const FINE_MAX_CELLS: usize = 1 << 23;

/// The mesh's solid on the grid `cut::SUB` times finer (`cut::fine_grid`),
/// for the open shares of the faces; `None` for shells (their solid is the
/// band of cells itself) and for grids over `FINE_MAX_CELLS`.
pub fn fine_solid(grid: &Grid, triangles: &[Triangle], fill: Fill) -> Option<Vec<u8>> {
    if grid.cell_count() > FINE_MAX_CELLS {
        return None;
    }
    let fine = super::cut::fine_grid(grid);
    match fill {
        Fill::Solid => Some(classify_solid(&fine, triangles)),
        Fill::Below => Some(classify_below(&fine, triangles)),
        Fill::Shell => None,
    }
}

/// One crossing of a ray with the surface: position along the ray and
/// whether the triangle faces along (+1) or against (-1) the ray.
type Crossing = (f64, i8);

/// Crossings of the line through (`pu`, `pv`) along axis `w`, sorted, with
/// coincident crossings of the same facing merged: a ray through a shared
/// edge or vertex, or through duplicated triangles, crosses the surface once,
/// while a ray grazing a silhouette edge (opposite facings) crosses twice.
fn column_crossings(
    triangles: &[Triangle],
    ids: &[u32],
    w: usize,
    pu: f64,
    pv: f64,
    eps: f64,
    out: &mut Vec<Crossing>,
) {
    let (u, v) = cross_axes(w);
    out.clear();
    for &t in ids {
        let t = &triangles[t as usize];
        let (a, b, c) = (t[0], t[1], t[2]);
        let orient =
            |p: [f64; 3], q: [f64; 3]| (q[u] - p[u]) * (pv - p[v]) - (q[v] - p[v]) * (pu - p[u]);
        // Barycentric weights of a, b, c (twice the sub-areas).
        let (ea, eb, ec) = (orient(b, c), orient(c, a), orient(a, b));
        let area = ea + eb + ec;
        if area == 0.0 {
            continue; // seen edge-on: the ray runs along the triangle
        }
        let inside = (ea >= 0.0 && eb >= 0.0 && ec >= 0.0) || (ea <= 0.0 && eb <= 0.0 && ec <= 0.0);
        if inside {
            let at = (ea * a[w] + eb * b[w] + ec * c[w]) / area;
            out.push((at, if area > 0.0 { 1 } else { -1 }));
        }
    }
    out.sort_unstable_by(|x, y| x.0.total_cmp(&y.0));
    // Merge runs within `eps` to one crossing per facing.
    let mut merged = 0;
    let mut i = 0;
    while i < out.len() {
        let (start, first) = (out[i].0, i);
        let (mut plus, mut minus) = (false, false);
        // The first entry always goes in, so the loop advances whatever the
        // values.
        while i < out.len() && (i == first || out[i].0 - start <= eps) {
            if out[i].1 > 0 {
                plus = true;
            } else {
                minus = true;
            }
            i += 1;
        }
        if plus {
            out[merged] = (start, 1);
            merged += 1;
        }
        if minus {
            out[merged] = (start, -1);
            merged += 1;
        }
    }
    out.truncate(merged);
}

/// Per-axis verdicts, stored column-contiguous (w fastest, then u, then v).
const INSIDE_FROM_LOW: u8 = 1;
const INSIDE_FROM_HIGH: u8 = 2;
/// The column's crossing count was even, so both one-sided parities agree.
const RELIABLE: u8 = 4;

/// Casts a ray along every column of axis `w` and lets `fill` set the
/// column's cells (`centres[k]` is the coordinate of cell k along `w`) from
/// the sorted crossings. The result is column-contiguous (see `axis_index`).
fn cast_columns(
    grid: &Grid,
    triangles: &[Triangle],
    w: usize,
    fill: impl Fn(&[Crossing], &[f64], &mut [u8]) + Sync,
) -> Vec<u8> {
    let (u, v) = cross_axes(w);
    let bins = ColumnBins::build(grid, triangles, w);
    let nw = grid.dims[w] as usize;
    let h = grid.cell_size;
    let eps = 1e-7 * h;
    let centres: Vec<f64> = (0..nw)
        .map(|k| grid.origin[w] + (k as f64 + 0.5) * h)
        .collect();
    let mut out = vec![0u8; grid.cell_count()];
    out.par_chunks_mut(nw)
        .enumerate()
        .for_each_init(Vec::new, |xs, (col, cells)| {
            let (ju, jv) = (col % bins.nu, col / bins.nu);
            let pu = grid.origin[u] + (ju as f64 + 0.5) * h;
            let pv = grid.origin[v] + (jv as f64 + 0.5) * h;
            column_crossings(triangles, bins.column(ju, jv), w, pu, pv, eps, xs);
            if !xs.is_empty() {
                fill(xs, &centres, cells);
            }
        });
    out
}

fn axis_verdicts(grid: &Grid, triangles: &[Triangle], w: usize) -> Vec<u8> {
    cast_columns(grid, triangles, w, |xs, centres, cells| {
        let reliable = if xs.len() % 2 == 0 { RELIABLE } else { 0 };
        let mut below = 0; // crossings strictly below the centre
        for (cell, &pw) in cells.iter_mut().zip(centres) {
            while below < xs.len() && xs[below].0 < pw {
                below += 1;
            }
            let above = xs.len() - below;
            *cell = reliable
                | if below % 2 == 1 { INSIDE_FROM_LOW } else { 0 }
                | if above % 2 == 1 { INSIDE_FROM_HIGH } else { 0 };
        }
    })
}

/// Index of cell (i, j, k) in the column-contiguous layout of axis `w`.
fn axis_index(grid: &Grid, w: usize, ijk: [usize; 3]) -> usize {
    let (u, v) = cross_axes(w);
    let d = grid.dims.map(|n| n as usize);
    ijk[w] + d[w] * (ijk[u] + d[u] * ijk[v])
}

/// Inside test for closed meshes: majority of the reliable axes; a cell with
/// no majority takes the majority of its decided neighbours.
pub fn classify_solid(grid: &Grid, triangles: &[Triangle]) -> Vec<u8> {
    let verdicts: Vec<Vec<u8>> = (0..3)
        .into_par_iter()
        .map(|w| axis_verdicts(grid, triangles, w))
        .collect();
    let [nx, ny, _] = grid.dims.map(|n| n as usize);
    const UNDECIDED: u8 = 2;
    let mut solid = vec![0u8; grid.cell_count()];
    solid
        .par_chunks_mut(nx)
        .enumerate()
        .for_each(|(row, cells)| {
            let (j, k) = (row % ny, row / ny);
            for (i, cell) in cells.iter_mut().enumerate() {
                let (mut reliable, mut inside) = (0, 0);
                for (w, v) in verdicts.iter().enumerate() {
                    let code = v[axis_index(grid, w, [i, j, k])];
                    // No crossing at all (code 0) is an even count too.
                    if code & RELIABLE != 0 || code == 0 {
                        reliable += 1;
                        inside += (code & INSIDE_FROM_LOW) as u32;
                    }
                }
                *cell = if 2 * inside > reliable {
                    1
                } else if 2 * inside < reliable {
                    0
                } else {
                    UNDECIDED
                };
            }
        });
    resolve_undecided(grid, &mut solid, UNDECIDED);
    solid
}

/// Gives each undecided cell the majority of its decided face neighbours,
/// repeatedly; whatever stays cut off is outside.
fn resolve_undecided(grid: &Grid, solid: &mut [u8], undecided: u8) {
    let d = grid.dims.map(|n| n as i64);
    let mut open: Vec<usize> = (0..solid.len())
        .filter(|&c| solid[c] == undecided)
        .collect();
    while !open.is_empty() {
        let mut next = Vec::new();
        let mut decided = Vec::new();
        for &c in &open {
            let i = c as i64 % d[0];
            let j = (c as i64 / d[0]) % d[1];
            let k = c as i64 / (d[0] * d[1]);
            let (mut ins, mut outs) = (0, 0);
            for (di, dj, dk) in [
                (-1, 0, 0),
                (1, 0, 0),
                (0, -1, 0),
                (0, 1, 0),
                (0, 0, -1),
                (0, 0, 1),
            ] {
                let (a, b, e) = (i + di, j + dj, k + dk);
                if a < 0 || b < 0 || e < 0 || a >= d[0] || b >= d[1] || e >= d[2] {
                    continue;
                }
                match solid[(a + d[0] * (b + d[1] * e)) as usize] {
                    1 => ins += 1,
                    0 => outs += 1,
                    _ => {}
                }
            }
            if ins + outs == 0 {
                next.push(c);
            } else {
                decided.push((c, u8::from(ins > outs)));
            }
        }
        if decided.is_empty() {
            for c in next {
                solid[c] = 0;
            }
            return;
        }
        for (c, s) in decided {
            solid[c] = s;
        }
        open = next;
    }
}

/// Terrain: along each vertical column, read down from the top. With an odd
/// number of crossings (a clean open sheet) the parity from above decides, so
/// an overhang keeps the air beneath it; otherwise (a closed bottom, a crack)
/// everything below the highest crossing is solid. Columns the mesh does not
/// cover stay empty.
pub fn classify_below(grid: &Grid, triangles: &[Triangle]) -> Vec<u8> {
    let w = 2;
    let by_column = cast_columns(grid, triangles, w, |xs, centres, cells| {
        let top = xs[xs.len() - 1].0;
        let odd = xs.len() % 2 == 1;
        let mut below = 0;
        for (cell, &pw) in cells.iter_mut().zip(centres) {
            while below < xs.len() && xs[below].0 < pw {
                below += 1;
            }
            let above = xs.len() - below;
            *cell = u8::from(if odd { above % 2 == 1 } else { pw < top });
        }
    });
    // Back to x-fastest order.
    let [nx, ny, nz] = grid.dims.map(|n| n as usize);
    let mut solid = vec![0u8; grid.cell_count()];
    solid
        .par_chunks_mut(nx * ny)
        .enumerate()
        .for_each(|(k, slab)| {
            for j in 0..ny {
                for i in 0..nx {
                    slab[i + nx * j] = by_column[k + nz * (i + nx * j)];
                }
            }
        });
    solid
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Crossings of the vertical line through (x, y).
    fn crossings(tris: &[Triangle], x: f64, y: f64) -> Vec<Crossing> {
        let ids: Vec<u32> = (0..tris.len() as u32).collect();
        let mut out = Vec::new();
        column_crossings(tris, &ids, 2, x, y, 1e-9, &mut out);
        out
    }

    // Two triangles of a square at z = 1 sharing the diagonal x = y.
    const SQUARE: [Triangle; 2] = [
        [[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.0, 1.0, 1.0]],
        [[0.0, 0.0, 1.0], [1.0, 1.0, 1.0], [0.0, 1.0, 1.0]],
    ];

    #[test]
    fn a_ray_through_a_shared_edge_or_a_duplicate_crosses_once() {
        assert_eq!(crossings(&SQUARE, 0.5, 0.5), vec![(1.0, 1)]);
        assert_eq!(crossings(&SQUARE, 0.0, 0.0), vec![(1.0, 1)]); // shared vertex
        let dup = [SQUARE[0], SQUARE[1], SQUARE[0]];
        assert_eq!(crossings(&dup, 0.7, 0.2), vec![(1.0, 1)]);
        assert!(crossings(&SQUARE, 1.5, 0.5).is_empty());
    }

    #[test]
    fn a_ray_grazing_a_ridge_crosses_twice() {
        // A sheet folded back over itself along x = 0.5: a ray along the fold
        // touches the surface without passing through it, so it counts two
        // crossings of opposite facing (no change of parity), not one.
        let fold = [
            [[0.0, 0.0, 1.0], [0.5, 0.0, 1.0], [0.5, 1.0, 1.0]],
            [[0.5, 0.0, 1.0], [0.0, 0.0, 1.2], [0.5, 1.0, 1.0]],
        ];
        let xs = crossings(&fold, 0.5, 0.5);
        assert_eq!(xs.len(), 2, "{xs:?}");
        assert_eq!(xs[0].1 + xs[1].1, 0);
    }

    #[test]
    fn solid_fill_of_a_cube_is_exact() {
        let g = Grid {
            origin: [0.0; 3],
            cell_size: 0.1,
            dims: [10, 10, 10],
        };
        let (lo, hi) = ([0.2, 0.3, 0.1], [0.6, 0.5, 0.8]);
        let c = |i: usize| {
            [
                if i & 1 != 0 { hi[0] } else { lo[0] },
                if i & 2 != 0 { hi[1] } else { lo[1] },
                if i & 4 != 0 { hi[2] } else { lo[2] },
            ]
        };
        let quads = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        let tris: Vec<Triangle> = quads
            .iter()
            .flat_map(|q| [[c(q[0]), c(q[1]), c(q[2])], [c(q[0]), c(q[2]), c(q[3])]])
            .collect();
        let v = voxelize(&g, &tris, Fill::Solid);
        assert_eq!(v.solid.iter().filter(|&&s| s == 1).count(), 4 * 2 * 7);
        for (s, d) in v.solid.iter().zip(&v.sdf) {
            assert_eq!(*s == 1, *d < 0.0);
        }
    }
}
