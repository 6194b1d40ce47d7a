//! motion.wgsl in native code: the moving solids' velocity at a point.

use super::{dot, length, Lattice, V3};

impl Lattice {
    /// The face field `solid_vel` sampled at x (0 while no solid moves).
    #[inline]
    /// motion.wgsl's push_out: a point nearer the solids than `m` projected
    /// out along the distance field (up to three times), the velocity into
    /// a solid removed relative to the solid's.
    pub fn push_out(
        &self,
        sdf: &[f32],
        solid_vel: &[f32],
        mut x: V3,
        mut v: V3,
        m: f32,
    ) -> (V3, V3) {
        for _ in 0..3 {
            let phi = self.sample_sdf(sdf, x);
            if phi >= m {
                break;
            }
            let g = self.sdf_gradient(sdf, x);
            let len = length(g);
            if len <= 1.0e-12 {
                break;
            }
            let n = [g[0] / len, g[1] / len, g[2] / len];
            x = [0, 1, 2].map(|a| x[a] + (m - phi) * n[a]);
            let us = self.solid_velocity(solid_vel, x);
            let vn = dot([v[0] - us[0], v[1] - us[1], v[2] - us[2]], n);
            if vn < 0.0 {
                v = [0, 1, 2].map(|a| v[a] + -vn * n[a]);
            }
        }
        (x, v)
    }

    pub fn solid_velocity(&self, solid_vel: &[f32], x: V3) -> V3 {
        if self.p.motion[0] == 0.0 {
            return [0.0; 3];
        }
        [0, 1, 2].map(|a| self.sample_faces(solid_vel, a, x))
    }
}
