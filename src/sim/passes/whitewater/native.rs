//! The whitewater's passes in native code, each named and written like its
//! shader (diffuse.wgsl's helpers as the functions below): the advance in
//! parallel over the diffuse particles, the potentials in parallel over the
//! cells, and the emission in cell order (the same set as the GPU's, in
//! the order the frame's end sorts into).

use super::{potential, random, Diffuse, WhitewaterParams};
use crate::sim::contract::diffuse::{
    BUBBLE, BUBBLE_ABOVE, CREST_ALIGN, DEAD, DRAW_AIR, DRAW_CREST, EMIT_MAX, FOAM, NO_ID, SPRAY,
    SPRAY_BELOW,
};
use crate::sim::passes::lattice::{
    add, corner, corner_weight, dot, floor_i32, is_air, length, unit, Lattice, FLUID, I3, MIN_LEN,
    V3,
};
use rayon::prelude::*;

/// The grid fields the whitewater reads (diffuse.wgsl's bindings 5..11).
pub struct Liquid<'a> {
    pub faces: &'a [f32],
    pub density: &'a [i32],
    pub cell_type: &'a [u32],
    pub solid: &'a [u32],
    pub sdf: &'a [f32],
    /// 1 in a sink's cells (`None`: the scene has no sinks).
    pub sink: Option<&'a [u32]>,
    pub solid_vel: &'a [f32],
    /// Whether any cell is solid or the distance field is anywhere nearer
    /// than `collision::FAR` (as `AdvectIn::obstacles`): without, every
    /// distance sample reads FAR and the push-out never acts, so the
    /// advance skips it (same result).
    pub obstacles: bool,
}

fn offset(k: u32) -> I3 {
    let u = unit((k / 2) as usize);
    let s = if k & 1 == 1 { 1 } else { -1 };
    [u[0] * s, u[1] * s, u[2] * s]
}

fn f3(c: I3) -> V3 {
    [c[0] as f32, c[1] as f32, c[2] as f32]
}

fn sub3(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn axpy(a: f32, x: V3, y: V3) -> V3 {
    [a * x[0] + y[0], a * x[1] + y[1], a * x[2] + y[2]]
}

impl Liquid<'_> {
    /// diffuse.wgsl's ww_fraction.
    pub fn fraction(&self, lat: &Lattice, x: V3) -> f32 {
        let g = lat.cell_lattice(x);
        let base = [floor_i32(g[0]), floor_i32(g[1]), floor_i32(g[2])];
        let fr = [
            g[0] - base[0] as f32,
            g[1] - base[1] as f32,
            g[2] - base[2] as f32,
        ];
        let (mut s, mut wsum) = (0.0f32, 0.0f32);
        for k in 0..8 {
            let c = add(base, corner(k));
            if !lat.cell_inside(c) {
                continue;
            }
            let j = lat.cell_index(c);
            if self.solid[j] != 0 {
                continue;
            }
            let w = corner_weight(k, fr);
            s += w * lat.density_ratio(self.density[j]);
            wsum += w;
        }
        if wsum > 1.0e-6 {
            s / wsum
        } else {
            0.0
        }
    }

    /// ww_liquid_velocity (the three face stencils from one set of splits,
    /// `Lattice::face_tris`: the same stencils to the bit).
    pub fn velocity(&self, lat: &Lattice, x: V3) -> V3 {
        lat.face_tris(x).map(|t| t.sample(self.faces))
    }

    /// ww_cell_velocity.
    fn cell_velocity(&self, lat: &Lattice, c: I3) -> V3 {
        [0, 1, 2].map(|a| {
            0.5 * (self.faces[lat.face_index(a, c)]
                + self.faces[lat.face_index(a, add(c, unit(a)))])
        })
    }

    /// ww_ratio.
    fn ratio(&self, lat: &Lattice, c: I3, fallback: f32) -> f32 {
        if !lat.cell_inside(c) {
            return fallback;
        }
        let j = lat.cell_index(c);
        if self.solid[j] != 0 {
            return fallback;
        }
        lat.density_ratio(self.density[j])
    }

    /// ww_normal.
    fn normal(&self, lat: &Lattice, c: I3) -> V3 {
        let r = self.ratio(lat, c, 0.0);
        let g = [0, 1, 2].map(|a| {
            let e = unit(a);
            self.ratio(lat, add(c, e), r)
                - self.ratio(lat, [c[0] - e[0], c[1] - e[1], c[2] - e[2]], r)
        });
        let l = length(g);
        if l < 0.25 {
            return [0.0; 3];
        }
        [-g[0] / l, -g[1] / l, -g[2] / l]
    }
}

/// whitewater_potential's `emission`: the count cell `i` asks for.
pub fn emission(lat: &Lattice, w: &WhitewaterParams, l: &Liquid, i: usize) -> u32 {
    if l.cell_type[i] != FLUID {
        return 0;
    }
    let c = lat.cell_decode(i);
    let surface = (0..6).any(|k| {
        let q = add(c, offset(k));
        lat.cell_inside(q) && is_air(l.cell_type[lat.cell_index(q)])
    });
    if !surface {
        return 0;
    }
    let u = l.cell_velocity(lat, c);
    let energy = potential(0.5 * dot(u, u), w.energy);
    if energy <= 0.0 {
        return 0;
    }
    let mut air = 0.0f32;
    for k in 0..6 {
        let q = add(c, offset(k));
        if !lat.cell_inside(q) || l.cell_type[lat.cell_index(q)] != FLUID {
            continue;
        }
        let d = sub3(u, l.cell_velocity(lat, q));
        let len = length(d);
        if len > 1.0e-6 {
            let o = f3(offset(k));
            air += len * (1.0 - dot(d, [-o[0], -o[1], -o[2]]) / len);
        }
    }
    air /= 6.0;
    let mut crest = 0.0f32;
    let nrm = l.normal(lat, c);
    let speed = length(u);
    if speed > 1.0e-6 && dot(u, nrm) >= CREST_ALIGN * speed {
        for k in 0..6 {
            let off = offset(k);
            if dot(f3(off), nrm) >= 0.0 {
                continue;
            }
            let q = add(c, off);
            if !lat.cell_inside(q) || l.solid[lat.cell_index(q)] != 0 {
                continue;
            }
            let nq = l.normal(lat, q);
            if dot(nq, nq) == 0.0 {
                continue;
            }
            crest += 1.0 - dot(nrm, nq);
        }
        crest /= 6.0;
    }
    let scale = w.expected * energy;
    let draw = |wanted: f32, d: u32| {
        let drawn = (wanted.min(EMIT_MAX as f32) + random(i as u32, w.serial, d)).floor();
        (drawn as u32).min(EMIT_MAX)
    };
    let n_crest = draw(scale * potential(crest, w.wave_crest), DRAW_CREST);
    let n_air = draw(scale * potential(air, w.trapped_air), DRAW_AIR).min(EMIT_MAX - n_crest);
    n_air | (n_crest << 16)
}

/// whitewater_potential over every cell: the counts, and their sum.
pub fn whitewater_potential(
    lat: &Lattice,
    w: &WhitewaterParams,
    l: &Liquid,
    counts: &mut [u32],
) -> u64 {
    counts
        .par_iter_mut()
        .with_min_len(MIN_LEN)
        .enumerate()
        .map(|(i, n)| {
            *n = emission(lat, w, l, i);
            ((*n & 0xffff) + (*n >> 16)) as u64
        })
        .sum()
}

/// whitewater_emit, in cell order: appends each cell's particles to
/// `out` (which holds the `w.count` slots in use), never past the
/// capacity.
pub fn whitewater_emit(
    lat: &Lattice,
    w: &WhitewaterParams,
    l: &Liquid,
    counts: &[u32],
    requested: u64,
    out: &mut Vec<Diffuse>,
) {
    let requested = requested.min(u32::MAX as u64) as u32;
    let free = w.capacity - w.count.min(w.capacity);
    let (h, o) = (lat.p.h, lat.p.origin);
    for (i, &asked) in counts.iter().enumerate() {
        if asked == 0 {
            continue;
        }
        let (mut air, mut crest) = (asked & 0xffff, asked >> 16);
        if requested > free {
            let share = free as f32 / requested as f32;
            air = (air as f32 * share).floor() as u32;
            crest = (crest as f32 * share).floor() as u32;
        }
        let n = air + crest;
        let ci = lat.cell_decode(i);
        let c = f3(ci);
        let shift = l.normal(lat, ci).map(|v| 0.5 * h * v);
        for k in 0..n {
            if out.len() >= w.capacity as usize {
                return;
            }
            let r = |j: u32| random(i as u32, w.serial, 4 * k + j);
            let (r1, r2, r3) = (r(1), r(2), r(3));
            let mut x = [
                o[0] + (c[0] + r1) * h,
                o[1] + (c[1] + r2) * h,
                o[2] + (c[2] + r3) * h,
            ];
            if k < crest {
                x = [0, 1, 2].map(|a| x[a] + shift[a]);
            }
            let [l0, l1] = w.lifetime;
            let t = r(4);
            let life = l0 * (1.0 - t) + l1 * t;
            let u = l.velocity(lat, x);
            out.push(Diffuse {
                pos: [x[0], x[1], x[2], 0.0],
                vel: [u[0], u[1], u[2], life],
                tag: [w.serial, i as u32 * EMIT_MAX + k, NO_ID, FOAM],
            });
        }
    }
}

/// whitewater_advance for one diffuse particle.
pub fn advance(lat: &Lattice, w: &WhitewaterParams, l: &Liquid, d: &mut Diffuse) {
    if d.tag[3] == DEAD {
        return;
    }
    let p = &lat.p;
    let dt = p.dt;
    let g = [p.gravity[0], p.gravity[1], p.gravity[2]];
    let x = [d.pos[0], d.pos[1], d.pos[2]];
    let mut v = [d.vel[0], d.vel[1], d.vel[2]];
    let life = d.vel[3] - dt;
    let f = l.fraction(lat, x);
    let mut kind = FOAM;
    if f < SPRAY_BELOW {
        kind = SPRAY;
    }
    if f > BUBBLE_ABOVE {
        kind = BUBBLE;
    }
    let mut xn;
    if kind == SPRAY {
        let k = w.drag;
        if k * dt < 1.0e-4 {
            xn = [0, 1, 2].map(|a| x[a] + dt * v[a] + (0.5 * dt * dt) * g[a]);
            v = [0, 1, 2].map(|a| v[a] + dt * g[a]);
        } else {
            let e = (-k * dt).exp();
            let terminal = g.map(|ga| ga / k);
            let s = (1.0 - e) / k;
            xn = [0, 1, 2].map(|a| x[a] + dt * terminal[a] + (v[a] - terminal[a]) * s);
            v = [0, 1, 2].map(|a| terminal[a] + (v[a] - terminal[a]) * e);
        }
    } else if kind == FOAM {
        let u1 = l.velocity(lat, x);
        let u2 = l.velocity(lat, axpy(0.5 * dt, u1, x));
        xn = axpy(dt, u2, x);
        v = u2;
    } else {
        let u = l.velocity(lat, x);
        let kd = w.bubble_drag;
        v = [0, 1, 2].map(|a| (v[a] + dt * (kd * u[a] - w.buoyancy * g[a])) / (1.0 + dt * kd));
        xn = axpy(dt, v, x);
    }

    let m = p.collision_margin;
    if l.obstacles {
        (xn, v) = lat.push_out(l.sdf, l.solid_vel, xn, v, m);
    }

    let lo = [0, 1, 2].map(|a| p.origin[a] + m);
    let hi = [0, 1, 2].map(|a| p.origin[a] + p.dims[a] as f32 * p.h - m);
    let mut dead = life <= 0.0;
    for a in 0..3 {
        if lat.domain_face_open(a, 0) && xn[a] < lo[a] {
            if xn[a] < lo[a] - m {
                dead = true;
            }
            continue;
        }
        if lat.domain_face_open(a, 1) && xn[a] > hi[a] {
            if xn[a] > hi[a] + m {
                dead = true;
            }
            continue;
        }
        if xn[a] < lo[a] {
            xn[a] = lo[a];
            v[a] = v[a].max(0.0);
        }
        if xn[a] > hi[a] {
            xn[a] = hi[a];
            v[a] = v[a].min(0.0);
        }
    }
    let cell = lat.cell_index(lat.cell_of(xn));
    if (l.obstacles && l.solid[cell] != 0) || l.sink.is_some_and(|s| s[cell] != 0) {
        dead = true;
    }
    d.pos = [xn[0], xn[1], xn[2], 0.0];
    d.vel = [v[0], v[1], v[2], life];
    d.tag[3] = if dead { DEAD } else { kind };
}

/// whitewater_advance over the first `w.count` particles.
pub fn whitewater_advance(lat: &Lattice, w: &WhitewaterParams, l: &Liquid, d: &mut [Diffuse]) {
    let n = (w.count as usize).min(d.len());
    d[..n]
        .par_iter_mut()
        .with_min_len(512)
        .for_each(|p| advance(lat, w, l, p));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_draws_are_uniform_and_repeatable() {
        let n = 100_000u32;
        let mean: f64 = (0..n).map(|i| random(i, 7, 3) as f64).sum::<f64>() / n as f64;
        assert!((mean - 0.5).abs() < 0.005, "mean {mean}");
        assert_eq!(random(12, 34, 56), random(12, 34, 56));
        assert_ne!(random(12, 34, 56), random(12, 35, 56));
        assert!((0..n).all(|i| (0.0..1.0).contains(&random(i, 1, 2))));
    }

    #[test]
    fn potential_clamps_into_its_range() {
        assert_eq!(potential(0.1, [0.5, 4.0]), 0.0);
        assert_eq!(potential(9.0, [0.5, 4.0]), 1.0);
        assert!((potential(2.25, [0.5, 4.0]) - 0.5).abs() < 1e-6);
    }
}
