//! Inflow sources (scene `sources`, docs/flood.md): particles emitted inside
//! a box or a closed mesh at the hydrograph's discharge. Source `s` has emitted
//! `floor(V_s(t) / v_p)` particles by time t (V_s the exact integral of its
//! piecewise-linear Q, v_p = h^3 / ppc the volume a particle carries), so
//! the fractional remainder is carried from substep to substep and the
//! emitted volume never differs from the integral of Q dt by more than one
//! particle. The k-th particle of a source takes site `(k * stride) mod M`
//! of the source's particle lattice (M sites, about one per sub-cell of
//! the box, or the sub-cell centres inside the mesh; those in solid cells
//! left out; `stride` coprime to M near 0.618 M, so consecutive
//! particles spread over the box and every site is used once per M), with
//! the seeding's jitter hashed from (source, k): the same on every machine.
//! Emitted particles carry vel.w = s + 1 (seeded ones -(block + 1)), which is how a
//! restored world counts what each source has emitted.

use crate::collision::SolidField;
use crate::scene::Scene;

/// The lattice sites of one source's box.
pub struct SourceSites {
    sites: Vec<[f64; 3]>,
    /// Sites inside the domain and outside solid cells (`sites` holds only
    /// those, unless there is none).
    free: usize,
    stride: u64,
    /// Sub-cell size per axis (the jitter's extent).
    spacing: [f64; 3],
    velocity: [f32; 3],
    jitter: f64,
    tag: f32,
}

fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

impl SourceSites {
    /// A box source's sites: a lattice of about one site per sub-cell over
    /// the box. A mesh source's: the sub-cell samples inside its mesh
    /// (`solids.regions`, collision::regions). Sites in solid cells are left
    /// out, and so are sites outside the domain (a source with no other
    /// site keeps them all: `bake` refuses it first).
    pub fn new(scene: &Scene, solids: &SolidField, index: usize) -> SourceSites {
        let src = &scene.sources[index];
        let grid = &solids.grid;
        let per_axis = (scene.physics.particles_per_cell as f64).cbrt().round();
        let sub = grid.cell_size / per_axis;
        let mut all = Vec::new();
        let mut free = Vec::new();
        let mut keep = |p: [f64; 3]| {
            let cell = [0, 1, 2].map(|a| ((p[a] - grid.origin[a]) / grid.cell_size).floor());
            all.push(p);
            let inside = (0..3).all(|a| cell[a] >= 0.0 && cell[a] < grid.dims[a] as f64);
            if inside
                && solids.solid[grid.index(cell[0] as u32, cell[1] as u32, cell[2] as u32)] == 0
            {
                free.push(p);
            }
        };
        let mask = solids.regions.sources.get(index).and_then(Option::as_ref);
        let spacing = match (&src.aabb, mask) {
            (Some(b), _) => {
                let size = b.size();
                let n = [0, 1, 2].map(|a| ((size[a] / sub).round() as u64).max(1));
                let spacing = [0, 1, 2].map(|a| size[a] / n[a] as f64);
                for k in 0..n[2] {
                    for j in 0..n[1] {
                        for i in 0..n[0] {
                            let c = [i, j, k];
                            keep([0, 1, 2].map(|a| b.min[a] + (c[a] as f64 + 0.5) * spacing[a]));
                        }
                    }
                }
                spacing
            }
            (None, Some(m)) => {
                for k in 0..m.dims[2] as i64 {
                    for j in 0..m.dims[1] as i64 {
                        for i in 0..m.dims[0] as i64 {
                            let c = [m.lo[0] + i, m.lo[1] + j, m.lo[2] + k];
                            if m.contains(c) {
                                keep([0, 1, 2].map(|a| grid.origin[a] + (c[a] as f64 + 0.5) * sub));
                            }
                        }
                    }
                }
                [sub; 3]
            }
            (None, None) => [sub; 3],
        };
        let n_free = free.len();
        let sites = if free.is_empty() { all } else { free };
        let m = sites.len() as u64;
        let mut stride = ((m as f64 * 0.618_033_988_75).round() as u64).max(1);
        while gcd(stride, m) != 1 {
            stride += 1;
        }
        let v = src.velocity;
        SourceSites {
            sites,
            free: n_free,
            stride,
            spacing,
            velocity: [v[0] as f32, v[1] as f32, v[2] as f32],
            jitter: scene.physics.jitter,
            tag: (index + 1) as f32,
        }
    }

    /// Sites inside the domain and outside solid cells: 0 when the source
    /// could emit nowhere (a box or mesh whose sites all lie inside
    /// obstacles or outside the domain; the bake refuses it, naming the
    /// source).
    pub fn free_sites(scene: &Scene, solids: &SolidField, index: usize) -> usize {
        SourceSites::new(scene, solids, index).free
    }

    /// Position and velocity lanes of the source's `k`-th particle.
    /// (A source with no site at all, reachable only when the bake's check
    /// is bypassed, emits at the origin.)
    pub fn particle(&self, k: u64) -> ([f32; 4], [f32; 4]) {
        let m = (self.sites.len() as u64).max(1);
        let site = (k % m) * self.stride % m;
        let c = self.sites.get(site as usize).copied().unwrap_or([0.0; 3]);
        let r = super::seed::jitter_of([k, site, self.tag as u64], 0x5eed, self.jitter);
        let p = [0, 1, 2].map(|a| (c[a] + (r[a] - 0.5) * self.spacing[a]) as f32);
        let v = self.velocity;
        ([p[0], p[1], p[2], 0.0], [v[0], v[1], v[2], self.tag])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::scene_grid;

    #[test]
    fn sites_are_all_used_once_per_cycle_and_stay_in_the_box() {
        let scene = Scene::parse(
            r#"{"domain":{"min":[0,0,0],"max":[1,0.5,0.5],"cell_size":0.125},
                "fluid":[{"box":{"min":[0,0,0],"max":[0.25,0.5,0.25]}}],
                "sources":[{"box":{"min":[0.5,0,0],"max":[0.75,0.25,0.25]},
                            "hydrograph":[[0,0.1],[1,0.1]],"velocity":[1,0,0]}]}"#,
            std::path::Path::new("s.json"),
        )
        .unwrap();
        let solids = SolidField::empty(scene_grid(&scene));
        let s = SourceSites::new(&scene, &solids, 0);
        let m = s.sites.len() as u64;
        assert_eq!(m, 4 * 4 * 4);
        let mut seen = std::collections::HashSet::new();
        for k in 0..m {
            let (p, v) = s.particle(k);
            assert!(
                p[0] >= 0.5 && p[0] <= 0.75 && p[1] <= 0.25 && p[2] <= 0.25,
                "{p:?}"
            );
            assert_eq!(v, [1.0, 0.0, 0.0, 1.0]);
            seen.insert(((k % m) * s.stride) % m);
        }
        assert_eq!(seen.len() as u64, m);
        // 0.1 m^3/s for 0.5 s over h^3 / 8 per particle.
        let vp = 0.125f64.powi(3) / 8.0;
        assert_eq!(scene.emitted_by(0, 0.5), (0.05 / vp).floor() as u64);
    }
}
