//! The substep cap per frame: what `physics.max_substeps` says, or, when it
//! is absent, what the scene's fastest plausible speed needs. A fixed cap
//! (64) stopped fine, fast runs that were not blowing up: 20 m/s at
//! 1/128 m needs about 90 substeps a frame at cfl 1.

use super::Scene;

/// Substeps a frame may take, and why.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SubstepCap {
    pub cap: u32,
    /// Whether the cap was derived (`physics.max_substeps` absent).
    pub derived: bool,
    /// The scene's fastest plausible speed, m/s ([`Scene::plausible_speed`]).
    pub plausible_speed: f64,
}

/// The derived cap never falls below this (the fixed cap of earlier
/// scenes: a run that fitted it still fits).
const FLOOR: u32 = 64;

/// Impacts, jets and a frame's last two half substeps: the derived cap
/// allows twice the substeps the plausible speed needs.
const HEADROOM: f64 = 2.0;

impl Scene {
    /// The fastest speed the scene can plausibly reach, m/s: twice the
    /// largest of the free fall over the domain's height along gravity, the
    /// sources' and fluid blocks' initial speeds and the moving obstacles'
    /// translation speeds between
    /// their keys (an impact can double a speed; a `motion_file`'s samples
    /// and rotations are not counted).
    pub fn plausible_speed(&self) -> f64 {
        let g = self.physics.gravity;
        let g_norm = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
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

    /// The substep cap per frame (module doc).
    pub fn substep_cap(&self) -> SubstepCap {
        let v = self.plausible_speed();
        if let Some(cap) = self.physics.max_substeps {
            return SubstepCap {
                cap,
                derived: false,
                plausible_speed: v,
            };
        }
        let h = self.domain.cell_size;
        let g = self.physics.gravity;
        let g_norm = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
        let frame = 1.0 / self.output.fps;
        let dt = crate::sim::timestep::max_dt(v, h, g_norm, self.physics.cfl);
        let need = if dt > 0.0 {
            HEADROOM * frame / dt
        } else {
            f64::INFINITY
        };
        SubstepCap {
            cap: need.ceil().clamp(FLOOR as f64, u32::MAX as f64) as u32,
            derived: true,
            plausible_speed: v,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn scene(extra: &str) -> Scene {
        let text = format!(
            r#"{{"domain":{{"min":[0,0,0],"max":[1,0.5,1],"cell_size":0.0078125}},
               "fluid":[{{"box":{{"min":[0,0,0],"max":[0.5,0.5,0.5]}}}}]{extra}}}"#
        );
        Scene::parse(&text, Path::new("s.json")).unwrap()
    }

    #[test]
    fn the_cap_follows_the_fastest_plausible_speed() {
        // 1 m high: free fall 4.43 m/s, plausible 8.86; at 1/128 m and
        // 30 fps that needs 40.5 substeps a frame, 81 with the headroom.
        let s = scene("");
        let cap = s.substep_cap();
        assert!((cap.plausible_speed - 2.0 * (2.0f64 * 9.81).sqrt()).abs() < 1e-9);
        assert!(cap.derived);
        assert_eq!(cap.cap, 81);
        // A 20 m/s source raises it: 40 m/s plausible.
        let fast = scene(
            r#","sources":[{"box":{"min":[0,0,0.5],"max":[0.1,0.5,0.6]},"velocity":[20,0,0],"hydrograph":[[0,0.01],[1,0.01]]}]"#,
        );
        assert!((fast.substep_cap().plausible_speed - 40.0).abs() < 1e-9);
        assert!(fast.substep_cap().cap > 2 * 88, "{:?}", fast.substep_cap());
        // A coarse, slow scene keeps the floor; a set cap is the cap.
        let coarse = Scene::parse(
            r#"{"domain":{"min":[0,0,0],"max":[1,1,1],"cell_size":0.25},"fluid":[{"box":{"min":[0,0,0],"max":[0.5,0.5,0.5]}}]}"#,
            Path::new("s.json"),
        )
        .unwrap();
        assert_eq!(coarse.substep_cap().cap, FLOOR);
        let set = scene(r#","physics":{"max_substeps":7}"#);
        assert_eq!(
            (set.substep_cap().cap, set.substep_cap().derived),
            (7, false)
        );
    }
}
