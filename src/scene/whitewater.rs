//! `whitewater`: the diffuse particles (spray, foam, bubbles) generated from
//! the liquid's own flow (Ihmsen et al. 2012; `sim::whitewater`,
//! docs/method.md). Off by default; the settings are the potentials'
//! thresholds, the emission rate, the lifetime and the three behaviours'
//! coefficients (docs/scene-format.md says what each one does to a shot).

use super::*;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Whitewater {
    pub enabled: bool,
    /// Diffuse particles alive at once; emission is scaled down (the same
    /// share in every cell) when a substep would exceed it.
    pub max_particles: u32,
    /// Diffuse particles emitted per m^3 of surface cells per second where
    /// every potential is at its maximum (the product of the energy's and
    /// the sum of the trapped air's and wave crest's clamped potentials).
    pub emission_rate: f64,
    /// Trapped-air potential, m/s (the relative velocity of neighbouring
    /// cells moving towards or past each other): [min, max]; below min it
    /// emits nothing, above max it counts as max.
    pub trapped_air: [f64; 2],
    /// Wave-crest potential (the surface's convexity where the liquid moves
    /// outward, 0 on a flat surface, dimensionless): [min, max].
    pub wave_crest: [f64; 2],
    /// Kinetic-energy potential, J/kg (|u|^2 / 2): [min, max]. Liquid
    /// slower than sqrt(2 min) emits nothing, whatever its shape.
    pub kinetic_energy: [f64; 2],
    /// Lifetime of a diffuse particle, seconds: each draws one uniformly in
    /// [min, max] at emission and is removed when it has run out.
    pub lifetime: [f64; 2],
    /// Air drag on spray, 1/s (0: ballistic).
    pub drag: f64,
    /// Drag of bubbles towards the liquid's velocity, 1/s.
    pub bubble_drag: f64,
    /// Buoyancy of bubbles, as a multiple of -gravity.
    pub buoyancy: f64,
    /// Display radius of a diffuse particle, metres (`None`: half the
    /// liquid's particle radius; the manifest holds it resolved).
    pub radius: Option<f64>,
}

impl Default for Whitewater {
    fn default() -> Self {
        Whitewater {
            enabled: false,
            max_particles: 1_000_000,
            emission_rate: 1.0e8,
            trapped_air: [0.1, 0.8],
            wave_crest: [0.05, 0.5],
            kinetic_energy: [0.5, 5.0],
            lifetime: [1.0, 3.0],
            drag: 1.0,
            bubble_drag: 10.0,
            buoyancy: 0.25,
            radius: None,
        }
    }
}

/// The diffuse particles the engine may hold at most (the budget's and the
/// buffer's bound).
pub const MAX_PARTICLES: u32 = 50_000_000;

impl Whitewater {
    pub fn is_default(&self) -> bool {
        *self == Whitewater::default()
    }

    /// Display radius, metres, for a scene of particle radius `particle`.
    pub fn display_radius(&self, particle: f64) -> f64 {
        self.radius.unwrap_or(0.5 * particle)
    }

    pub(crate) fn validate(&self, bad: &Invalid) -> Result<(), SceneError> {
        let at = |f: &str, m: String| bad.at(&format!("whitewater.{f}"), m);
        if self.max_particles == 0 || self.max_particles > MAX_PARTICLES {
            return Err(at(
                "max_particles",
                format!(
                    "must be in [1, {MAX_PARTICLES}], got {}",
                    self.max_particles
                ),
            ));
        }
        let non_negative = |f: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(at(f, format!("must be finite and at least 0, got {v}")))
            }
        };
        non_negative("emission_rate", self.emission_rate)?;
        non_negative("drag", self.drag)?;
        non_negative("bubble_drag", self.bubble_drag)?;
        non_negative("buoyancy", self.buoyancy)?;
        for (f, [lo, hi]) in [
            ("trapped_air", self.trapped_air),
            ("wave_crest", self.wave_crest),
            ("kinetic_energy", self.kinetic_energy),
        ] {
            if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && hi > lo) {
                return Err(at(
                    f,
                    format!("must be [min, max] with 0 <= min < max, got [{lo}, {hi}]"),
                ));
            }
        }
        let [l0, l1] = self.lifetime;
        if !(l0.is_finite() && l1.is_finite() && l0 > 0.0 && l1 >= l0) {
            return Err(at(
                "lifetime",
                format!("must be [min, max] seconds with 0 < min <= max, got [{l0}, {l1}]"),
            ));
        }
        if let Some(r) = self.radius {
            if !(r.is_finite() && r > 0.0) {
                return Err(at("radius", format!("must be positive, got {r}")));
            }
        }
        Ok(())
    }
}
