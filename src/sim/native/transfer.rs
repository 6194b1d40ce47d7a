//! The transfers in native code, each named and written like its shader:
//! p2g_scatter, p2g_normalize, g2p_gather, flood_scatter + flood_columns.
//!
//! The scatter keeps the shader's fixed-point sums: integer addition does
//! not depend on the order, so every thread accumulates its share of the
//! particles into a grid of its own and the grids are added after, giving
//! the GPU's atomics' sums exactly, with no atomics and no sort.

use super::cells::MIN_LEN;
use super::lattice::{add, corner, corner_weight, floor, round, Lattice, Tri};
use rayon::prelude::*;

/// Largest velocity component the fixed point takes (p2g_scatter.wgsl).
const VMAX: f32 = 1000.0;
/// Fixed-point scale of the flood columns' velocity sums (flood_scatter.wgsl).
const VSCALE: f32 = 1024.0;
/// Particles per rayon task in the gathers.
const PARTICLES_PER_TASK: usize = 1024;

/// The P2G sums: weight and momentum per face (side by side: one cache line
/// per update), density and count per cell.
#[derive(Debug, Clone, Default)]
pub struct Sums {
    pub face: Vec<[i32; 2]>,
    pub density: Vec<i32>,
    pub count: Vec<u32>,
}

impl Sums {
    pub fn new(faces: usize, cells: usize) -> Sums {
        Sums {
            face: vec![[0; 2]; faces],
            density: vec![0; cells],
            count: vec![0; cells],
        }
    }

    fn clear(&mut self, faces: bool) {
        if faces {
            self.face.fill([0; 2]);
        }
        self.density.fill(0);
        self.count.fill(0);
    }
}

/// Adds `x` to `*acc` as the shader's atomicAdd does (wrapping), telling
/// whether the sum left the i32 range.
fn add_checked(acc: &mut i32, x: i32) -> bool {
    let (sum, over) = acc.overflowing_add(x);
    *acc = sum;
    over
}

fn fixed(lat: &Lattice, x: f32) -> i32 {
    round(x.clamp(-VMAX, VMAX) * lat.p.fixed_scale) as i32
}

/// One particle's splat (the body of p2g_scatter.wgsl); returns its
/// overflow flag (1: a sum overflowed, 2: faster than VMAX).
fn scatter_one(
    lat: &Lattice,
    solid: &[u32],
    x: [f32; 3],
    v: [f32; 3],
    s: &mut Sums,
    faces: bool,
) -> u32 {
    let mut flag = 0;
    if v.iter().any(|c| c.abs() > VMAX) {
        flag = 2;
    }
    let mut over = false;
    for axis in (0..3).filter(|_| faces) {
        let g = lat.face_lattice(axis, x);
        let fl = [floor(g[0]), floor(g[1]), floor(g[2])];
        let base = [fl[0] as i32, fl[1] as i32, fl[2] as i32];
        let fr = [g[0] - fl[0], g[1] - fl[1], g[2] - fl[2]];
        let d = lat.face_dims(axis);
        let va = v[axis];
        if (0..3).all(|a| base[a] >= 0 && base[a] + 1 < d[a]) {
            // Every corner inside: indices from the lower one.
            let (dx, dy) = (d[0] as usize, d[1] as usize);
            let t = Tri::new(lat.face_index(axis, base), [1, dx, dx * dy], fr);
            for k in 0..8 {
                let (f, w) = (t.index(k), t.weight(k));
                let e = &mut s.face[f];
                over |= add_checked(&mut e[0], fixed(lat, w));
                over |= add_checked(&mut e[1], fixed(lat, w * va));
            }
            continue;
        }
        for k in 0..8 {
            let c = add(base, corner(k));
            if !lat.face_inside(axis, c) {
                continue;
            }
            let w = corner_weight(k, fr);
            let f = lat.face_index(axis, c);
            let e = &mut s.face[f];
            over |= add_checked(&mut e[0], fixed(lat, w));
            over |= add_checked(&mut e[1], fixed(lat, w * va));
        }
    }
    if over {
        flag = flag.max(1);
    }
    let g = lat.cell_lattice(x);
    let fl = [floor(g[0]), floor(g[1]), floor(g[2])];
    let base = [fl[0] as i32, fl[1] as i32, fl[2] as i32];
    let fr = [g[0] - fl[0], g[1] - fl[1], g[2] - fl[2]];
    let home = lat.cell_of(x);
    let d = lat.dims();
    let inside = (0..3).all(|a| base[a] >= 0 && base[a] + 1 < d[a]);
    let (nx, ny) = (d[0] as usize, d[1] as usize);
    let t = Tri::new(
        if inside { lat.cell_index(base) } else { 0 },
        [1, nx, nx * ny],
        fr,
    );
    for k in 0..8 {
        // The corner itself unless it is outside or closed (splat.wgsl).
        let direct = inside.then(|| t.index(k)).filter(|&i| solid[i] == 0);
        let i = direct.unwrap_or_else(|| lat.splat_cell(solid, base, k, home));
        s.density[i] = s.density[i].wrapping_add(fixed(lat, t.weight(k)));
    }
    let h = lat.cell_index(home);
    s.count[h] += 1;
    flag
}

/// p2g_scatter.wgsl over the first `lat.p.dims[3]` particles into `out`
/// (cleared first); `spare` holds the other threads' grids between calls.
/// `faces: false` sums the cells only, leaving the face sums as they were
/// (the seeding's relaxation reads no face velocity). Returns the overflow flag.
pub fn p2g_scatter(
    lat: &Lattice,
    pos: &[[f32; 4]],
    vel: &[[f32; 4]],
    solid: &[u32],
    out: &mut Sums,
    spare: &mut Vec<Sums>,
    faces: bool,
) -> u32 {
    let n = lat.p.dims[3] as usize;
    let threads = rayon::current_num_threads().clamp(1, n.div_ceil(PARTICLES_PER_TASK).max(1));
    let chunk = n.div_ceil(threads).max(1);
    let (nf, nc) = (out.face.len(), out.density.len());
    spare.resize_with(threads - 1, || Sums::new(nf, nc));
    let mut grids: Vec<&mut Sums> = std::iter::once(out).chain(spare.iter_mut()).collect();
    let flags: u32 = grids
        .par_iter_mut()
        .enumerate()
        .map(|(t, s)| {
            s.clear(faces);
            let mut flag = 0;
            for p in t * chunk..((t + 1) * chunk).min(n) {
                let (x, v) = (pos[p], vel[p]);
                if x[3] != 0.0 {
                    continue;
                }
                flag = flag.max(scatter_one(
                    lat,
                    solid,
                    [x[0], x[1], x[2]],
                    [v[0], v[1], v[2]],
                    s,
                    faces,
                ));
            }
            flag
        })
        .reduce(|| 0, u32::max);
    let (first, rest) = grids.split_first_mut().expect("one grid at least");
    let rest: &[&mut Sums] = rest;
    let merged: &mut [[i32; 2]] = if faces { &mut first.face } else { &mut [] };
    let over = merged
        .par_iter_mut()
        .enumerate()
        .with_min_len(MIN_LEN)
        .map(|(i, d)| {
            let mut over = false;
            for s in rest {
                over |= add_checked(&mut d[0], s.face[i][0]);
                over |= add_checked(&mut d[1], s.face[i][1]);
            }
            u32::from(over)
        })
        .reduce(|| 0, u32::max);
    first
        .density
        .par_iter_mut()
        .zip(first.count.par_iter_mut())
        .enumerate()
        .with_min_len(MIN_LEN)
        .for_each(|(i, (d, c))| {
            for s in rest {
                *d = d.wrapping_add(s.density[i]);
                *c += s.count[i];
            }
        });
    flags.max(over)
}

/// p2g_normalize.wgsl: face velocity = momentum / weight; untouched faces invalid.
pub fn p2g_normalize(lat: &Lattice, sums: &Sums, faces: &mut [f32], valid: &mut [u32]) {
    let min_w = 1.0e-4 * lat.p.fixed_scale;
    faces
        .par_iter_mut()
        .zip(valid.par_iter_mut())
        .enumerate()
        .with_min_len(MIN_LEN)
        .for_each(|(f, (u, ok))| {
            let [w, m] = sums.face[f];
            if w as f32 > min_w {
                *u = m as f32 / w as f32;
                *ok = 1;
            } else {
                *u = 0.0;
                *ok = 0;
            }
        });
}

/// g2p_gather.wgsl: the FLIP/PIC blend of the grid's new velocity and its change.
pub fn g2p_gather(
    lat: &Lattice,
    pos: &[[f32; 4]],
    vel: &mut [[f32; 4]],
    faces: &[f32],
    faces_old: &[f32],
) {
    let r = lat.p.flip_ratio;
    let n = lat.p.dims[3] as usize;
    vel[..n]
        .par_iter_mut()
        .zip(&pos[..n])
        .with_min_len(PARTICLES_PER_TASK)
        .for_each(|(v, x)| {
            if x[3] != 0.0 {
                return;
            }
            let x = [x[0], x[1], x[2]];
            let mut out = [0.0f32; 3];
            for (a, o) in out.iter_mut().enumerate() {
                let t = lat.face_tri(a, x);
                let (mut pic, mut old) = (0.0f32, 0.0f32);
                for k in 0..8 {
                    let (f, w) = (t.index(k), t.weight(k));
                    pic += w * faces[f];
                    old += w * faces_old[f];
                }
                let flip = v[a] + (pic - old);
                *o = pic * (1.0 - r) + flip * r;
            }
            v[..3].copy_from_slice(&out);
        });
}

/// flood_scatter.wgsl + flood_columns.wgsl: per (x, y) column the depth
/// (particles / ppc * h) and the mean particle speed.
pub fn flood_columns(
    lat: &Lattice,
    pos: &[[f32; 4]],
    vel: &[[f32; 4]],
    count: &[u32],
) -> (Vec<f32>, Vec<f32>) {
    let p = &lat.p;
    let (nx, ny, nz) = (p.dims[0] as usize, p.dims[1] as usize, p.dims[2] as usize);
    let columns = nx * ny;
    let mut col_n = vec![0u32; columns];
    let mut col_v = vec![0i32; 3 * columns];
    for (x, v) in pos.iter().zip(vel).take(p.dims[3] as usize) {
        if x[3] != 0.0 {
            continue;
        }
        let c = lat.cell_of([x[0], x[1], x[2]]);
        let col = c[0] as usize + nx * c[1] as usize;
        col_n[col] += 1;
        for a in 0..3 {
            let va = v[a].clamp(-100.0, 100.0);
            col_v[3 * col + a] = col_v[3 * col + a].wrapping_add(round(va * VSCALE) as i32);
        }
    }
    let mut depth = vec![0.0f32; columns];
    let mut speed = vec![0.0f32; columns];
    for col in 0..columns {
        let mut fill = 0.0f32;
        for k in 0..nz {
            fill += count[col + columns * k] as f32 / p.rest_density;
        }
        depth[col] = p.h * fill;
        let n = col_n[col];
        if n > 0 {
            let s = [
                col_v[3 * col] as f32 / 1024.0,
                col_v[3 * col + 1] as f32 / 1024.0,
                col_v[3 * col + 2] as f32 / 1024.0,
            ];
            speed[col] = super::lattice::length(s) / n as f32;
        }
    }
    (depth, speed)
}
