//! boundary_enforce, faces_constrain, forces_apply and bed_friction (WGSL
//! of this folder) in native code, written in the same operations and
//! order; faces_extrapolate's schedule is `spans`.

use crate::sim::passes::lattice::{
    add, dot, length, sub, unit, Lattice, AIR, FLUID, MIN_LEN, SOLID,
};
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

/// faces_constrain.wgsl: on closed faces of obstacles the velocity into
/// the obstacle (along the distance field's normal, relative to a moving
/// one's `solid_vel`) removed, into `out`.
pub fn faces_constrain(
    lat: &Lattice,
    faces: &[f32],
    face_open: &[f32],
    sdf: &[f32],
    solid_vel: &[f32],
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
            let us = lat.solid_velocity(solid_vel, x);
            let vn = dot([v[0] - us[0], v[1] - us[1], v[2] - us[2]], n);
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
            if cell_type[j] == AIR {
                return (0.0, 0.0);
            }
            kb -= 1;
        }
        let mut s = 0.0f32;
        for k in kb + 1..nz {
            let j = lat.cell_index([c[0], c[1], k]);
            if cell_type[j] == SOLID || cell_type[j] == AIR {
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
                    add(c1, crate::sim::passes::lattice::scaled(unit(axis), a)),
                    crate::sim::passes::lattice::scaled(unit(o), b),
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
