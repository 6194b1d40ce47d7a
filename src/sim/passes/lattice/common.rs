//! common.wgsl in native code: the grid's indexing, the MAC layout, the
//! trilinear stencils (`Tri`), written as the WGSL writes them (same
//! operations in the same order), so that a native pass computes what its
//! shader computes up to the compiler's rounding. The helper files beside
//! it: `splat`, `distance`, `surface`; `lanes` is the SSE2 schedule of the
//! stencils.

use crate::sim::params::Params;

pub use crate::sim::contract::cell::{AIR, FLUID, OPEN, SOLID, SPRAY};
pub use crate::sim::contract::{FLUID_MIN_DENSITY, THETA_MAX, THETA_MIN};

/// Cells per rayon task: small passes stay on few threads.
pub const MIN_LEN: usize = 4096;

pub type I3 = [i32; 3];
pub type V3 = [f32; 3];

#[inline]
pub fn is_air(t: u32) -> bool {
    t == AIR || t == SPRAY
}

#[inline]
pub fn unit(axis: usize) -> I3 {
    let mut e = [0; 3];
    e[axis] = 1;
    e
}

#[inline]
pub fn add(a: I3, b: I3) -> I3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

#[inline]
pub fn sub(a: I3, b: I3) -> I3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline]
pub fn scaled(a: I3, s: i32) -> I3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

#[inline]
pub fn length(v: V3) -> f32 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

#[inline]
pub fn dot(a: V3, b: V3) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Corner `k` (0..7) of a trilinear stencil.
#[inline]
pub fn corner(k: u32) -> I3 {
    [(k & 1) as i32, ((k >> 1) & 1) as i32, ((k >> 2) & 1) as i32]
}

#[inline]
pub fn corner_weight(k: u32, fr: V3) -> f32 {
    let o = corner(k);
    let w = |a: usize| if o[a] == 0 { 1.0 - fr[a] } else { fr[a] };
    w(0) * w(1) * w(2)
}

/// 2^23: every f32 at or beyond it is an integer.
const INTEGRAL: f32 = 8_388_608.0;

/// WGSL's `round` (ties to even). Why not `f32::round_ties_even`: on the
/// x86-64 baseline (no SSE4.1, so that caches and binaries move between
/// machines) it and `floor` are library calls, and they were most of the
/// P2G's time; adding and removing 2^23 rounds to even in the FPU's mode.
#[inline]
pub fn round(x: f32) -> f32 {
    if x.abs() >= INTEGRAL || x.is_nan() {
        x
    } else if x >= 0.0 {
        (x + INTEGRAL) - INTEGRAL
    } else {
        (x - INTEGRAL) + INTEGRAL
    }
}

/// WGSL's `i32(floor(x))` for |x| < 2^31, branch-free: truncation
/// (`cvttss2si`), one down where that rounded up. The stencils call it a
/// dozen times per particle and the library `floor` (no SSE4.1 in the
/// baseline) or a saturating `as` were a tenth of the bake. NaN and
/// |x| >= 2^31 give i32::MIN, which every caller clamps or rejects as
/// outside the grid.
#[inline(always)]
pub fn floor_i32(x: f32) -> i32 {
    #[cfg(target_arch = "x86_64")]
    let t = trunc_i32(x);
    #[cfg(not(target_arch = "x86_64"))]
    let t = if x.is_nan() { i32::MIN } else { x as i32 };
    t - i32::from(t as f32 > x)
}

/// A lattice coordinate split into its lower corner and the fractions
/// toward the next (unclamped: callers test the corners against the grid).
#[inline(always)]
pub fn split(g: V3) -> (I3, V3) {
    let base = [floor_i32(g[0]), floor_i32(g[1]), floor_i32(g[2])];
    let fr = [
        g[0] - base[0] as f32,
        g[1] - base[1] as f32,
        g[2] - base[2] as f32,
    ];
    (base, fr)
}

/// One lattice coordinate clamped into a grid `n` points long, split into
/// its lower point (at most n - 2) and the fraction toward the next. The
/// clamp leaves g >= 0 (a NaN becomes 0), where truncation is the floor.
#[inline(always)]
fn clamped_split(g: f32, n: i32) -> (i32, f32) {
    let ga = clampf(g, 0.0, n as f32 - 1.0);
    let b = trunc_i32(ga).min(n - 2);
    (b, ga - b as f32)
}

/// `x as i32` for x in i32's range (truncation), without Rust's saturation
/// and NaN tests: one `cvttss2si` on x86-64.
#[inline(always)]
fn trunc_i32(x: f32) -> i32 {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: SSE is part of the x86-64 baseline; no memory is touched.
    #[allow(unused_unsafe)]
    unsafe {
        use std::arch::x86_64::{_mm_cvttss_si32, _mm_set_ss};
        _mm_cvttss_si32(_mm_set_ss(x))
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        x as i32
    }
}

/// WGSL's `clamp(x, lo, hi)`.
#[inline]
pub fn clampf(x: f32, lo: f32, hi: f32) -> f32 {
    x.max(lo).min(hi)
}

/// A trilinear stencil resolved to array indices: the lower corner, the
/// strides along x, y, z and the weights per axis. `weight(k)` multiplies
/// as `corner_weight` does, and `sample` sums the corners in its order.
#[derive(Debug, Clone, Copy)]
pub struct Tri {
    pub i0: usize,
    pub s: [usize; 3],
    pub w: [[f32; 2]; 3],
}

impl Tri {
    #[inline]
    pub fn new(i0: usize, s: [usize; 3], fr: V3) -> Tri {
        Tri {
            i0,
            s,
            w: [
                [1.0 - fr[0], fr[0]],
                [1.0 - fr[1], fr[1]],
                [1.0 - fr[2], fr[2]],
            ],
        }
    }

    #[inline]
    pub fn index(&self, k: u32) -> usize {
        let o = corner(k);
        self.i0 + o[0] as usize * self.s[0] + o[1] as usize * self.s[1] + o[2] as usize * self.s[2]
    }

    #[inline]
    pub fn weight(&self, k: u32) -> f32 {
        let o = corner(k);
        self.w[0][o[0] as usize] * self.w[1][o[1] as usize] * self.w[2][o[2] as usize]
    }

    /// Sums the corners in `index`/`weight`'s order (x fastest), each
    /// weight multiplied as `weight` does, with one bounds check.
    #[inline(always)]
    pub fn sample(&self, v: &[f32]) -> f32 {
        let mut s = 0.0;
        self.corners(v.len(), |w, i| {
            // SAFETY: `corners` checked i < v.len().
            s += w * unsafe { *v.get_unchecked(i) };
        });
        s
    }
}

impl Tri {
    /// Calls `f(weight, index)` for the 8 corners in `sample`'s order, the
    /// indices checked against `len` once.
    #[inline(always)]
    fn corners(&self, len: usize, mut f: impl FnMut(f32, usize)) {
        let [sx, sy, sz] = self.s;
        assert!(self.i0 + sx + sy + sz < len, "stencil past the field");
        for (oz, &wz) in self.w[2].iter().enumerate() {
            for (oy, &wy) in self.w[1].iter().enumerate() {
                let row = self.i0 + oy * sy + oz * sz;
                for (ox, &wx) in self.w[0].iter().enumerate() {
                    f(wx * wy * wz, row + ox * sx);
                }
            }
        }
    }

    /// (sample of a, of b, of c) over one stencil, each summed as `sample`.
    #[inline(always)]
    pub fn sample_three(&self, a: &[f32], b: &[f32], c: &[f32]) -> [f32; 3] {
        assert!(a.len() == b.len() && b.len() == c.len());
        let mut s = [0.0f32; 3];
        self.corners(a.len(), |w, i| {
            // SAFETY: `corners` checked i < a.len() == b.len() == c.len().
            let v = unsafe {
                [
                    *a.get_unchecked(i),
                    *b.get_unchecked(i),
                    *c.get_unchecked(i),
                ]
            };
            s[0] += w * v[0];
            s[1] += w * v[1];
            s[2] += w * v[2];
        });
        s
    }
}

/// The uniform's grid, with the indexing helpers every kernel uses.
#[derive(Debug, Clone, Copy)]
pub struct Lattice {
    pub p: Params,
    pub(super) d: I3,
}

impl Lattice {
    #[inline]
    pub fn new(p: Params) -> Lattice {
        Lattice {
            p,
            d: [p.dims[0] as i32, p.dims[1] as i32, p.dims[2] as i32],
        }
    }

    #[inline]
    pub fn dims(&self) -> I3 {
        self.d
    }

    #[inline]
    pub fn cell_count(&self) -> usize {
        self.p.face_off[3] as usize
    }

    #[inline]
    pub fn face_count(&self) -> usize {
        self.p.face_off[2] as usize
    }

    #[inline]
    pub fn cell_index(&self, c: I3) -> usize {
        (c[0] + self.d[0] * (c[1] + self.d[1] * c[2])) as usize
    }

    #[inline]
    pub fn cell_inside(&self, c: I3) -> bool {
        (0..3).all(|a| c[a] >= 0 && c[a] < self.d[a])
    }

    #[inline]
    pub fn cell_decode(&self, i: usize) -> I3 {
        let (nx, ny) = (self.d[0] as usize, self.d[1] as usize);
        [
            (i % nx) as i32,
            ((i / nx) % ny) as i32,
            (i / (nx * ny)) as i32,
        ]
    }

    #[inline]
    pub fn face_dims(&self, axis: usize) -> I3 {
        let mut d = self.d;
        d[axis] += 1;
        d
    }

    #[inline]
    pub fn face_offset(&self, axis: usize) -> usize {
        match axis {
            0 => 0,
            1 => self.p.face_off[0] as usize,
            _ => self.p.face_off[1] as usize,
        }
    }

    #[inline]
    pub fn face_index(&self, axis: usize, c: I3) -> usize {
        let d = self.face_dims(axis);
        self.face_offset(axis) + (c[0] + d[0] * (c[1] + d[1] * c[2])) as usize
    }

    #[inline]
    pub fn face_inside(&self, axis: usize, c: I3) -> bool {
        let d = self.face_dims(axis);
        (0..3).all(|a| c[a] >= 0 && c[a] < d[a])
    }

    #[inline]
    pub fn face_axis(&self, f: usize) -> usize {
        if f < self.p.face_off[0] as usize {
            0
        } else if f < self.p.face_off[1] as usize {
            1
        } else {
            2
        }
    }

    #[inline]
    pub fn face_decode(&self, axis: usize, f: usize) -> I3 {
        let l = f - self.face_offset(axis);
        let d = self.face_dims(axis);
        let (dx, dy) = (d[0] as usize, d[1] as usize);
        [
            (l % dx) as i32,
            ((l / dx) % dy) as i32,
            (l / (dx * dy)) as i32,
        ]
    }

    /// The k-th (0..5) face neighbour of c: -x, +x, -y, +y, -z, +z.
    #[inline]
    pub fn neighbour(c: I3, k: u32) -> I3 {
        add(c, scaled(unit((k / 2) as usize), 2 * (k & 1) as i32 - 1))
    }

    #[inline]
    pub fn neighbour_cell(&self, c: I3, k: u32) -> Option<usize> {
        let n = Self::neighbour(c, k);
        self.cell_inside(n).then(|| self.cell_index(n))
    }

    #[inline]
    pub fn face_on_boundary(&self, axis: usize, c: I3) -> bool {
        c[axis] == 0 || c[axis] == self.d[axis]
    }

    #[inline]
    pub fn neighbour_face(&self, c: I3, k: u32) -> usize {
        let axis = (k / 2) as usize;
        self.face_index(axis, add(c, scaled(unit(axis), (k & 1) as i32)))
    }

    #[inline]
    pub fn domain_face_open(&self, axis: usize, side: u32) -> bool {
        self.p.open_faces & (1 << (2 * axis as u32 + side)) != 0
    }

    /// Whether c, outside the grid, lies just across an open face.
    #[inline]
    pub fn beyond_open(&self, c: I3) -> bool {
        let mut axis = 3;
        let mut side = 0;
        for a in 0..3 {
            if c[a] < 0 || c[a] >= self.d[a] {
                if axis != 3 {
                    return false;
                }
                axis = a;
                side = u32::from(c[a] >= self.d[a]);
            }
        }
        axis != 3 && self.domain_face_open(axis, side)
    }

    /// Calls `f(axis, c, face, &mut a[face], &mut b[face])` for every face,
    /// in parallel over the rows of each face grid: the coordinates come
    /// from the row, not from decoding each index (integer division was
    /// most of a per-face pass's time). A face row for which
    /// `live(axis, y, z)` is false is handed whole to
    /// `dead(axis, [0, y, z], first face, a, b)` instead (a pass whose
    /// result there is known, or cheaper to find, without its per-face
    /// work).
    #[inline]
    pub fn for_faces_where<A: Send, B: Send>(
        &self,
        a: &mut [A],
        b: &mut [B],
        live: impl Fn(usize, usize, usize) -> bool + Sync,
        dead: impl Fn(usize, I3, usize, &mut [A], &mut [B]) + Sync,
        f: impl Fn(usize, I3, usize, &mut A, &mut B) + Sync,
    ) {
        use rayon::prelude::*;
        let (mut ra, mut rb) = (a, b);
        for axis in 0..3 {
            let d = self.face_dims(axis);
            let (dx, dy) = (d[0] as usize, d[1] as usize);
            let n = dx * dy * d[2] as usize;
            let off = self.face_offset(axis);
            let (ga, ta) = std::mem::take(&mut ra).split_at_mut(n);
            let (gb, tb) = std::mem::take(&mut rb).split_at_mut(n);
            (ra, rb) = (ta, tb);
            ga.par_chunks_mut(dx)
                .zip(gb.par_chunks_mut(dx))
                .enumerate()
                .with_min_len(64)
                .for_each(|(r, (row_a, row_b))| {
                    let (y, z) = (r % dy, r / dy);
                    let first = off + r * dx;
                    if !live(axis, y, z) {
                        dead(axis, [0, y as i32, z as i32], first, row_a, row_b);
                        return;
                    }
                    for (x, (ea, eb)) in row_a.iter_mut().zip(row_b.iter_mut()).enumerate() {
                        f(axis, [x as i32, y as i32, z as i32], first + x, ea, eb);
                    }
                });
        }
    }

    /// Per (y, z) row of cells, whether it holds a cell whose type `is`.
    pub fn rows_holding(&self, cell_type: &[u32], is: impl Fn(u32) -> bool + Sync) -> Vec<bool> {
        use rayon::prelude::*;
        cell_type
            .par_chunks(self.d[0] as usize)
            .with_min_len(64)
            .map(|row| row.iter().any(|&t| is(t)))
            .collect()
    }

    /// Whether a cell row beside face row (y, z) of grid `axis` is set in
    /// `rows` (`rows_holding`): the faces of the row lie between those
    /// cells.
    #[inline]
    pub fn face_row_beside(&self, rows: &[bool], axis: usize, y: usize, z: usize) -> bool {
        let (ny, nz) = (self.d[1] as usize, self.d[2] as usize);
        let at = |y: usize, z: usize| y < ny && z < nz && rows[y + ny * z];
        match axis {
            0 => at(y, z),
            1 => at(y, z) || (y > 0 && at(y - 1, z)),
            _ => at(y, z) || (z > 0 && at(y, z - 1)),
        }
    }

    #[inline]
    pub fn cell_lattice(&self, x: V3) -> V3 {
        let o = self.p.origin;
        let ih = self.p.inv_h;
        [
            (x[0] - o[0]) * ih - 0.5,
            (x[1] - o[1]) * ih - 0.5,
            (x[2] - o[2]) * ih - 0.5,
        ]
    }

    #[inline]
    pub fn face_lattice(&self, axis: usize, x: V3) -> V3 {
        let mut g = self.cell_lattice(x);
        g[axis] += 0.5;
        g
    }

    #[inline]
    pub fn cell_of(&self, x: V3) -> I3 {
        let o = self.p.origin;
        let ih = self.p.inv_h;
        let c = |a: usize| floor_i32((x[a] - o[a]) * ih).clamp(0, self.d[a] - 1);
        [c(0), c(1), c(2)]
    }

    /// Lower corner and fractions of face grid `axis`'s stencil at x,
    /// clamped into the grid.
    #[inline]
    pub fn face_stencil(&self, axis: usize, x: V3) -> (I3, V3) {
        let d = self.face_dims(axis);
        let g = self.face_lattice(axis, x);
        let mut base = [0; 3];
        let mut fr = [0.0; 3];
        for a in 0..3 {
            (base[a], fr[a]) = clamped_split(g[a], d[a]);
        }
        (base, fr)
    }

    /// The three face grids' stencils at x (`face_tri` of axes 0, 1, 2).
    /// Along each dimension a face grid reads either the face lattice (its
    /// own axis) or the cell lattice (the other two), so the three share
    /// six clamped splits instead of taking nine; same stencils to the bit.
    #[inline]
    pub fn face_tris(&self, x: V3) -> [Tri; 3] {
        let gc = self.cell_lattice(x);
        let mut cell = [(0, 0.0); 3];
        let mut face = [(0, 0.0); 3];
        for a in 0..3 {
            cell[a] = clamped_split(gc[a], self.d[a]);
            face[a] = clamped_split(gc[a] + 0.5, self.d[a] + 1);
        }
        [0, 1, 2].map(|k| {
            let pick = |a: usize| if a == k { face[a] } else { cell[a] };
            let [(bx, fx), (by, fy), (bz, fz)] = [pick(0), pick(1), pick(2)];
            let d = self.face_dims(k);
            let (dx, dy) = (d[0] as usize, d[1] as usize);
            Tri::new(
                self.face_index(k, [bx, by, bz]),
                [1, dx, dx * dy],
                [fx, fy, fz],
            )
        })
    }

    /// `face_stencil` resolved to indices into the face array.
    #[inline]
    pub fn face_tri(&self, axis: usize, x: V3) -> Tri {
        let (base, fr) = self.face_stencil(axis, x);
        let d = self.face_dims(axis);
        let (dx, dy) = (d[0] as usize, d[1] as usize);
        Tri::new(self.face_index(axis, base), [1, dx, dx * dy], fr)
    }

    /// Trilinear sample of face grid `axis` of `faces` at x.
    #[inline]
    pub fn sample_faces(&self, faces: &[f32], axis: usize, x: V3) -> f32 {
        self.face_tri(axis, x).sample(faces)
    }

    #[inline]
    pub fn density_ratio(&self, raw: i32) -> f32 {
        raw as f32 / (self.p.fixed_scale * self.p.rest_density)
    }

    #[inline]
    pub fn surface_theta(&self, rf: f32, ra: f32) -> f32 {
        let pf = 0.5 - rf;
        let pa = 0.5 - ra;
        if self.p.ghost_fluid == 0.0 || pf >= 0.0 {
            return 1.0;
        }
        if pa <= 0.0 {
            if pa <= pf {
                return 1.0;
            }
            return (pf / (pf - pa)).min(THETA_MAX);
        }
        clampf(pf / (pf - pa), THETA_MIN, 1.0)
    }
}

/// A lattice of `n` cells of side `h` from `origin`, the other parameters
/// zero, for the native passes' unit tests.
#[cfg(test)]
pub(crate) fn test_lattice(n: [u32; 3], h: f32, origin: [f32; 3]) -> Lattice {
    use crate::sim::params::{face_counts, Params};
    let mut p: Params = bytemuck::Zeroable::zeroed();
    let [nu, nv, nw] = face_counts(n);
    p.dims = [n[0], n[1], n[2], 0];
    p.face_off = [nu, nu + nv, nu + nv + nw, n[0] * n[1] * n[2]];
    (p.h, p.inv_h) = (h, 1.0 / h);
    p.origin = [origin[0], origin[1], origin[2], 0.0];
    Lattice::new(p)
}
