//! The per-face passes in native code, each named and written like its
//! shader: boundary_enforce, faces_extrapolate, faces_constrain,
//! forces_apply, pressure_apply, faces_psi_gradient, bed_friction.

use super::cells::MIN_LEN;
use super::lattice::{add, dot, length, sub, unit, Cells, Lattice, FLUID, I3, SOLID, SPRAY};
use rayon::prelude::*;

/// boundary_enforce.wgsl: closed faces on the domain's walls hold 0 (valid),
/// closed faces inside are invalid (extrapolated over).
pub fn boundary_enforce(lat: &Lattice, faces: &mut [f32], valid: &mut [u32], face_open: &[f32]) {
    faces
        .par_iter_mut()
        .zip(valid.par_iter_mut())
        .enumerate()
        .with_min_len(MIN_LEN)
        .for_each(|(f, (u, ok))| {
            if face_open[f] != 0.0 {
                return;
            }
            let axis = lat.face_axis(f);
            if lat.face_on_boundary(axis, lat.face_decode(axis, f)) {
                *u = 0.0;
                *ok = 1;
            } else {
                *ok = 0;
            }
        });
}

/// Where a face row's valid faces lie: whether its first and last faces
/// are valid, and the hull [lo, hi) of the valid ones between them (empty:
/// lo >= hi). The ends are apart because the domain's walls make them
/// valid in every row of the u grid: a hull over the whole row would span
/// it, and the rows far from the water would be walked face by face.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct RowValid {
    first: bool,
    last: bool,
    lo: usize,
    hi: usize,
}

impl RowValid {
    /// Of the cells `within` of a row (the rest of it invalid).
    fn of(valid: &[u32], within: &[std::ops::Range<usize>]) -> RowValid {
        let n = valid.len();
        let mut r = RowValid {
            first: valid[0] != 0,
            last: valid[n - 1] != 0,
            lo: n,
            hi: 0,
        };
        for span in within {
            let inner = span.start.max(1)..span.end.min(n - 1);
            if inner.start >= inner.end {
                continue;
            }
            let cells = &valid[inner.clone()];
            if let Some(a) = cells.iter().position(|&v| v != 0) {
                let b = cells.iter().rposition(|&v| v != 0).unwrap_or(a);
                r.lo = r.lo.min(inner.start + a);
                r.hi = r.hi.max(inner.start + b + 1);
            }
        }
        r
    }
}

/// The x ranges of a row of `n` faces (own validity `own`, its up to four
/// neighbour rows `near`) where a layer can find a valid face: the own
/// valid faces and those beside them, and the neighbour rows' valid faces.
/// Every other face of the row has no valid neighbour and stays invalid.
/// Sorted and disjoint.
fn active(own: RowValid, near: &[RowValid], n: usize) -> Spans {
    let mut spans = Spans::default();
    if n < 3 {
        spans.add(0..n);
        return spans;
    }
    let mut left = if own.first { 2 } else { 0 };
    let mut right = if own.last { n - 2 } else { n };
    let (mut lo, mut hi) = if own.lo < own.hi {
        (own.lo - 1, (own.hi + 1).min(n))
    } else {
        (n, 0)
    };
    for r in near {
        if r.first {
            left = left.max(1);
        }
        if r.last {
            right = right.min(n - 1);
        }
        if r.lo < r.hi {
            (lo, hi) = (lo.min(r.lo), hi.max(r.hi));
        }
    }
    for span in [0..left, lo..hi, right..n] {
        spans.add(span);
    }
    spans
}

/// Up to three sorted, disjoint ranges of a row (`active`'s answer), kept
/// on the stack: it is asked once per row and layer.
#[derive(Default)]
struct Spans {
    r: [std::ops::Range<usize>; 3],
    k: usize,
}

impl Spans {
    /// Appends a range starting at or after the last one's start, merging
    /// it into the last where they touch; empty ranges are dropped.
    fn add(&mut self, span: std::ops::Range<usize>) {
        if span.start >= span.end {
            return;
        }
        match self.r[..self.k].last_mut() {
            Some(prev) if span.start <= prev.end => prev.end = prev.end.max(span.end),
            _ => {
                self.r[self.k] = span;
                self.k += 1;
            }
        }
    }

    fn as_slice(&self) -> &[std::ops::Range<usize>] {
        &self.r[..self.k]
    }
}

/// One layer of faces_extrapolate.wgsl: each invalid face takes the mean
/// of its valid neighbours along the three axes (same face grid), summed in
/// the shader's order (-x, +x, -y, +y, -z, +z). Walks each face grid by
/// rows, so that neighbours are index offsets (no decoding per face), and
/// in each row only the ranges `active` names from `rows_in` (the source's
/// per-row validity): the rest of the row is written invalid (0) as the
/// shader writes a face without valid neighbours. Returns the
/// destination's per-row validity, for the next layer.
fn extrapolate_layer(
    lat: &Lattice,
    src: &[f32],
    src_valid: &[u32],
    rows_in: &[RowValid],
    dst: &mut [f32],
    dst_valid: &mut [u32],
) -> Vec<RowValid> {
    let mut rest = (dst, dst_valid);
    let mut rows_out = Vec::with_capacity(rows_in.len());
    let mut first_row = 0;
    for axis in 0..3 {
        let d = lat.face_dims(axis);
        let (dx, dy, dz) = (d[0] as usize, d[1] as usize, d[2] as usize);
        let n = dx * dy * dz;
        let off = lat.face_offset(axis);
        let (grid, tail) = rest.0.split_at_mut(n);
        let (grid_valid, tail_valid) = rest.1.split_at_mut(n);
        rest = (tail, tail_valid);
        let (sv, sx) = (&src_valid[off..off + n], &src[off..off + n]);
        let rows = &rows_in[first_row..first_row + dy * dz];
        first_row += dy * dz;
        let out: Vec<RowValid> = grid
            .par_chunks_mut(dx)
            .zip(grid_valid.par_chunks_mut(dx))
            .enumerate()
            .with_min_len(64)
            .map(|(r, (row, row_valid))| {
                let (y, z) = (r % dy, r / dy);
                let i0 = r * dx;
                let plane = dx * dy;
                let mut near = [RowValid::default(); 4];
                let mut k = 0;
                for (ok, j) in [
                    (y > 0, r.wrapping_sub(1)),
                    (y + 1 < dy, r + 1),
                    (z > 0, r.wrapping_sub(dy)),
                    (z + 1 < dz, r + dy),
                ] {
                    if ok {
                        near[k] = rows[j];
                        k += 1;
                    }
                }
                let spans = active(rows[r], &near[..k], dx);
                let spans = spans.as_slice();
                let mut from = 0;
                for span in spans {
                    row[from..span.start].fill(0.0);
                    row_valid[from..span.start].fill(0);
                    from = span.end;
                    for x in span.clone() {
                        let i = i0 + x;
                        if sv[i] != 0 {
                            row[x] = sx[i];
                            row_valid[x] = 1;
                            continue;
                        }
                        let (mut sum, mut cnt) = (0.0f32, 0u32);
                        let mut take = |j: usize| {
                            if sv[j] != 0 {
                                sum += sx[j];
                                cnt += 1;
                            }
                        };
                        if x > 0 {
                            take(i - 1);
                        }
                        if x + 1 < dx {
                            take(i + 1);
                        }
                        if y > 0 {
                            take(i - dx);
                        }
                        if y + 1 < dy {
                            take(i + dx);
                        }
                        if z > 0 {
                            take(i - plane);
                        }
                        if z + 1 < dz {
                            take(i + plane);
                        }
                        if cnt > 0 {
                            row[x] = sum / cnt as f32;
                            row_valid[x] = 1;
                        } else {
                            row[x] = 0.0;
                            row_valid[x] = 0;
                        }
                    }
                }
                row[from..].fill(0.0);
                row_valid[from..].fill(0);
                RowValid::of(row_valid, spans)
            })
            .collect();
        rows_out.extend(out);
    }
    rows_out
}

/// Every face row's `RowValid` (u grid, then v, then w).
fn rows_valid(lat: &Lattice, valid: &[u32]) -> Vec<RowValid> {
    let mut out = Vec::new();
    for axis in 0..3 {
        let d = lat.face_dims(axis);
        let dx = d[0] as usize;
        let n = dx * d[1] as usize * d[2] as usize;
        let off = lat.face_offset(axis);
        let grid = &valid[off..off + n];
        out.par_extend(
            grid.par_chunks(dx)
                .with_min_len(64)
                .map(|row| RowValid::of(row, std::slice::from_ref(&(0..dx)))),
        );
    }
    out
}

/// `2 * pairs` layers of extrapolation, ending back in `faces`/`valid`.
pub fn faces_extrapolate(
    lat: &Lattice,
    faces: &mut [f32],
    valid: &mut [u32],
    tmp: &mut [f32],
    tmp_valid: &mut [u32],
    pairs: u32,
) {
    let mut rows = rows_valid(lat, valid);
    for _ in 0..pairs {
        rows = extrapolate_layer(lat, faces, valid, &rows, tmp, tmp_valid);
        rows = extrapolate_layer(lat, tmp, tmp_valid, &rows, faces, valid);
    }
}

/// faces_constrain.wgsl: on closed faces of obstacles the velocity into
/// the obstacle (along the distance field's normal) removed, into `out`.
pub fn faces_constrain(
    lat: &Lattice,
    faces: &[f32],
    face_open: &[f32],
    sdf: &[f32],
    out: &mut [f32],
) {
    let p = &lat.p;
    out.par_iter_mut()
        .enumerate()
        .with_min_len(MIN_LEN)
        .for_each(|(f, o)| {
            let own = faces[f];
            *o = own;
            let axis = lat.face_axis(f);
            let c = lat.face_decode(axis, f);
            if face_open[f] != 0.0 || lat.face_on_boundary(axis, c) {
                return;
            }
            let mut x = [
                p.origin[0] + (c[0] as f32 + 0.5) * p.h,
                p.origin[1] + (c[1] as f32 + 0.5) * p.h,
                p.origin[2] + (c[2] as f32 + 0.5) * p.h,
            ];
            x[axis] -= 0.5 * p.h;
            let g = lat.sdf_gradient(sdf, x);
            let len = length(g);
            if len <= 1.0e-12 {
                return;
            }
            let n = [g[0] / len, g[1] / len, g[2] / len];
            let mut v = [
                lat.sample_faces(faces, 0, x),
                lat.sample_faces(faces, 1, x),
                lat.sample_faces(faces, 2, x),
            ];
            v[axis] = own;
            let vn = dot(v, n);
            if vn < 0.0 {
                *o = own - vn * n[axis];
            }
        });
}

/// forces_apply.wgsl: gravity on every face.
pub fn forces_apply(lat: &Lattice, faces: &mut [f32]) {
    let p = &lat.p;
    faces
        .par_iter_mut()
        .enumerate()
        .with_min_len(MIN_LEN)
        .for_each(|(f, u)| *u += p.gravity[lat.face_axis(f)] * p.dt);
}

/// pressure_apply.wgsl: u -= dt grad q on faces next to fluid; validity
/// for the extrapolation that follows.
pub fn pressure_apply(
    lat: &Lattice,
    cells: Cells<'_>,
    q: &[f32],
    face_open: &[f32],
    faces: &mut [f32],
    valid: &mut [u32],
) {
    let p = &lat.p;
    let q_at = |c, t| {
        if t != FLUID {
            0.0
        } else {
            q[lat.cell_index(c)]
        }
    };
    let on_skin = |c, t| {
        t == SPRAY
            && (0..6u32).any(|k| {
                lat.neighbour_cell(c, k)
                    .is_some_and(|j| cells.cell_type[j] == FLUID)
            })
    };
    // Beside rows with neither fluid nor spray only the first two cases
    // below can arise, and the faces are walked without the rest.
    let wet_rows = lat.rows_holding(cells.cell_type, |t| t == FLUID || t == SPRAY);
    let live = |axis, y, z| lat.face_row_beside(&wet_rows, axis, y, z);
    let dead = |axis: usize, c: I3, first: usize, us: &mut [f32], oks: &mut [u32]| {
        for (x, (u, ok)) in us.iter_mut().zip(oks.iter_mut()).enumerate() {
            *ok = 0;
            if face_open[first + x] != 0.0 {
                continue;
            }
            let c1 = [x as i32, c[1], c[2]];
            if lat.face_on_boundary(axis, c1)
                && !(cells.type_at(sub(c1, unit(axis))) == SOLID && cells.type_at(c1) == SOLID)
            {
                *u = 0.0;
                *ok = 1;
            }
        }
    };
    lat.for_faces_where(faces, valid, live, dead, |axis, c1, f, u, ok| {
        let c0 = sub(c1, unit(axis));
        let t0 = cells.type_at(c0);
        let t1 = cells.type_at(c1);
        if t0 == SOLID && t1 == SOLID {
            *ok = 0;
        } else if face_open[f] == 0.0 {
            if lat.face_on_boundary(axis, c1) {
                *u = 0.0;
                *ok = 1;
            } else {
                *ok = 0;
            }
        } else if t0 == FLUID || t1 == FLUID {
            let grad = cells.face_gradient(axis, c0, c1, t0, t1, q_at(c0, t0), q_at(c1, t1));
            *u -= p.dt * grad;
            *ok = 1;
        } else if t0 == SPRAY || t1 == SPRAY {
            *ok = u32::from(!(on_skin(c0, t0) || on_skin(c1, t1)));
        } else {
            *ok = 0;
        }
    });
}

/// faces_psi_gradient.wgsl: the density projection's displacement grad psi.
pub fn faces_psi_gradient(
    lat: &Lattice,
    cells: Cells<'_>,
    psi: &[f32],
    face_open: &[f32],
    shift: &mut [f32],
) {
    let psi_at = |c, t| {
        if t != FLUID {
            0.0
        } else {
            psi[lat.cell_index(c)]
        }
    };
    // A face with no fluid cell beside it has no gradient (face_gradient
    // is 0 there), so the rows of faces away from the water are zeroed
    // whole.
    let fluid_rows = lat.rows_holding(cells.cell_type, |t| t == FLUID);
    let live = |axis, y, z| lat.face_row_beside(&fluid_rows, axis, y, z);
    let dead = |_, _, _, row: &mut [f32], _: &mut [()]| row.fill(0.0);
    // (The second slot is a placeholder: the pass writes one array.)
    let mut none = vec![(); shift.len()];
    lat.for_faces_where(shift, &mut none, live, dead, |axis, c1, f, s, _| {
        let c0 = sub(c1, unit(axis));
        if face_open[f] == 0.0 {
            *s = 0.0;
            return;
        }
        let t0 = cells.type_at(c0);
        let t1 = cells.type_at(c1);
        *s = cells.face_gradient(axis, c0, c1, t0, t1, psi_at(c0, t0), psi_at(c1, t1));
    });
}

/// bed_friction.wgsl: Manning's law on horizontal faces of the liquid,
/// implicit in time (u / (1 + k)), depth from the columns' density.
pub fn bed_friction(
    lat: &Lattice,
    cell_type: &[u32],
    density: &[i32],
    bed_n: &[f32],
    faces_old: &[f32],
    faces: &mut [f32],
) {
    let p = &lat.p;
    let nz = p.dims[2] as i32;
    let column = |c: [i32; 3]| {
        let mut kb = c[2] - 1;
        let mut n = p.manning_n;
        while kb >= 0 {
            let j = lat.cell_index([c[0], c[1], kb]);
            if cell_type[j] == SOLID {
                n = bed_n[j];
                break;
            }
            kb -= 1;
        }
        let mut s = 0.0f32;
        for k in kb + 1..nz {
            let j = lat.cell_index([c[0], c[1], k]);
            if cell_type[j] == SOLID {
                break;
            }
            s += lat.density_ratio(density[j]).max(0.0);
        }
        (s * p.h, n)
    };
    let cross_velocity = |axis: usize, c1: [i32; 3]| {
        let o = 1 - axis;
        let (mut s, mut w) = (0.0f32, 0.0f32);
        for a in -1..=0 {
            for b in 0..=1 {
                let q = add(
                    add(c1, super::lattice::scaled(unit(axis), a)),
                    super::lattice::scaled(unit(o), b),
                );
                if !lat.face_inside(o, q) {
                    continue;
                }
                s += faces_old[lat.face_index(o, q)];
                w += 1.0;
            }
        }
        if w > 0.0 {
            s / w
        } else {
            0.0
        }
    };
    let g = length([p.gravity[0], p.gravity[1], p.gravity[2]]);
    let w_start = lat.face_offset(2);
    faces[..w_start]
        .par_iter_mut()
        .enumerate()
        .with_min_len(MIN_LEN)
        .for_each(|(f, u)| {
            let axis = lat.face_axis(f);
            let c1 = lat.face_decode(axis, f);
            let c0 = sub(c1, unit(axis));
            let (mut depth, mut n, mut sides, mut fluid) = (0.0f32, 0.0f32, 0.0f32, false);
            for c in [c0, c1] {
                if !lat.cell_inside(c) {
                    continue;
                }
                let t = cell_type[lat.cell_index(c)];
                if t == SOLID {
                    return;
                }
                if t != FLUID {
                    continue;
                }
                fluid = true;
                let (d, cn) = column(c);
                depth += d;
                n += cn;
                sides += 1.0;
            }
            if !fluid {
                return;
            }
            depth /= sides;
            n /= sides;
            if n <= 0.0 || depth <= 0.0 {
                return;
            }
            let speed = (faces_old[f] * faces_old[f] + cross_velocity(axis, c1).powi(2)).sqrt();
            let k = p.dt * g * n * n * speed / depth.powf(4.0 / 3.0);
            *u /= 1.0 + k;
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lattice(n: [u32; 3]) -> Lattice {
        super::super::lattice::test_lattice(n, 1.0, [0.0; 3])
    }

    /// The shader's layer: every face of every grid, one by one.
    fn whole_grid_layer(lat: &Lattice, src: &[f32], sv: &[u32]) -> (Vec<f32>, Vec<u32>) {
        let (mut dst, mut dv) = (vec![f32::NAN; src.len()], vec![7u32; sv.len()]);
        for axis in 0..3 {
            let d = lat.face_dims(axis).map(|v| v as usize);
            let off = lat.face_offset(axis);
            for z in 0..d[2] {
                for y in 0..d[1] {
                    for x in 0..d[0] {
                        let i = off + x + d[0] * (y + d[1] * z);
                        if sv[i] != 0 {
                            (dst[i], dv[i]) = (src[i], 1);
                            continue;
                        }
                        let (mut sum, mut cnt) = (0.0f32, 0u32);
                        let c = [x, y, z];
                        let stride = [1, d[0], d[0] * d[1]];
                        for a in 0..3 {
                            for up in [false, true] {
                                let inside = if up { c[a] + 1 < d[a] } else { c[a] > 0 };
                                let j = if up {
                                    i + stride[a]
                                } else {
                                    i.wrapping_sub(stride[a])
                                };
                                if inside && sv[j] != 0 {
                                    sum += src[j];
                                    cnt += 1;
                                }
                            }
                        }
                        (dst[i], dv[i]) = if cnt > 0 {
                            (sum / cnt as f32, 1)
                        } else {
                            (0.0, 0)
                        };
                    }
                }
            }
        }
        (dst, dv)
    }

    /// The layers over `active` ranges give the whole-grid layers bit for
    /// bit (values and validity, six layers deep), on grids with walls
    /// valid, scattered blobs, thin rows and a grid one cell wide.
    #[test]
    fn layers_over_the_active_ranges_are_the_whole_grid_layers() {
        let mut seed = 0x2545_f491_u64;
        let mut next = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 33) as u32
        };
        for n in [[9, 7, 5], [1, 4, 3], [2, 2, 6], [16, 3, 1]] {
            let lat = lattice(n);
            let faces = lat.p.face_off[2] as usize;
            for trial in 0..6 {
                let mut sv = vec![0u32; faces];
                let mut src = vec![0.0f32; faces];
                for f in 0..faces {
                    let axis = lat.face_axis(f);
                    let c = lat.face_decode(axis, f);
                    let wall = lat.face_on_boundary(axis, c);
                    let blob =
                        (c[0] as u32 * 3 + c[1] as u32 * 5 + c[2] as u32 * 7 + trial) % 11 == 0;
                    if (wall && trial % 2 == 0) || blob || next() % 29 == 0 {
                        sv[f] = 1;
                        src[f] = (next() % 1000) as f32 / 37.0 - 13.0;
                    }
                }
                let (mut a, mut av) = (src.clone(), sv.clone());
                let (mut b, mut bv) = (vec![0.0; faces], vec![0u32; faces]);
                let mut rows = rows_valid(&lat, &av);
                for _ in 0..6 {
                    let (want, want_valid) = whole_grid_layer(&lat, &a, &av);
                    rows = extrapolate_layer(&lat, &a, &av, &rows, &mut b, &mut bv);
                    assert_eq!(bv, want_valid, "validity, grid {n:?}, trial {trial}");
                    let same = b.iter().zip(&want).all(|(x, y)| x.to_bits() == y.to_bits());
                    assert!(same, "values, grid {n:?}, trial {trial}");
                    assert_eq!(rows, rows_valid(&lat, &bv), "row validity, grid {n:?}");
                    std::mem::swap(&mut a, &mut b);
                    std::mem::swap(&mut av, &mut bv);
                }
            }
        }
    }
}
