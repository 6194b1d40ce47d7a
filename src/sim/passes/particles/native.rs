//! The particle passes in native code, each named and written like its
//! shader: particles_advect (RK2 in the end field, the density displacement, wall marching,
//! collisions, open faces), with g2p_gather fused in front of it, and
//! particles_relax (the seeding's gradient step).

use crate::sim::passes::lattice::{add, corner, dot, length, split, unit, Lattice, Tri, V3};
use rayon::prelude::*;

const PARTICLES_PER_TASK: usize = 512;

/// The grid fields the advection reads.
pub struct AdvectIn<'a> {
    pub faces: &'a [f32],
    pub faces_old: &'a [f32],
    pub sdf: &'a [f32],
    pub solid: &'a [u32],
    /// 1 in a sink's cells (`None`: the scene has no sinks).
    pub sink: Option<&'a [u32]>,
    /// grad psi on the faces (faces_psi_gradient).
    pub shift: &'a [f32],
    /// g2p_gather first, with this FLIP ratio: the particle's velocity
    /// becomes the FLIP/PIC blend of the grid's new velocity (`faces`) and
    /// its change since the P2G (`faces_old`). The gather and the
    /// advection's k1 and displacement read the same three stencils at the
    /// particle, so fused they are computed once and the particles streamed
    /// once (the shaders are two passes; the result is the same).
    pub gather: Option<f32>,
    /// Whether any cell is solid or the distance field is anywhere nearer
    /// than `collision::FAR`. Without obstacles every distance sample reads
    /// FAR and every solid lookup 0, so the advection takes them as read
    /// (two stencils and two lookups a particle fewer; same result).
    pub obstacles: bool,
    /// The moving solids' velocity on the faces (motion.wgsl; read while
    /// `Params::motion` says a solid moves).
    pub solid_vel: &'a [f32],
}

/// The three face stencils at x (the advection samples both its fields and
/// the displacement at the particle's position through one set).
#[inline(always)]
fn tris(lat: &Lattice, x: V3) -> [Tri; 3] {
    lat.face_tris(x)
}

fn displacement(lat: &Lattice, shift: &[f32], t: &[Tri; 3]) -> V3 {
    cap_displacement(
        lat,
        [t[0].sample(shift), t[1].sample(shift), t[2].sample(shift)],
    )
}

/// The three stencils' samples of three fields, (a per axis, b, c): in
/// SSE2 lanes where the target has them (`lattice::lanes`, the same bits).
#[inline(always)]
fn sample_three(t: &[Tri; 3], a: &[f32], b: &[f32], c: &[f32]) -> [[f32; 3]; 3] {
    #[cfg(target_arch = "x86_64")]
    {
        crate::sim::passes::lattice::lanes::sample_three(t, a, b, c)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let s = t.map(|t| t.sample_three(a, b, c));
        [0, 1, 2].map(|f| [s[0][f], s[1][f], s[2][f]])
    }
}

/// The density displacement, at most half a cell long.
fn cap_displacement(lat: &Lattice, mut d: V3) -> V3 {
    let len = length(d);
    let cap = 0.5 * lat.p.h;
    if len > cap {
        let s = cap / len;
        d = [d[0] * s, d[1] * s, d[2] * s];
    }
    d
}

/// The end field at the stencils' point (particles_advect.wgsl
/// `grid_velocity`).
fn grid_velocity(i: &AdvectIn<'_>, t: &[Tri; 3]) -> V3 {
    [
        t[0].sample(i.faces),
        t[1].sample(i.faces),
        t[2].sample(i.faces),
    ]
}

fn axpy(x: V3, s: f32, d: V3) -> V3 {
    [x[0] + s * d[0], x[1] + s * d[1], x[2] + s * d[2]]
}

fn normal(g: V3) -> Option<V3> {
    let len = length(g);
    (len > 1.0e-12).then(|| [g[0] / len, g[1] / len, g[2] / len])
}

/// Removes the part of v along n that points into the solid (n points out).
fn stop_into(v: &mut V3, n: V3) {
    let vn = dot(*v, n);
    if vn < 0.0 {
        *v = axpy(*v, -vn, n);
    }
}

/// `stop_into` relative to a solid moving at `us` (0 for a static one).
fn stop_relative(v: &mut V3, n: V3, us: V3) {
    let vn = dot([v[0] - us[0], v[1] - us[1], v[2] - us[2]], n);
    if vn < 0.0 {
        *v = axpy(*v, -vn, n);
    }
}

/// One particle (the body of particles_advect.wgsl); returns its speed.
fn advect_one(lat: &Lattice, i: &AdvectIn<'_>, pos: &mut [f32; 4], vel: &mut [f32; 4]) -> f32 {
    let p = &lat.p;
    let x = [pos[0], pos[1], pos[2]];
    let mut v = [vel[0], vel[1], vel[2]];
    let at_x = tris(lat, x);
    let (k1, d) = match i.gather {
        Some(r) => {
            let mut k1 = [0.0f32; 3];
            let mut d = [0.0f32; 3];
            let samples = sample_three(&at_x, i.faces, i.faces_old, i.shift);
            for a in 0..3 {
                let [pic, old, shift] = samples.map(|s| s[a]);
                // g2p_gather.wgsl
                let flip = v[a] + (pic - old);
                v[a] = pic * (1.0 - r) + flip * r;
                k1[a] = pic;
                d[a] = shift;
            }
            (k1, cap_displacement(lat, d))
        }
        None => (grid_velocity(i, &at_x), displacement(lat, i.shift, &at_x)),
    };
    let xm = axpy(x, 0.5 * p.dt, k1);
    let k2 = grid_velocity(i, &tris(lat, xm));
    let mut xn = axpy(x, p.dt, k2);
    xn = [xn[0] + d[0], xn[1] + d[1], xn[2] + d[2]];
    let solid_cell = |q: V3| i.solid[lat.cell_index(lat.cell_of(q))] != 0;

    let m = p.collision_margin;
    let distance = |q: V3| {
        if i.obstacles {
            lat.sample_sdf(i.sdf, q)
        } else {
            crate::collision::FAR
        }
    };
    let phi0 = distance(x);
    let travel = length([xn[0] - x[0], xn[1] - x[1], xn[2] - x[2]]);
    if phi0 >= 0.0 && phi0 < 1.7321 * travel + m {
        let steps = ((travel * p.inv_h * 4.0).ceil() as u32).clamp(1, 256);
        let inv = steps as f32;
        let mut dd = [
            (xn[0] - x[0]) / inv,
            (xn[1] - x[1]) / inv,
            (xn[2] - x[2]) / inv,
        ];
        let mut q = x;
        for _ in 1..=steps {
            let mut nq = [q[0] + dd[0], q[1] + dd[1], q[2] + dd[2]];
            let phi = lat.sample_sdf(i.sdf, nq);
            if phi < m {
                if let Some(n) = normal(lat.sdf_gradient(i.sdf, nq)) {
                    nq = axpy(nq, m - phi, n);
                    stop_into(&mut dd, n);
                    stop_relative(&mut v, n, lat.solid_velocity(i.solid_vel, nq));
                }
                if lat.sample_sdf(i.sdf, nq) < 0.0 || solid_cell(nq) {
                    break;
                }
            }
            q = nq;
        }
        xn = q;
    }

    if i.obstacles {
        (xn, v) = lat.push_out(i.sdf, i.solid_vel, xn, v, m);
    }

    let c = lat.cell_of(xn);
    if i.obstacles && i.solid[lat.cell_index(c)] != 0 {
        let mut best = 1.0e30f32;
        let (mut best_x, mut best_axis, mut best_sign) = (xn, 0usize, 0.0f32);
        for a in 0..3 {
            for s in [-1, 1] {
                let q = add(c, crate::sim::passes::lattice::scaled(unit(a), s));
                if !lat.cell_inside(q) || i.solid[lat.cell_index(q)] != 0 {
                    continue;
                }
                let face = if s > 0 {
                    p.origin[a] + (c[a] + 1) as f32 * p.h + m
                } else {
                    p.origin[a] + c[a] as f32 * p.h - m
                };
                let d = (face - xn[a]).abs();
                if d < best {
                    best = d;
                    best_x = xn;
                    best_x[a] = face;
                    best_axis = a;
                    best_sign = s as f32;
                }
            }
        }
        if best < 1.0e30 {
            xn = best_x;
            let us = lat.solid_velocity(i.solid_vel, xn)[best_axis];
            if (v[best_axis] - us) * best_sign < 0.0 {
                v[best_axis] = us;
            }
        }
    }

    let mut dead = 0.0;
    for a in 0..3 {
        let lo = p.origin[a] + m;
        let hi = p.origin[a] + p.dims[a] as f32 * p.h - m;
        if lat.domain_face_open(a, 0) && xn[a] < lo {
            if xn[a] < lo - m {
                dead = 1.0;
            }
            continue;
        }
        if lat.domain_face_open(a, 1) && xn[a] > hi {
            if xn[a] > hi + m {
                dead = 1.0;
            }
            continue;
        }
        if xn[a] < lo {
            xn[a] = lo;
            v[a] = v[a].max(0.0);
        }
        if xn[a] > hi {
            xn[a] = hi;
            v[a] = v[a].min(0.0);
        }
    }
    // Sinks, never while the seeding is relaxed (dt = 0).
    if let Some(sink) = i.sink.filter(|_| dead == 0.0 && p.dt > 0.0) {
        if sink[lat.cell_index(lat.cell_of(xn))] != 0 {
            dead = 2.0;
        }
    }
    *pos = [xn[0], xn[1], xn[2], dead];
    vel[..3].copy_from_slice(&v);
    let speed = length(v);
    if speed.is_nan() {
        f32::INFINITY
    } else {
        speed
    }
}

/// particles_advect.wgsl (after g2p_gather.wgsl when `i.gather` is set)
/// over the live particles; returns the largest speed (infinite when one is
/// NaN).
pub fn particles_advect(
    lat: &Lattice,
    i: &AdvectIn<'_>,
    pos: &mut [[f32; 4]],
    vel: &mut [[f32; 4]],
) -> f32 {
    let n = lat.p.dims[3] as usize;
    pos[..n]
        .par_iter_mut()
        .zip(vel[..n].par_iter_mut())
        .with_min_len(PARTICLES_PER_TASK)
        .map(|(x, v)| {
            if x[3] != 0.0 {
                0.0
            } else {
                advect_one(lat, i, x, v)
            }
        })
        .reduce(|| 0.0, f32::max)
}

/// The fields a relaxation step reads.
pub struct RelaxIn<'a> {
    pub density: &'a [i32],
    pub rest_target: &'a [f32],
    pub solid: &'a [u32],
    pub density_scale: &'a [f32],
    pub sdf: &'a [f32],
    /// As `AdvectIn::obstacles`: without any, the step is never refused.
    pub obstacles: bool,
}

use crate::sim::contract::{RELAX_MAX_MOVE as MAX_MOVE, RELAX_STEP as STEP};

fn corner_gradient(k: u32, fr: V3) -> V3 {
    let o = corner(k);
    let w = |a: usize| if o[a] == 0 { 1.0 - fr[a] } else { fr[a] };
    let d = |a: usize| 2.0 * o[a] as f32 - 1.0;
    [d(0) * w(1) * w(2), w(0) * d(1) * w(2), w(0) * w(1) * d(2)]
}

/// particles_relax.wgsl: one gradient step of the seeding's density error.
/// `error` is scratch for the cells' errors.
///
/// Each cell's error (density ratio minus target, 0 where a cut cell's
/// scale is not 1: the shader skips those corners, and adding 0 times a
/// finite gradient leaves the sum as it was, up to the sign of a zero,
/// which moves no particle) is taken once per cell, not once per particle
/// corner as the shader does: the same values, 8 divisions and two loads
/// a particle fewer (the 64 steps' moves were 0.28 s of the res-64 dam
/// break's 0.56 s start-up, 0.08 s since).
pub fn particles_relax(lat: &Lattice, i: &RelaxIn<'_>, error: &mut Vec<f32>, pos: &mut [[f32; 4]]) {
    let p = &lat.p;
    let n = p.dims[3] as usize;
    error.resize(i.density.len(), 0.0);
    error
        .par_iter_mut()
        .enumerate()
        .with_min_len(crate::sim::passes::lattice::MIN_LEN)
        .for_each(|(c, e)| {
            *e = if i.density_scale[c] != 1.0 {
                0.0
            } else {
                lat.density_ratio(i.density[c]) - i.rest_target[c]
            };
        });
    let error: &[f32] = error;
    let d = lat.dims();
    let strides = [1, d[0] as usize, (d[0] * d[1]) as usize];
    pos[..n]
        .par_iter_mut()
        .with_min_len(PARTICLES_PER_TASK)
        .for_each(|q| {
            if q[3] != 0.0 {
                return;
            }
            let x = [q[0], q[1], q[2]];
            let solid = i.obstacles.then_some(i.solid);
            let g = lat.cell_lattice(x);
            let (base, fr) = split(g);
            let home = lat.cell_of(x);
            let inside = solid.is_none() && (0..3).all(|a| base[a] >= 0 && base[a] + 1 < d[a]);
            let t = Tri::new(if inside { lat.cell_index(base) } else { 0 }, strides, fr);
            let mut grad = [0.0f32; 3];
            for k in 0..8 {
                // Every corner a cell of its own where the stencil is inside
                // a grid without solids (splat_cell's answer, no lookups).
                let c = if inside {
                    t.index(k)
                } else {
                    lat.splat_cell(solid, base, k, home)
                };
                grad = axpy(grad, error[c], corner_gradient(k, fr));
            }
            let mut step = [-STEP * grad[0], -STEP * grad[1], -STEP * grad[2]];
            let len = length(step);
            if len > MAX_MOVE {
                let s = MAX_MOVE / len;
                step = [step[0] * s, step[1] * s, step[2] * s];
            }
            let xn = axpy(x, p.h, step);
            if i.obstacles {
                let clear = lat.sample_sdf(i.sdf, xn);
                if i.solid[lat.cell_index(lat.cell_of(xn))] != 0
                    || (clear < p.collision_margin && clear < lat.sample_sdf(i.sdf, x))
                {
                    return;
                }
            }
            q[0] = xn[0];
            q[1] = xn[1];
            q[2] = xn[2];
        });
}
