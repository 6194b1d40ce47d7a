//! The scene's fastest plausible speed, from which the substep cap is
//! derived when `physics.max_substeps` is absent (`sim::timestep::substep_cap`).

use super::Scene;

impl Scene {
    /// The fastest speed the scene can plausibly reach, m/s: twice the
    /// largest of the free fall over the domain's height along gravity, the
    /// sources' and fluid blocks' initial speeds and the moving obstacles'
    /// translation speeds between
    /// their keys (an impact can double a speed; a `motion_file`'s samples
    /// and rotations are not counted).
    pub fn plausible_speed(&self) -> f64 {
        let g = self.physics.gravity;
        let g_norm = self.physics.gravity_norm();
        let height = if g_norm > 0.0 {
            (0..3)
                .map(|a| (self.domain.max[a] - self.domain.min[a]) * (g[a] / g_norm).abs())
                .sum::<f64>()
        } else {
            0.0
        };
        let fall = (2.0 * g_norm * height).sqrt();
        let norm = |v: &[f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let sources = self
            .sources
            .iter()
            .map(|s| norm(&s.velocity))
            .chain(self.fluid.iter().map(|f| norm(&f.velocity)));
        let movers = self.obstacles.iter().flat_map(|o| {
            o.motion.windows(2).map(|k| {
                let dt = k[1].0 - k[0].0;
                let d = [0, 1, 2].map(|a| k[1].1[a] - k[0].1[a]);
                if dt > 0.0 {
                    norm(&d) / dt
                } else {
                    0.0
                }
            })
        });
        2.0 * sources.chain(movers).fold(fall, f64::max)
    }
}
