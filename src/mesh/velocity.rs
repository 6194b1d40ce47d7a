//! Per-vertex liquid velocity for motion blur: the kernel-weighted mean of
//! the particles' velocities around each vertex.

use super::levelset::Sources;
use rayon::prelude::*;

/// Particles sorted by cubic bin, one kernel radius wide: a bin's particles
/// are a contiguous run, and a row of three bins along x is one run too.
/// Sorted rather than a dense table so that memory follows the particles.
struct Bins {
    origin: [f64; 3],
    size: f64,
    keys: Vec<u64>,
    order: Vec<u32>,
}

const BITS: u32 = 21;
const MAX_BIN: u64 = (1 << BITS) - 1;

impl Bins {
    fn of(pos: &[[f32; 3]], size: f64) -> Bins {
        let mut origin = [f64::INFINITY; 3];
        for p in pos {
            for (o, &x) in origin.iter_mut().zip(p) {
                *o = o.min(f64::from(x));
            }
        }
        let mut b = Bins { origin, size, keys: Vec::new(), order: Vec::new() };
        let mut pairs: Vec<(u64, u32)> = pos.par_iter().enumerate().map(|(i, p)| (b.key(b.coords(*p)), i as u32)).collect();
        pairs.par_sort_unstable();
        b.keys = pairs.iter().map(|p| p.0).collect();
        b.order = pairs.iter().map(|p| p.1).collect();
        b
    }

    fn coords(&self, p: [f32; 3]) -> [u64; 3] {
        [0, 1, 2].map(|a| (((f64::from(p[a]) - self.origin[a]) / self.size).floor().max(0.0) as u64).min(MAX_BIN))
    }

    fn key(&self, c: [u64; 3]) -> u64 {
        c[0] | c[1] << BITS | c[2] << (2 * BITS)
    }

    /// Particles of bins `x0..=x1` in row `(y, z)`.
    fn row(&self, x0: u64, x1: u64, y: u64, z: u64) -> &[u32] {
        let (k0, k1) = (self.key([x0, y, z]), self.key([x1, y, z]));
        let s = self.keys.partition_point(|&k| k < k0);
        let e = s + self.keys[s..].partition_point(|&k| k <= k1);
        &self.order[s..e]
    }
}

/// Velocity at each vertex; zero where no particle is within `support`.
pub fn interpolate(src: &Sources, verts: &[[f32; 3]], support: f64) -> Vec<[f32; 3]> {
    if src.pos.is_empty() {
        return vec![[0.0; 3]; verts.len()];
    }
    let bins = Bins::of(&src.pos, support);
    let r2 = support * support;
    verts
        .par_iter()
        .map(|&v| {
            let c = bins.coords(v);
            let mut acc = [0f64; 3];
            let mut wsum = 0f64;
            for z in c[2].saturating_sub(1)..=(c[2] + 1).min(MAX_BIN) {
                for y in c[1].saturating_sub(1)..=(c[1] + 1).min(MAX_BIN) {
                    for &i in bins.row(c[0].saturating_sub(1), (c[0] + 1).min(MAX_BIN), y, z) {
                        let p = src.pos[i as usize];
                        let d2: f64 = (0..3).map(|a| (f64::from(p[a]) - f64::from(v[a])).powi(2)).sum();
                        if d2 < r2 {
                            let w = (1.0 - d2 / r2).powi(3);
                            wsum += w;
                            for (acc, &v) in acc.iter_mut().zip(&src.vel[i as usize]) {
                                *acc += w * f64::from(v);
                            }
                        }
                    }
                }
            }
            if wsum > 0.0 {
                acc.map(|x| (x / wsum) as f32)
            } else {
                [0.0; 3]
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearby_particles_set_the_velocity() {
        let src = Sources {
            pos: vec![[0.0, 0.0, 0.0], [0.05, 0.0, 0.0], [5.0, 5.0, 5.0]],
            vel: vec![[1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 9.0, 0.0]],
        };
        let v = interpolate(&src, &[[0.02, 0.0, 0.0], [2.5, 2.5, 2.5]], 0.1);
        assert!((v[0][0] - 1.0).abs() < 1e-6 && v[0][1] == 0.0);
        assert_eq!(v[1], [0.0; 3]);
    }
}
