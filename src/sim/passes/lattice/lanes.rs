//! The three face grids' stencils of one point sampled side by side, one
//! SSE2 lane per axis (x86-64 baseline): each lane multiplies and adds in
//! `Tri::sample_three`'s order, with the same products
//! ((wx wy) wz per corner, no fused multiply-add), so every sample is the
//! scalar one to the bit. Why: the advection's stencils were ~a third of
//! its pass, the pass ~30% of a res-64 substep; in lanes the weights and
//! sums take a third of the instructions.

use super::Tri;
use std::arch::x86_64::*;

/// Per-axis weights of corner offset o along each dimension (lane 3 zero).
#[inline(always)]
fn weights(t: &[Tri; 3], dim: usize, o: usize) -> __m128 {
    // SAFETY: SSE2 is part of the x86-64 baseline.
    unsafe { _mm_setr_ps(t[0].w[dim][o], t[1].w[dim][o], t[2].w[dim][o], 0.0) }
}

/// Calls `f(weights, [index of axis 0, 1, 2])` for the 8 corners in
/// `Tri::corners`' order, the indices checked against `len` once.
#[inline(always)]
fn corners(t: &[Tri; 3], len: usize, mut f: impl FnMut(__m128, [usize; 3])) {
    for tri in t {
        let [sx, sy, sz] = tri.s;
        assert!(sx == 1, "face stencils step 1 along x");
        assert!(tri.i0 + sx + sy + sz < len, "stencil past the field");
    }
    let wx = [weights(t, 0, 0), weights(t, 0, 1)];
    let wy = [weights(t, 1, 0), weights(t, 1, 1)];
    let wz = [weights(t, 2, 0), weights(t, 2, 1)];
    for (oz, &wz) in wz.iter().enumerate() {
        for (oy, &wy) in wy.iter().enumerate() {
            let row = [0, 1, 2].map(|a| t[a].i0 + oy * t[a].s[1] + oz * t[a].s[2]);
            for (ox, &wx) in wx.iter().enumerate() {
                // SAFETY: SSE2 is part of the x86-64 baseline.
                let w = unsafe { _mm_mul_ps(_mm_mul_ps(wx, wy), wz) };
                f(w, row.map(|r| r + ox));
            }
        }
    }
}

/// The three axes' values of `v` at `i` (lane 3 zero).
///
/// # Safety
/// Each index must be in `v`.
#[inline(always)]
unsafe fn gather(v: &[f32], i: [usize; 3]) -> __m128 {
    _mm_setr_ps(
        *v.get_unchecked(i[0]),
        *v.get_unchecked(i[1]),
        *v.get_unchecked(i[2]),
        0.0,
    )
}

fn lanes3(v: __m128) -> [f32; 3] {
    let mut out = [0.0f32; 4];
    // SAFETY: out has room for four lanes.
    unsafe { _mm_storeu_ps(out.as_mut_ptr(), v) };
    [out[0], out[1], out[2]]
}

/// `[t[k].sample_three(a, b, c) for k]`, as ([a per axis], [b], [c]).
#[inline(always)]
pub fn sample_three(t: &[Tri; 3], a: &[f32], b: &[f32], c: &[f32]) -> [[f32; 3]; 3] {
    assert!(a.len() == b.len() && b.len() == c.len());
    // SAFETY: SSE2 is part of the x86-64 baseline; `corners` checked
    // every index against a.len() == b.len() == c.len().
    unsafe {
        let (mut sa, mut sb, mut sc) = (_mm_setzero_ps(), _mm_setzero_ps(), _mm_setzero_ps());
        corners(t, a.len(), |w, i| {
            sa = _mm_add_ps(sa, _mm_mul_ps(w, gather(a, i)));
            sb = _mm_add_ps(sb, _mm_mul_ps(w, gather(b, i)));
            sc = _mm_add_ps(sc, _mm_mul_ps(w, gather(c, i)));
        });
        [lanes3(sa), lanes3(sb), lanes3(sc)]
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::super::*;

    /// A 7 x 5 x 6 grid of 1/8 m cells off the origin.
    fn lattice() -> Lattice {
        test_lattice([7, 5, 6], 0.125, [0.3, -0.2, 1.1])
    }

    /// Points all over the grid, walls and corners included, and fields
    /// of mixed signs and magnitudes (so a reordered sum would show).
    fn cases(lat: &Lattice) -> (Vec<V3>, [Vec<f32>; 3]) {
        let faces = lat.p.face_off[2] as usize;
        let field = |seed: u32| {
            (0..faces)
                .map(|i| {
                    let h = (i as u32 ^ seed).wrapping_mul(2_654_435_761);
                    (h >> 8) as f32 / (1 << 24) as f32 * 7.0 - 3.0 + (i % 5) as f32 * 1e-3
                })
                .collect::<Vec<f32>>()
        };
        let mut pts = Vec::new();
        for k in 0..400u32 {
            let r = |s: u32| ((k.wrapping_mul(s) % 1009) as f32) / 1008.0;
            let ext = [7.0, 5.0, 6.0];
            pts.push([0, 1, 2].map(|a| {
                lat.p.origin[a] + lat.p.h * (ext[a] * 1.1 * r([31, 57, 91][a]) - 0.05 * ext[a])
            }));
        }
        (pts, [field(1), field(2), field(3)])
    }

    #[test]
    fn the_lanes_sample_the_three_stencils_as_the_scalar_path_to_the_bit() {
        let lat = lattice();
        let (pts, [a, b, c]) = cases(&lat);
        for x in pts {
            let t = lat.face_tris(x);
            let lanes3 = super::sample_three(&t, &a, &b, &c);
            for axis in 0..3 {
                let s = t[axis].sample_three(&a, &b, &c);
                for f in 0..3 {
                    assert_eq!(
                        lanes3[f][axis].to_bits(),
                        s[f].to_bits(),
                        "{x:?} axis {axis}"
                    );
                }
            }
        }
    }
}
