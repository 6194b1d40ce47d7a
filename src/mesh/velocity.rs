//! Per-vertex liquid velocity for motion blur: the kernel-weighted mean of
//! the particles' velocities around each vertex.

use super::levelset::Sources;
use rayon::prelude::*;

/// Particles grouped by cubic bin (counting sort), bins at least one kernel
/// radius wide. The table is dense over the particles' bounds but never has
/// more than about eight bins per particle (or 2^20): sparse frames in a large
/// domain get wider bins rather than a huge table.
struct Bins {
    origin: [f64; 3],
    size: f64,
    dims: [usize; 3],
    start: Vec<u32>,
    items: Vec<u32>,
}

impl Bins {
    fn of(pos: &[[f32; 3]], support: f64) -> Bins {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in pos {
            for a in 0..3 {
                lo[a] = lo[a].min(f64::from(p[a]));
                hi[a] = hi[a].max(f64::from(p[a]));
            }
        }
        let extent = [0, 1, 2].map(|a| (hi[a] - lo[a]).max(0.0));
        let max_bins = (8 * pos.len()).max(1 << 20) as f64;
        let volume: f64 = extent.iter().map(|e| e + support).product();
        let size = support.max((volume / max_bins).cbrt());
        let dims = extent.map(|e| (e / size).floor() as usize + 1);
        let mut b = Bins {
            origin: lo,
            size,
            dims,
            start: Vec::new(),
            items: Vec::new(),
        };
        let cell: Vec<u32> = pos.par_iter().map(|p| b.bin(b.coords(*p)) as u32).collect();
        let n = dims[0] * dims[1] * dims[2];
        let mut start = vec![0u32; n + 1];
        for &c in &cell {
            start[c as usize + 1] += 1;
        }
        for i in 0..n {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut items = vec![0u32; pos.len()];
        for (i, &c) in cell.iter().enumerate() {
            items[fill[c as usize] as usize] = i as u32;
            fill[c as usize] += 1;
        }
        b.start = start;
        b.items = items;
        b
    }

    fn coords(&self, p: [f32; 3]) -> [usize; 3] {
        [0, 1, 2].map(|a| {
            (((f64::from(p[a]) - self.origin[a]) / self.size)
                .floor()
                .max(0.0) as usize)
                .min(self.dims[a] - 1)
        })
    }

    fn bin(&self, c: [usize; 3]) -> usize {
        c[0] + self.dims[0] * (c[1] + self.dims[1] * c[2])
    }

    /// Particles of bins `x0..=x1` in row `(y, z)`: one contiguous run.
    fn row(&self, x0: usize, x1: usize, y: usize, z: usize) -> &[u32] {
        let (s, e) = (
            self.start[self.bin([x0, y, z])],
            self.start[self.bin([x1, y, z]) + 1],
        );
        &self.items[s as usize..e as usize]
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
            let d = bins.dims;
            for z in c[2].saturating_sub(1)..=(c[2] + 1).min(d[2] - 1) {
                for y in c[1].saturating_sub(1)..=(c[1] + 1).min(d[1] - 1) {
                    for &i in bins.row(c[0].saturating_sub(1), (c[0] + 1).min(d[0] - 1), y, z) {
                        let p = src.pos[i as usize];
                        let d2: f64 = (0..3)
                            .map(|a| (f64::from(p[a]) - f64::from(v[a])).powi(2))
                            .sum();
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
