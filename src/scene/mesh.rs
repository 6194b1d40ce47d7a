//! The `mesh` section of a scene: how finely and how smoothly the liquid
//! surface is rebuilt from the particles. Plain settings, kept with the
//! scene; `crate::mesh` uses them. The same settings drive the bake's
//! meshing and `flip mesh`, so a re-mesh with the cache's own settings gives
//! the bake's meshes.

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct MeshSettings {
    /// Level-set samples per simulation cell along each axis. 2 resolves a
    /// surface a particle spacing thick at 8 particles per cell.
    pub resolution: f64,
    /// Taubin smoothing passes (each a shrink and an inflate step); 0 keeps
    /// the raw marching-cubes surface.
    pub smoothing: u32,
    /// Kernel support radius, in particle radii. Larger merges droplets and
    /// smooths more; smaller shows single particles as beads.
    pub radius: f64,
    /// Density, as a fraction of the rest density, at which the surface is
    /// drawn. 0.5 puts a flat surface exactly half a spacing beyond the
    /// outermost particles, where the liquid's volume ends.
    pub iso: f64,
}

impl Default for MeshSettings {
    fn default() -> Self {
        MeshSettings {
            resolution: 2.0,
            smoothing: 2,
            radius: 4.0,
            iso: 0.5,
        }
    }
}

impl MeshSettings {
    /// Checks the ranges; on failure names the field (relative to `mesh`).
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        if !(self.resolution.is_finite() && (0.25..=16.0).contains(&self.resolution)) {
            return Err((
                "resolution",
                format!("must be in [0.25, 16], got {}", self.resolution),
            ));
        }
        if self.smoothing > 100 {
            return Err((
                "smoothing",
                format!("must be at most 100, got {}", self.smoothing),
            ));
        }
        if !(self.radius.is_finite() && (1.0..=16.0).contains(&self.radius)) {
            return Err((
                "radius",
                format!("must be in [1, 16] particle radii, got {}", self.radius),
            ));
        }
        if !(self.iso.is_finite() && self.iso > 0.0 && self.iso < 1.0) {
            return Err(("iso", format!("must be in (0, 1), got {}", self.iso)));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_fill_in_and_unknown_fields_are_refused() {
        let s: MeshSettings = serde_json::from_str(r#"{"smoothing": 0}"#).unwrap();
        assert_eq!(
            s,
            MeshSettings {
                smoothing: 0,
                ..MeshSettings::default()
            }
        );
        assert!(serde_json::from_str::<MeshSettings>(r#"{"resolutoin": 2}"#).is_err());
        assert!(MeshSettings::default().check().is_ok());
        let bad = MeshSettings {
            resolution: 0.0,
            ..MeshSettings::default()
        };
        assert_eq!(bad.check().unwrap_err().0, "resolution");
        let bad = MeshSettings {
            iso: 1.0,
            ..MeshSettings::default()
        };
        assert_eq!(bad.check().unwrap_err().0, "iso");
    }
}
