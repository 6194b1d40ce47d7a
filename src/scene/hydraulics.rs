//! The hydraulic sections of a scene (docs/flood.md, "Hydraulics"): which
//! faces of the domain are open (water leaves there), inflow sources with a
//! discharge hydrograph, and bed friction (Manning's n). Plain data and its
//! checks; the simulation reads them in `crate::sim`.

use super::{finite, Aabb, Domain, Invalid, Region, SceneError, Vec3};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// What a face of the domain is.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum Boundary {
    /// A solid, free-slip wall (the default).
    #[default]
    Wall,
    /// Water leaves freely: pressure zero one cell beyond the face, the face
    /// velocity is free, particles that cross it are removed.
    Open,
}

/// The six faces of the domain.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Boundaries {
    pub x_min: Boundary,
    pub x_max: Boundary,
    pub y_min: Boundary,
    pub y_max: Boundary,
    pub z_min: Boundary,
    pub z_max: Boundary,
}

/// Field names of the faces, in the order of `Boundaries::face` (axis, side).
pub const FACE_NAMES: [&str; 6] = ["x_min", "x_max", "y_min", "y_max", "z_min", "z_max"];

impl Boundaries {
    /// Sets face (`axis`, `side`: 0 min, 1 max).
    pub fn set(&mut self, axis: usize, side: usize, b: Boundary) {
        *[
            &mut self.x_min,
            &mut self.x_max,
            &mut self.y_min,
            &mut self.y_max,
            &mut self.z_min,
            &mut self.z_max,
        ][2 * axis + side] = b;
    }

    /// Face `2 * axis + side` (side 0: min, 1: max).
    pub fn face(&self, k: usize) -> Boundary {
        [
            self.x_min, self.x_max, self.y_min, self.y_max, self.z_min, self.z_max,
        ][k]
    }

    pub fn is_open(&self, axis: usize, side: usize) -> bool {
        self.face(2 * axis + side) == Boundary::Open
    }

    /// Bit `2 * axis + side` set for every open face (the GPU's mask).
    pub fn open_mask(&self) -> u32 {
        (0..6)
            .filter(|&k| self.face(k) == Boundary::Open)
            .map(|k| 1u32 << k)
            .sum()
    }

    pub fn any_open(&self) -> bool {
        self.open_mask() != 0
    }
}

/// An inflow: particles emitted inside **one of** a `box` or a closed
/// `stl` mesh (placed as STL obstacles are) at the discharge of the
/// hydrograph, with an initial velocity.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Source {
    #[serde(rename = "box", default, skip_serializing_if = "Option::is_none")]
    pub aabb: Option<Aabb>,
    /// Closed STL mesh, relative to the scene file: particles are emitted
    /// at the sub-cell samples inside it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stl: Option<PathBuf>,
    #[serde(default = "super::one", skip_serializing_if = "super::is_one")]
    pub scale: f64,
    #[serde(default, skip_serializing_if = "super::is_zero")]
    pub rotate_deg: Vec3,
    #[serde(default, skip_serializing_if = "super::is_zero")]
    pub translate: Vec3,
    /// `[t_s, Q_m3_s]` points, times increasing; Q is linear between them
    /// and zero before the first and after the last.
    pub hydrograph: Vec<[f64; 2]>,
    /// Velocity of the emitted particles, m/s.
    #[serde(default)]
    pub velocity: Vec3,
}

impl Source {
    /// Where the source emits.
    pub fn region(&self) -> Region {
        Region {
            aabb: self.aabb,
            stl: self.stl.clone(),
            scale: self.scale,
            rotate_deg: self.rotate_deg,
            translate: self.translate,
        }
    }

    /// Discharge at time `t`, m^3/s.
    pub fn discharge(&self, t: f64) -> f64 {
        let g = &self.hydrograph;
        for w in g.windows(2) {
            let ([t0, q0], [t1, q1]) = (w[0], w[1]);
            if t >= t0 && t <= t1 {
                let s = if t1 > t0 { (t - t0) / (t1 - t0) } else { 0.0 };
                return q0 + s * (q1 - q0);
            }
        }
        0.0
    }

    /// Volume emitted from 0 to `t`, m^3: the exact integral of the
    /// piecewise-linear hydrograph.
    pub fn volume_until(&self, t: f64) -> f64 {
        let mut v = 0.0;
        for w in self.hydrograph.windows(2) {
            let ([t0, q0], [t1, q1]) = (w[0], w[1]);
            if t <= t0 {
                break;
            }
            let te = t.min(t1);
            let qe = q0 + (q1 - q0) * (te - t0) / (t1 - t0);
            v += 0.5 * (q0 + qe) * (te - t0);
        }
        v
    }

    /// When the hydrograph has delivered `volume` m^3 (the first such
    /// time, by bisection to 1e-6 s; the hydrograph's end when it never
    /// does): the emission time of a source's particle k is that of
    /// volume (k + 1) times the particle volume, to within the substep
    /// that emitted it.
    pub fn time_of_volume(&self, volume: f64) -> f64 {
        let end = self.hydrograph.last().map_or(0.0, |p| p[0]);
        let (mut lo, mut hi) = (self.hydrograph.first().map_or(0.0, |p| p[0]).min(0.0), end);
        if self.volume_until(hi) < volume {
            return end;
        }
        while hi - lo > 1e-6 {
            let mid = 0.5 * (lo + hi);
            if self.volume_until(mid) >= volume {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        hi
    }

    /// Everything the hydrograph delivers, m^3.
    pub fn total_volume(&self) -> f64 {
        self.hydrograph
            .last()
            .map_or(0.0, |&[t, _]| self.volume_until(t))
    }

    fn validate(&self, field: &str, domain: &Domain, bad: &Invalid) -> Result<(), SceneError> {
        self.region().validate(field, domain, bad)?;
        if !finite(&self.velocity) {
            return Err(bad.at(&format!("{field}.velocity"), "must be finite".into()));
        }
        let hf = format!("{field}.hydrograph");
        if self.hydrograph.len() < 2 {
            return Err(bad.at(
                &hf,
                format!(
                    "needs at least two [t_s, Q_m3_s] points, got {}",
                    self.hydrograph.len()
                ),
            ));
        }
        for (i, &[t, q]) in self.hydrograph.iter().enumerate() {
            let at = format!("{hf}[{i}]");
            if !(t.is_finite() && q.is_finite()) {
                return Err(bad.at(&at, format!("[{t}, {q}] must be finite numbers")));
            }
            if t < 0.0 {
                return Err(bad.at(&at, format!("time {t} s is negative")));
            }
            if q < 0.0 {
                return Err(bad.at(
                    &at,
                    format!("discharge {q} m^3/s is negative (a source only adds water)"),
                ));
            }
            if i > 0 && t <= self.hydrograph[i - 1][0] {
                return Err(bad.at(
                    &at,
                    format!(
                        "time {t} s is not after the previous point's {} s (times must increase)",
                        self.hydrograph[i - 1][0]
                    ),
                ));
            }
        }
        Ok(())
    }
}

impl super::Scene {
    /// Liquid volume each particle carries, m^3: h^3 / particles_per_cell.
    pub fn particle_volume(&self) -> f64 {
        self.domain.cell_size.powi(3) / self.physics.particles_per_cell as f64
    }

    /// Particles source `i` has emitted by time `t`: the whole particles in
    /// the volume its hydrograph delivered (the fraction is carried on).
    pub fn emitted_by(&self, i: usize, t: f64) -> u64 {
        (self.sources[i].volume_until(t) / self.particle_volume()).floor() as u64
    }

    /// Most particles the sources can emit over their hydrographs (the
    /// buffers are allocated for them before the first frame).
    pub fn source_particle_bound(&self) -> u64 {
        (0..self.sources.len())
            .map(|i| {
                let t_end = self.sources[i].hydrograph.last().map_or(0.0, |p| p[0]);
                self.emitted_by(i, t_end) + 1
            })
            .sum()
    }
}

/// Checks the `boundaries` and `sources` sections and the Manning
/// coefficients (`physics.manning_n`, `obstacles[i].manning_n`).
pub(super) fn validate(scene: &super::Scene, bad: &Invalid) -> Result<(), SceneError> {
    for (i, s) in scene.sources.iter().enumerate() {
        s.validate(&format!("sources[{i}]"), &scene.domain, bad)?;
    }
    let n = scene.physics.manning_n;
    if !(n.is_finite() && (0.0..1.0).contains(&n)) {
        return Err(bad.at(
            "physics.manning_n",
            format!("must be in [0, 1) s/m^(1/3) (0: free slip), got {n}"),
        ));
    }
    for (i, o) in scene.obstacles.iter().enumerate() {
        if let Some(t) = o.remove_at {
            if !(t.is_finite() && t >= 0.0) {
                return Err(bad.at(
                    &format!("obstacles[{i}].remove_at"),
                    format!("must be a time in seconds, 0 or more, got {t}"),
                ));
            }
        }
        if let Some(n) = o.manning_n {
            let field = format!("obstacles[{i}].manning_n");
            if !(n.is_finite() && (0.0..1.0).contains(&n)) {
                return Err(bad.at(&field, format!("must be in [0, 1) s/m^(1/3), got {n}")));
            }
        }
    }
    Ok(())
}

/// The checks that need the solid cells: an open face solids block
/// entirely even once every removable obstacle is gone (`solid_last`), a
/// source whose box lies entirely inside solids at t = 0 (`solid`).
/// Returns the field and the message (the caller names the file).
pub fn check_against_solids(
    scene: &super::Scene,
    dims: [u32; 3],
    solid: &[u8],
    solid_last: &[u8],
) -> Result<(), (String, String)> {
    let idx = |c: [u32; 3]| (c[0] + dims[0] * (c[1] + dims[1] * c[2])) as usize;
    for (k, name) in FACE_NAMES.iter().enumerate() {
        if scene.boundaries.face(k) != Boundary::Open {
            continue;
        }
        let (axis, side) = (k / 2, k % 2);
        let layer = if side == 0 { 0 } else { dims[axis] - 1 };
        let (a1, a2) = ((axis + 1) % 3, (axis + 2) % 3);
        let mut free = false;
        'scan: for i in 0..dims[a1] {
            for j in 0..dims[a2] {
                let mut c = [0u32; 3];
                c[axis] = layer;
                c[a1] = i;
                c[a2] = j;
                if solid_last[idx(c)] == 0 {
                    free = true;
                    break 'scan;
                }
            }
        }
        if !free {
            return Err((
                format!("boundaries.{name}"),
                "this open face is blocked entirely by solids (obstacles or terrain): no water could leave through it".into(),
            ));
        }
    }
    let h = scene.domain.cell_size;
    for (i, s) in scene.sources.iter().enumerate() {
        // (A mesh source is checked on its samples: bake::check_seeding.)
        let Some(b) = &s.aabb else { continue };
        let lo = [0, 1, 2].map(|a| {
            (((b.min[a] - scene.domain.min[a]) / h).floor().max(0.0) as u32).min(dims[a] - 1)
        });
        let hi = [0, 1, 2].map(|a| {
            ((((b.max[a] - scene.domain.min[a]) / h).ceil() as u32).max(lo[a] + 1)).min(dims[a])
        });
        let mut free = false;
        for z in lo[2]..hi[2] {
            for y in lo[1]..hi[1] {
                for x in lo[0]..hi[0] {
                    free |= solid[idx([x, y, z])] == 0;
                }
            }
        }
        if !free {
            return Err((
                format!("sources[{i}].box"),
                "lies entirely inside solid cells (an obstacle or the terrain): no particle could be emitted".into(),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn source(points: &[[f64; 2]]) -> Source {
        Source {
            aabb: Some(Aabb {
                min: [0.0; 3],
                max: [1.0; 3],
            }),
            stl: None,
            scale: 1.0,
            rotate_deg: [0.0; 3],
            translate: [0.0; 3],
            hydrograph: points.to_vec(),
            velocity: [0.0; 3],
        }
    }

    #[test]
    fn hydrograph_is_piecewise_linear_and_integrates_exactly() {
        let s = source(&[[1.0, 0.0], [3.0, 2.0], [5.0, 2.0]]);
        assert_eq!(s.discharge(0.5), 0.0);
        assert!((s.discharge(2.0) - 1.0).abs() < 1e-12);
        assert!((s.discharge(4.0) - 2.0).abs() < 1e-12);
        assert_eq!(s.discharge(6.0), 0.0);
        // Triangle of 2 m^3 then a 4 m^3 rectangle.
        assert!((s.volume_until(3.0) - 2.0).abs() < 1e-12);
        assert!((s.volume_until(2.0) - 0.5).abs() < 1e-12);
        assert!((s.total_volume() - 6.0).abs() < 1e-12);
        assert!((s.volume_until(100.0) - 6.0).abs() < 1e-12);
        assert_eq!(s.volume_until(0.5), 0.0);
    }

    #[test]
    fn open_mask_has_one_bit_per_open_face() {
        let b = Boundaries {
            x_max: Boundary::Open,
            z_min: Boundary::Open,
            ..Default::default()
        };
        assert_eq!(b.open_mask(), (1 << 1) | (1 << 4));
        assert!(b.is_open(0, 1) && !b.is_open(0, 0));
    }
}
