//! `physics`: gravity, particles per cell, the FLIP ratio, the free
//! surface's model, Manning's n, density correction.

use super::*;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Physics {
    pub gravity: Vec3,
    /// FLIP/PIC blend: 1 is pure FLIP (lively, noisy), 0 pure PIC (viscous).
    pub flip_ratio: f64,
    /// Particles seeded per cell: 1, 8, 27 or 64 (a cube, for a regular seeding).
    pub particles_per_cell: u32,
    /// Largest distance, in cells, a particle may travel in one substep
    /// (the substep is re-chosen from the current maximum speed every substep).
    pub cfl: f64,
    /// Share of the density error the position-based density projection
    /// removes per substep (0 disables it, 1 removes all of it). It moves
    /// particles, never velocities, so it cannot add energy (docs/method.md).
    pub density_correction: f64,
    /// Liquid density, kg/m^3: the mass behind the manifest's energies.
    pub density: f64,
    /// Where the pressure is zero at the free surface (docs/method.md).
    pub free_surface: FreeSurface,
    /// Seeding jitter, as a share of a particle's sub-cell (0: a regular
    /// lattice, which aliases with the grid in FLIP; at most 0.9).
    pub jitter: f64,
    /// Upper bound on substeps per frame (more stops the bake, naming the
    /// speed and the cap). Absent: derived from the scene's fastest
    /// plausible speed (`sim::timestep::substep_cap`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_substeps: Option<u32>,
    /// Manning's roughness of the bed, s/m^(1/3) (0: free slip; docs/flood.md).
    pub manning_n: f64,
}

impl Default for Physics {
    fn default() -> Self {
        Physics {
            gravity: [0.0, 0.0, -9.81],
            flip_ratio: 0.97,
            particles_per_cell: 8,
            cfl: 1.0,
            density_correction: 1.0,
            density: 1000.0,
            free_surface: FreeSurface::GhostFluid,
            jitter: 0.9,
            max_substeps: None,
            manning_n: 0.0,
        }
    }
}

/// The free-surface boundary condition of the pressure solves.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum FreeSurface {
    /// q = 0 on the liquid level set, between cell centres (Gibou et al. 2002).
    #[default]
    GhostFluid,
    /// The seed's rule: q = 0 at the centre of every air cell (up to h/2 off).
    CellCentre,
}

impl Physics {
    /// |gravity|, m/s^2.
    pub fn gravity_norm(&self) -> f64 {
        let g = self.gravity;
        (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt()
    }

    pub(super) fn validate(&self, bad: &Invalid) -> Result<(), SceneError> {
        let p = self;
        if !finite(&p.gravity) {
            return Err(bad.at("physics.gravity", "must be finite".into()));
        }
        if !(0.0..=1.0).contains(&p.flip_ratio) {
            return Err(bad.at(
                "physics.flip_ratio",
                format!("must be in [0, 1], got {}", p.flip_ratio),
            ));
        }
        if ![1, 8, 27, 64].contains(&p.particles_per_cell) {
            return Err(bad.at(
                "physics.particles_per_cell",
                format!("must be 1, 8, 27 or 64, got {}", p.particles_per_cell),
            ));
        }
        if !(p.cfl.is_finite() && p.cfl > 0.0 && p.cfl <= 10.0) {
            return Err(bad.at("physics.cfl", format!("must be in (0, 10], got {}", p.cfl)));
        }
        if !(p.density_correction.is_finite() && (0.0..=1.0).contains(&p.density_correction)) {
            return Err(bad.at(
                "physics.density_correction",
                format!(
                    "must be in [0, 1] (the share of the density error removed per substep), got {}",
                    p.density_correction
                ),
            ));
        }
        if !(p.jitter.is_finite() && (0.0..=0.9).contains(&p.jitter)) {
            return Err(bad.at(
                "physics.jitter",
                format!(
                    "must be in [0, 0.9] (a share of the sub-cell), got {}",
                    p.jitter
                ),
            ));
        }
        if !(p.density.is_finite() && p.density > 0.0) {
            return Err(bad.at(
                "physics.density",
                format!("must be a positive density in kg/m^3, got {}", p.density),
            ));
        }
        if let Some(n) = p.max_substeps {
            bad.count("physics.max_substeps", n)?;
        }
        Ok(())
    }
}
