//! The MGPCG of this folder in native code on the host's cores (rayon): the
//! same operator (ghost-fluid diagonal, open face shares of cut cells, air
//! Dirichlet, solid and out-of-grid Neumann), the same V-cycle (coarse types,
//! normalised trilinear transfers, mirrored red-black Gauss-Seidel) and the
//! same stopping rule as `cg.rs` + `multigrid.rs`.
//!
//! Why it exists: issue 13 asks whether lavapipe itself is the wall on a
//! machine without a GPU. This is the measuring stick (`cargo bench --bench
//! pressure` times it beside the WGSL solver on the same system) and the
//! first piece of a native CPU backend; tests/pressure.rs holds it to the
//! same residual and solution as the GPU path.
//!
//! Determinism: every parallel loop writes disjoint cells, and sums are
//! taken over fixed chunks, then added in order, so results do not depend
//! on the thread count or scheduling.

use super::SolveReport;
use rayon::prelude::*;

const AIR: u8 = 0;
const FLUID: u8 = 1;
const SOLID: u8 = 2;
/// Red-black pairs before (and, mirrored, after) each coarse correction, and
/// of the coarsest solve each way (as `multigrid.rs`).
const SMOOTH_PAIRS: usize = 2;
const COARSEST_PAIRS: usize = 8;
const COARSEST_SIDE: usize = 4;
/// Stop after this many iterations without a 30% gain; restart CG from the
/// true residual every `RESTART` of them (as `cg.rs`).
const STALL: u32 = 6;
const RESTART: u32 = 3;
/// Cells per chunk of a reduction.
const CHUNK: usize = 4096;
/// Least cells per parallel task. 16384 made the res-64 dam break's
/// fluid planes (2048 cells each, a column 16 planes tall) one or two
/// tasks: its solves ran 1.02x faster on 2 cores than on 1. 512 gives the
/// finest levels one plane a task and took the solves 1.4x faster
/// (docs/performance.md, session 8); splitting by rows instead was no
/// faster, its per-row overhead as large as the balance it bought.
const PER_TASK: usize = 512;

/// Cell types as the GPU stores them (`shaders/common.wgsl`): 0 air, 1
/// fluid, 2 solid, 3 spray (air for the pressure).
fn cell_kind(t: u32) -> u8 {
    match t {
        1 => FLUID,
        2 => SOLID,
        _ => AIR,
    }
}

#[derive(Clone, Copy)]
struct Dims {
    n: [usize; 3],
    /// Offsets of the v and w faces in the face array.
    face_off: [usize; 3],
}

impl Dims {
    fn new(n: [usize; 3]) -> Dims {
        let nu = (n[0] + 1) * n[1] * n[2];
        let nv = n[0] * (n[1] + 1) * n[2];
        Dims {
            n,
            face_off: [0, nu, nu + nv],
        }
    }
    fn cells(&self) -> usize {
        self.n[0] * self.n[1] * self.n[2]
    }
    fn plane(&self) -> usize {
        self.n[0] * self.n[1]
    }
    /// Planes per parallel task: on the small coarse levels a loop runs as
    /// one task, where splitting cost more than the work (rayon's per-task
    /// overhead was most of a V-cycle's time).
    fn min_planes(&self) -> usize {
        (PER_TASK / self.plane().max(1)).max(1)
    }
    fn index(&self, x: usize, y: usize, z: usize) -> usize {
        x + self.n[0] * (y + self.n[1] * z)
    }
    /// Indices of the -x, +x, -y, +y, -z, +z neighbours of cell i, clamped
    /// into the grid: callers skip out-of-grid ones by their weight (0).
    fn neighbours(&self, i: usize) -> [usize; 6] {
        let (nx, pl, last) = (self.n[0], self.plane(), self.cells() - 1);
        [
            i.saturating_sub(1),
            (i + 1).min(last),
            i.saturating_sub(nx),
            (i + nx).min(last),
            i.saturating_sub(pl),
            (i + pl).min(last),
        ]
    }
    /// Face `axis` at face coordinates (x, y, z).
    fn face(&self, axis: usize, c: [usize; 3]) -> usize {
        let mut d = self.n;
        d[axis] += 1;
        self.face_off[axis] + c[0] + d[0] * (c[1] + d[1] * c[2])
    }
}

/// One level's operator: per cell, the six neighbours' weights (0 where the
/// neighbour is solid, outside the grid or behind a closed face) and the
/// diagonal; rebuilt from the cell types every solve.
struct Level {
    d: Dims,
    open: Vec<f32>,
    kind: Vec<u8>,
    /// Per cell, the weights to its -x, -y, -z neighbours (the open share
    /// of that face where both cells are fluid, else 0); the +x, +y, +z
    /// weights are those of the cells above (the operator is symmetric).
    /// Half of six per cell: a sweep streams this array, and it was most of
    /// the bytes. Padded with a plane and a row of zeros past the last
    /// cell, so `i + plane` and `i + 1` can be read from every cell.
    w: Vec<[f32; 3]>,
    diag: Vec<f32>,
    /// Prolongation normalisation (mg_weights.wgsl); on all but the coarsest.
    inv_w: Vec<f32>,
    b: Vec<f32>,
    x: Vec<f32>,
    r: Vec<f32>,
    /// The z-planes [lo, hi) that hold a fluid cell: the solve's vector
    /// loops run over them only (the CG vectors are cleared over them at
    /// each solve's start), its stencil loops over `rows` within them.
    zr: [usize; 2],
    /// Per (y, z) row, the x range [from, to) that holds its fluid cells
    /// (empty where none): the loops walk these only. Every array of the
    /// level is zero outside them (what the loops would write there), kept
    /// so by clearing, at a build, the cells a row's range gives up.
    rows: Vec<[usize; 2]>,
}

/// A level's row ranges, borrowed apart from its arrays.
#[derive(Clone, Copy)]
struct Rows<'a>(&'a [[usize; 2]], usize);

impl Rows<'_> {
    /// The fluid x range of row y of plane z.
    #[inline(always)]
    fn row(&self, y: usize, z: usize) -> std::ops::Range<usize> {
        let [a, b] = self.0[y + self.1 * z];
        a..b
    }
}

/// A raw view of a slice that parallel loops write at disjoint indices (the
/// cells of one colour) while reading others (the other colour).
#[derive(Clone, Copy)]
struct Shared(*mut f32);
unsafe impl Send for Shared {}
unsafe impl Sync for Shared {}

impl Shared {
    /// A method, so that closures capture the whole (Send) wrapper.
    fn at(self, i: usize) -> *mut f32 {
        // SAFETY: callers index within the slice the pointer came from.
        unsafe { self.0.add(i) }
    }
}

impl Level {
    fn new(n: [usize; 3], open: Vec<f32>) -> Level {
        let d = Dims::new(n);
        let c = d.cells();
        Level {
            d,
            open,
            kind: vec![AIR; c],
            w: vec![[0.0; 3]; c + d.plane() + d.n[0] + 1],
            diag: vec![0.0; c],
            inv_w: Vec::new(),
            b: vec![0.0; c],
            x: vec![0.0; c],
            r: vec![0.0; c],
            zr: [0, n[2]],
            rows: vec![[0, n[0]]; n[1] * n[2]],
        }
    }

    /// The fluid planes and rows of `kind`. Every array of a level is zero
    /// outside its rows' ranges (every loop walks them only), so only the
    /// cells a range gives up are cleared, not the grid.
    fn set_range(&mut self) {
        let (nx, ny, nz) = (self.d.n[0], self.d.n[1], self.d.n[2]);
        let kind = &self.kind;
        let new_rows: Vec<[usize; 2]> = (0..ny * nz)
            .into_par_iter()
            .with_min_len(PER_TASK / nx.max(1) + 1)
            .map(|r| {
                let row = &kind[r * nx..(r + 1) * nx];
                match row.iter().position(|&k| k == FLUID) {
                    Some(lo) => [
                        lo,
                        nx - row.iter().rev().position(|&k| k == FLUID).unwrap_or(0),
                    ],
                    None => [0, 0],
                }
            })
            .collect();
        self.inv_w.resize(self.d.cells(), 0.0);
        let (old_rows, rows) = (&self.rows, &new_rows);
        let stale = |r: usize| {
            let ([a, b], [c, d]) = (old_rows[r], rows[r]);
            // old \ new: [a, min(b, c)) and [max(a, d), b), or all of old
            // where the new range is empty.
            if c >= d {
                [a..b, 0..0]
            } else {
                [a..b.min(c).max(a), a.max(d).min(b)..b]
            }
        };
        for v in [
            &mut self.b,
            &mut self.x,
            &mut self.r,
            &mut self.diag,
            &mut self.inv_w,
        ] {
            clear_rows(v, nx, ny * nz, &stale);
        }
        clear_rows(&mut self.w, nx, ny * nz, &stale);
        let lo = (0..nz).find(|&z| new_rows[z * ny..(z + 1) * ny].iter().any(|r| r[0] < r[1]));
        let lo = lo.unwrap_or(nz);
        let hi = (lo..nz)
            .rev()
            .find(|&z| new_rows[z * ny..(z + 1) * ny].iter().any(|r| r[0] < r[1]))
            .map_or(lo, |z| z + 1);
        self.zr = [lo, hi];
        self.rows = new_rows;
    }

    fn rows(&self) -> Rows<'_> {
        Rows(&self.rows, self.d.n[1])
    }

    /// The cells of the fluid planes, as an index range.
    fn span(&self) -> std::ops::Range<usize> {
        self.zr[0] * self.d.plane()..self.zr[1] * self.d.plane()
    }

    /// Neighbour weights and diagonals for the current `kind` (`ghost`:
    /// the ghost-fluid extra diagonal, finest level only).
    // k names the neighbour (its axis and side), not only a slot of w.
    #[allow(clippy::needless_range_loop)]
    fn build(&mut self, ghost: Option<&[f32]>) {
        let d = self.d;
        let (kind, open) = (&self.kind, &self.open);
        let rows = Rows(&self.rows, d.n[1]);
        let z0 = self.zr[0];
        let planes = self.zr[0] * d.plane()..self.zr[1] * d.plane();
        self.w[planes.clone()]
            .par_chunks_mut(d.plane())
            .zip(self.diag[planes].par_chunks_mut(d.plane()))
            .enumerate()
            .with_min_len(d.min_planes())
            .for_each(|(z, (w, diag))| {
                let z = z0 + z;
                for y in 0..d.n[1] {
                    for x in rows.row(y, z) {
                        let l = x + d.n[0] * y;
                        let i = l + d.plane() * z;
                        w[l] = [0.0; 3];
                        diag[l] = 0.0;
                        if kind[i] != FLUID {
                            continue;
                        }
                        let mut dg = ghost.map_or(0.0, |g| g[i]);
                        let c = [x, y, z];
                        for k in 0..6 {
                            let axis = k / 2;
                            let up = k & 1 == 1;
                            let mut f = c;
                            if up {
                                f[axis] += 1;
                            }
                            let inside = if up {
                                c[axis] + 1 < d.n[axis]
                            } else {
                                c[axis] > 0
                            };
                            if !inside {
                                continue;
                            }
                            let mut nc = c;
                            nc[axis] = if up { c[axis] + 1 } else { c[axis] - 1 };
                            let j = d.index(nc[0], nc[1], nc[2]);
                            let share = open[d.face(axis, f)];
                            if kind[j] == SOLID || share == 0.0 {
                                continue;
                            }
                            dg += share;
                            if kind[j] == FLUID && !up {
                                w[l][axis] = share;
                            }
                        }
                        diag[l] = dg;
                    }
                }
            });
    }

    #[inline(always)]
    fn weights(&self, i: usize) -> [f32; 6] {
        weights(&self.w, &self.d, i)
    }

    /// One colour of red-black Gauss-Seidel on A x = b; `from_zero`: the
    /// neighbours are taken as 0 and the other colour is cleared.
    fn sweep(&mut self, color: usize, from_zero: bool) {
        let d = self.d;
        let xs = Shared(self.x.as_mut_ptr());
        let (w, diag, b, kind) = (&self.w, &self.diag, &self.b, &self.kind);
        let rows = Rows(&self.rows, d.n[1]);
        let planes = self.zr[0]..self.zr[1];
        planes
            .into_par_iter()
            .with_min_len(d.min_planes())
            .for_each(|z| {
                for y in 0..d.n[1] {
                    // From zero the other colour is cleared too; else only this
                    // colour's cells are visited.
                    let span = rows.row(y, z);
                    let (first, step) = if from_zero {
                        (span.start, 1)
                    } else if (span.start + y + z) % 2 == color {
                        (span.start, 2)
                    } else {
                        (span.start + 1, 2)
                    };
                    for x in (first..span.end).step_by(step) {
                        let i = d.index(x, y, z);
                        let mine = (x + y + z) % 2 == color;
                        // SAFETY: this z-plane's cells of one colour are written
                        // by this task only; reads are of the other colour, which
                        // no task writes in this sweep (or, from zero, are not
                        // read at all).
                        unsafe {
                            if !mine {
                                if from_zero {
                                    *xs.at(i) = 0.0;
                                }
                                continue;
                            }
                            if kind[i] != FLUID || diag[i] <= 0.0 {
                                *xs.at(i) = 0.0;
                                continue;
                            }
                            let mut sum = b[i];
                            if !from_zero {
                                let nb = d.neighbours(i);
                                let w = weights(w, &d, i);
                                for k in 0..6 {
                                    if w[k] != 0.0 {
                                        sum += w[k] * *xs.at(nb[k]);
                                    }
                                }
                            }
                            *xs.at(i) = sum / diag[i];
                        }
                    }
                }
            });
    }

    /// (A v)_i at fluid cell i, as neighbour differences.
    #[inline(always)]
    fn apply_at(&self, v: &[f32], i: usize) -> f32 {
        let nb = self.d.neighbours(i);
        let w = self.weights(i);
        let mut wsum = 0.0;
        let mut acc = 0.0;
        for (k, &wk) in w.iter().enumerate() {
            if wk != 0.0 {
                wsum += wk;
                acc += wk * (v[i] - v[nb[k]]);
            }
        }
        // The rest of the diagonal (air faces, ghost) acts on v_i.
        acc + (self.diag[i] - wsum) * v[i]
    }

    /// Calls `f(i, &mut out[i])` for the cells of the fluid planes, one
    /// task per run of planes, and folds what it returns per plane with
    /// `fold` (from 0), giving each plane's result in plane order: a sum
    /// over them does not depend on the thread count.
    fn planes_fold(
        &self,
        out: &mut [f32],
        fold: impl Fn(f64, f64) -> f64 + Sync,
        f: impl Fn(usize, &mut f32) -> f64 + Sync,
    ) -> Vec<f64> {
        let z0 = self.zr[0];
        let (pl, nx) = (self.d.plane(), self.d.n[0]);
        let rows = self.rows();
        out[self.span()]
            .par_chunks_mut(pl)
            .enumerate()
            .with_min_len(self.d.min_planes())
            .map(|(z, o)| {
                let base = (z0 + z) * pl;
                let mut acc = 0.0;
                for y in 0..self.d.n[1] {
                    for x in rows.row(y, z0 + z) {
                        let l = x + nx * y;
                        acc = fold(acc, f(base + l, &mut o[l]));
                    }
                }
                acc
            })
            .collect()
    }

    /// out = A v over fluid cells (0 elsewhere); returns v . A v.
    fn apply_dot(&self, v: &[f32], out: &mut [f32]) -> f64 {
        self.planes_fold(
            out,
            |a, b| a + b,
            |i, o| {
                if self.kind[i] != FLUID {
                    *o = 0.0;
                    return 0.0;
                }
                *o = self.apply_at(v, i);
                *o as f64 * v[i] as f64
            },
        )
        .iter()
        .sum()
    }

    /// out = b - A v over fluid cells (0 elsewhere); returns max |out|.
    fn residual(&self, b: &[f32], v: &[f32], out: &mut [f32]) -> f64 {
        self.planes_fold(out, f64::max, |i, o| {
            *o = if self.kind[i] == FLUID {
                b[i] - self.apply_at(v, i)
            } else {
                0.0
            };
            o.abs() as f64
        })
        .into_iter()
        .fold(0.0, f64::max)
    }
}

/// Zeroes, in each of the first `rows` rows (of `nx` cells), the cells
/// `stale(row)` names.
fn clear_rows<T: Copy + Default + Send>(
    v: &mut [T],
    nx: usize,
    rows: usize,
    stale: &(impl Fn(usize) -> [std::ops::Range<usize>; 2] + Sync),
) {
    v[..rows * nx]
        .par_chunks_mut(nx)
        .enumerate()
        .with_min_len(PER_TASK / nx.max(1) + 1)
        .for_each(|(r, row)| {
            for span in stale(r) {
                row[span].fill(T::default());
            }
        });
}

/// The weights to the -x, +x, -y, +y, -z, +z neighbours of cell i (see
/// `Level::w`).
#[inline(always)]
fn weights(w: &[[f32; 3]], d: &Dims, i: usize) -> [f32; 6] {
    let (nx, pl) = (d.n[0], d.plane());
    let lo = w[i];
    [lo[0], w[i + 1][0], lo[1], w[i + nx][1], lo[2], w[i + pl][2]]
}

/// Coarse cell types: fluid if a child is, else air if a child is, else solid.
fn coarsen_kind(fine: &Level, coarse: &mut Level) {
    let (fd, cd) = (fine.d, coarse.d);
    coarse
        .kind
        .par_chunks_mut(cd.plane())
        .enumerate()
        .with_min_len(cd.min_planes())
        .for_each(|(z, k)| {
            for y in 0..cd.n[1] {
                for x in 0..cd.n[0] {
                    let (mut fluid, mut air) = (false, false);
                    for c in 0..8 {
                        let f = [2 * x + (c & 1), 2 * y + ((c >> 1) & 1), 2 * z + (c >> 2)];
                        if (0..3).any(|a| f[a] >= fd.n[a]) {
                            continue;
                        }
                        let t = fine.kind[fd.index(f[0], f[1], f[2])];
                        fluid |= t == FLUID;
                        air |= t == AIR;
                    }
                    k[x + cd.n[0] * y] = if fluid {
                        FLUID
                    } else if air {
                        AIR
                    } else {
                        SOLID
                    };
                }
            }
        });
}

/// Along one axis, the coarse cells a fine coordinate interpolates from:
/// its parent (weight 0.75) and the parent's neighbour on its side (0.25),
/// `None` past the grid.
#[inline(always)]
fn axis_parents(f: usize, n: usize) -> [Option<(usize, f32)>; 2] {
    let p = f / 2;
    let q = if f % 2 == 1 { p + 1 } else { p.wrapping_sub(1) };
    [Some((p, 0.75)), (q < n).then_some((q, 0.25))]
}

/// Calls `visit(j, w)` for the (up to) 8 coarse cells a fine cell
/// interpolates from, x fastest, with the trilinear weights multiplied x,
/// then y, then z.
#[inline(always)]
fn for_parents(f: [usize; 3], cd: &Dims, mut visit: impl FnMut(usize, f32)) {
    let [ax, ay, az] = [0, 1, 2].map(|a| axis_parents(f[a], cd.n[a]));
    for &(pz, wz) in az.iter().flatten() {
        for &(py, wy) in ay.iter().flatten() {
            let row = cd.n[0] * (py + cd.n[1] * pz);
            for &(px, wx) in ax.iter().flatten() {
                visit(row + px, wx * wy * wz);
            }
        }
    }
}

fn transfer_weights(fine: &mut Level, coarse: &Level) {
    let (fd, cd) = (fine.d, coarse.d);
    let kind = &fine.kind;
    let rows = Rows(&fine.rows, fd.n[1]);
    let (z0, span) = (fine.zr[0], fine.span());
    fine.inv_w[span]
        .par_chunks_mut(fd.plane())
        .enumerate()
        .with_min_len(fd.min_planes())
        .for_each(|(z, out)| {
            let z = z0 + z;
            for y in 0..fd.n[1] {
                for x in rows.row(y, z) {
                    let i = fd.index(x, y, z);
                    let l = i - z * fd.plane();
                    if kind[i] != FLUID {
                        out[l] = 0.0;
                        continue;
                    }
                    let mut s = 0.0f32;
                    for_parents([x, y, z], &cd, |j, w| {
                        if coarse.kind[j] != SOLID {
                            s += w;
                        }
                    });
                    out[l] = if s > 0.0 { 1.0 / s } else { 0.0 };
                }
            }
        });
}

/// b_coarse = P^T (inv_w r_fine) / 2 (mg_restrict.wgsl).
// dx, dy, dz are offsets on the fine grid as well as weight slots.
#[allow(clippy::needless_range_loop)]
fn restrict(fine: &Level, coarse: &mut Level) {
    let (fd, cd) = (fine.d, coarse.d);
    let wt = [0.25f32, 0.75, 0.75, 0.25];
    let kind = &coarse.kind;
    let rows = Rows(&coarse.rows, cd.n[1]);
    let (z0, span) = (coarse.zr[0], coarse.span());
    coarse.b[span]
        .par_chunks_mut(cd.plane())
        .enumerate()
        .with_min_len(cd.min_planes())
        .for_each(|(z, out)| {
            let z = z0 + z;
            for y in 0..cd.n[1] {
                for x in rows.row(y, z) {
                    let l = x + cd.n[0] * y;
                    if kind[l + z * cd.plane()] != FLUID {
                        out[l] = 0.0;
                        continue;
                    }
                    // The fine cells 2c - 1 .. 2c + 2 along each axis that
                    // lie in the grid.
                    let span = |c: usize, n: usize| (2 * c).saturating_sub(1)..(2 * c + 3).min(n);
                    let (sx, sy, sz) = (span(x, fd.n[0]), span(y, fd.n[1]), span(z, fd.n[2]));
                    let mut sum = 0.0f32;
                    for fz in sz {
                        let wz = wt[fz + 1 - 2 * z];
                        for fy in sy.clone() {
                            let wy = wt[fy + 1 - 2 * y];
                            let first = fd.index(0, fy, fz);
                            let mut row = 0.0f32;
                            for fx in sx.clone() {
                                let j = first + fx;
                                row += wt[fx + 1 - 2 * x] * fine.r[j] * fine.inv_w[j];
                            }
                            sum += wz * wy * row;
                        }
                    }
                    out[l] = 0.5 * sum;
                }
            }
        });
}

/// x_fine += inv_w P x_coarse over fluid coarse cells (mg_prolong.wgsl).
fn prolong(coarse: &Level, fine: &mut Level) {
    let (fd, cd) = (fine.d, coarse.d);
    let (kind, inv_w) = (&fine.kind, &fine.inv_w);
    let rows = Rows(&fine.rows, fd.n[1]);
    let (z0, span) = (fine.zr[0], fine.span());
    fine.x[span]
        .par_chunks_mut(fd.plane())
        .enumerate()
        .with_min_len(fd.min_planes())
        .for_each(|(z, out)| {
            let z = z0 + z;
            for y in 0..fd.n[1] {
                for x in rows.row(y, z) {
                    let i = fd.index(x, y, z);
                    if kind[i] != FLUID {
                        continue;
                    }
                    let mut s = 0.0f32;
                    for_parents([x, y, z], &cd, |j, w| {
                        if coarse.kind[j] == FLUID {
                            s += w * coarse.x[j];
                        }
                    });
                    out[i - z * fd.plane()] += inv_w[i] * s;
                }
            }
        });
}

fn dot(a: &[f32], b: &[f32]) -> f64 {
    let parts: Vec<f64> = a
        .par_chunks(CHUNK)
        .zip(b.par_chunks(CHUNK))
        .map(|(a, b)| a.iter().zip(b).map(|(&x, &y)| x as f64 * y as f64).sum())
        .collect();
    parts.iter().sum()
}

/// A native MGPCG solver for one grid (its face shares fixed; cell types,
/// ghost diagonal and right-hand side given per solve).
pub struct NativeMgpcg {
    levels: Vec<Level>,
    p: Vec<f32>,
    ap: Vec<f32>,
    r: Vec<f32>,
    z: Vec<f32>,
    /// The true residual b - A q of the last check.
    tr: Vec<f32>,
    /// The cell types and ghost diagonal the levels were built for: a
    /// substep's two solves share them, and the second reuses the build.
    built: Option<(Vec<u32>, Vec<f32>)>,
    /// The finest level's fluid planes at the last setup.
    cg_planes: [usize; 2],
}

impl NativeMgpcg {
    /// `face_open`: the open share of every face (`SolidField::face_open`
    /// layout: u, then v, then w faces), 1 where no obstacle cuts it.
    pub fn new(dims: [u32; 3], face_open: &[f32]) -> NativeMgpcg {
        let mut n = dims.map(|v| v as usize);
        let mut open = face_open.to_vec();
        let mut levels = vec![Level::new(n, open.clone())];
        while levels.len() < 12 && n.iter().all(|&v| v > COARSEST_SIDE) {
            let c = n.map(|v| v.div_ceil(2));
            open = crate::collision::cut::coarsen_open(n, &open, c);
            levels.push(Level::new(c, open.clone()));
            n = c;
        }
        let cells = levels[0].d.cells();
        NativeMgpcg {
            levels,
            p: vec![0.0; cells],
            ap: vec![0.0; cells],
            r: vec![0.0; cells],
            z: vec![0.0; cells],
            tr: vec![0.0; cells],
            built: None,
            cg_planes: [0, 0],
        }
    }

    pub fn level_count(&self) -> usize {
        self.levels.len()
    }

    fn setup(&mut self, types: &[u32], ghost: &[f32]) {
        let same = |(t, g): &(Vec<u32>, Vec<f32>)| {
            t[..] == *types && g.iter().zip(ghost).all(|(a, b)| a.to_bits() == b.to_bits())
        };
        if !self.built.as_ref().is_some_and(same) {
            self.build_levels(types, ghost);
            let (mut t, mut g) = self.built.take().unwrap_or_default();
            t.clear();
            t.extend_from_slice(types);
            g.clear();
            g.extend_from_slice(ghost);
            self.built = Some((t, g));
        }
        // The CG vectors are zero outside the fluid planes of the solve that
        // wrote them: clear those and the current ones.
        let pl = self.levels[0].d.plane();
        let now = self.levels[0].zr;
        let planes = self.cg_planes[0].min(now[0])..self.cg_planes[1].max(now[1]);
        for v in [
            &mut self.p,
            &mut self.ap,
            &mut self.r,
            &mut self.z,
            &mut self.tr,
        ] {
            v[planes.start * pl..planes.end * pl]
                .par_iter_mut()
                .with_min_len(PER_TASK)
                .for_each(|e| *e = 0.0);
        }
        self.cg_planes = now;
    }

    /// The levels' operators, transfers and fluid planes for these types.
    fn build_levels(&mut self, types: &[u32], ghost: &[f32]) {
        self.levels[0]
            .kind
            .par_iter_mut()
            .with_min_len(PER_TASK)
            .zip(types)
            .for_each(|(k, &t)| *k = cell_kind(t));
        for l in 1..self.levels.len() {
            let (fine, coarse) = self.levels.split_at_mut(l);
            coarsen_kind(&fine[l - 1], &mut coarse[0]);
        }
        // Every loop below, and every loop of a solve, runs over the fluid
        // planes only.
        for l in self.levels.iter_mut() {
            l.set_range();
        }
        self.levels[0].build(Some(ghost));
        for l in 1..self.levels.len() {
            self.levels[l].build(None);
        }
        for l in 0..self.levels.len() - 1 {
            let (fine, coarse) = self.levels.split_at_mut(l + 1);
            transfer_weights(&mut fine[l], &coarse[0]);
        }
    }

    /// z = M r: one V-cycle from zero.
    fn vcycle(&mut self) {
        let last = self.levels.len() - 1;
        std::mem::swap(&mut self.levels[0].b, &mut self.r);
        for l in 0..last {
            let lv = &mut self.levels[l];
            lv.sweep(0, true);
            lv.sweep(1, false);
            for _ in 1..SMOOTH_PAIRS {
                lv.sweep(0, false);
                lv.sweep(1, false);
            }
            let mut res = std::mem::take(&mut lv.r);
            res.resize(lv.d.cells(), 0.0);
            lv.residual(&lv.b, &lv.x, &mut res);
            lv.r = res;
            let (fine, coarse) = self.levels.split_at_mut(l + 1);
            restrict(&fine[l], &mut coarse[0]);
        }
        let c = &mut self.levels[last];
        c.sweep(0, true);
        c.sweep(1, false);
        for _ in 1..COARSEST_PAIRS {
            c.sweep(0, false);
            c.sweep(1, false);
        }
        for _ in 0..COARSEST_PAIRS {
            c.sweep(1, false);
            c.sweep(0, false);
        }
        for l in (0..last).rev() {
            let (fine, coarse) = self.levels.split_at_mut(l + 1);
            prolong(&coarse[0], &mut fine[l]);
            for _ in 0..SMOOTH_PAIRS {
                fine[l].sweep(1, false);
                fine[l].sweep(0, false);
            }
        }
        std::mem::swap(&mut self.levels[0].b, &mut self.r);
        std::mem::swap(&mut self.levels[0].x, &mut self.z);
    }

    /// max|b - A q| / `bmax` over fluid cells, with `tr` = b - A q.
    fn true_residual(&mut self, b: &[f32], q: &[f32], bmax: f64) -> f64 {
        let mut tr = std::mem::take(&mut self.tr);
        tr.resize(b.len(), 0.0);
        let rmax = self.levels[0].residual(b, q, &mut tr);
        self.tr = tr;
        if bmax > 0.0 {
            rmax / bmax
        } else {
            0.0
        }
    }

    /// Brings `q` (warm start) to A q = b within `tolerance` (relative
    /// residual, as the GPU solvers report it) or `max_iterations`.
    pub fn solve(
        &mut self,
        types: &[u32],
        ghost: &[f32],
        b: &[f32],
        q: &mut [f32],
        tolerance: f64,
        max_iterations: u32,
    ) -> SolveReport {
        self.setup(types, ghost);
        q.par_iter_mut()
            .with_min_len(PER_TASK)
            .zip(&self.levels[0].kind)
            .for_each(|(qi, &k)| {
                if k != FLUID {
                    *qi = 0.0;
                }
            });
        let kind = &self.levels[0].kind;
        let span = self.levels[0].span();
        let bmax = b[span.clone()]
            .par_iter()
            .with_min_len(PER_TASK)
            .zip(&kind[span.clone()])
            .map(|(&b, &k)| if k == FLUID { b.abs() } else { 0.0 })
            .reduce(|| 0.0, f32::max) as f64;
        let mut rel = self.true_residual(b, q, bmax);
        // r and tr are zero outside the fluid planes.
        self.r[span.clone()].copy_from_slice(&self.tr[span]);
        let (mut iterations, mut best, mut stalled) = (0u32, rel, 0u32);
        let mut rz_old = 0.0;
        let mut restart = true;
        while rel > tolerance && iterations < max_iterations && rel.is_finite() {
            self.vcycle();
            let span = self.levels[0].span();
            let rz = dot(&self.r[span.clone()], &self.z[span.clone()]);
            let beta = if restart || rz_old == 0.0 {
                0.0
            } else {
                rz / rz_old
            };
            restart = false;
            self.p[span.clone()]
                .par_iter_mut()
                .with_min_len(PER_TASK)
                .zip(&self.z[span.clone()])
                .for_each(|(p, &z)| *p = z + beta as f32 * *p);
            let mut ap = std::mem::take(&mut self.ap);
            let pap = self.levels[0].apply_dot(&self.p, &mut ap);
            self.ap = ap;
            if pap <= 0.0 {
                break;
            }
            let alpha = (rz / pap) as f32;
            q[span.clone()]
                .par_iter_mut()
                .with_min_len(PER_TASK)
                .zip(self.r[span.clone()].par_iter_mut())
                .zip(&self.p[span.clone()])
                .zip(&self.ap[span])
                .for_each(|(((q, r), &p), &ap)| {
                    *q += alpha * p;
                    *r -= alpha * ap;
                });
            rz_old = rz;
            iterations += 1;
            // The true residual (one operator pass, cheap on the host).
            rel = self.true_residual(b, q, bmax);
            if rel < 0.7 * best {
                (best, stalled) = (rel, 0);
            } else {
                stalled += 1;
            }
            if stalled >= STALL {
                break;
            }
            if stalled > 0 && stalled % RESTART == 0 {
                // In f32 the updated r drifts from b - A q: restart from it.
                let span = self.levels[0].span();
                self.r[span.clone()].copy_from_slice(&self.tr[span]);
                restart = true;
            }
        }
        SolveReport {
            iterations,
            residual: rel,
        }
    }
}
