//! The constants both engines keep, defined once: cell-type codes, the
//! `reduce` buffer's slots, the free-surface and P2G thresholds, the
//! seeding relaxation's step. The native passes use them as Rust items;
//! `sim::shaders::source` puts [`wgsl_prelude`] in front of every kernel, so
//! a WGSL kernel reads the same values under the same names and no shader
//! declares its own copy (tests/shaders.rs fails on one that does).

/// Cell types (`cell_type` buffer; `cells_classify.wgsl`, `native::cells`).
pub mod cell {
    pub const AIR: u32 = 0;
    pub const FLUID: u32 = 1;
    pub const SOLID: u32 = 2;
    /// Holds particles but is not fluid (rho < FLUID_MIN_DENSITY rho0:
    /// spray, a particle that strayed above a resting surface, the top of
    /// the liquid where the surface lies just below the cell's centre). For
    /// the pressure it is air (q = 0, the ghost-fluid surface passes between
    /// it and the liquid); away from the liquid its faces keep their
    /// velocities, so droplets fly on; next to fluid they follow the liquid
    /// (pressure_apply).
    pub const SPRAY: u32 = 3;
    /// What `type_at` reports beyond an open face of the domain: q = 0 at
    /// the centre of the cell beyond (docs/flood.md). Never stored.
    pub const OPEN: u32 = 4;
}

/// Slots of the GPU's `reduce` buffer (u32 words): what a substep reads back.
pub mod slot {
    pub const MAX_SPEED: u64 = 0;
    pub const MAX_RESIDUAL: u64 = 1;
    pub const MAX_RHS: u64 = 2;
    /// Non-zero when a P2G fixed-point sum left the i32 range (1) or a
    /// particle was faster than the fixed point takes (2).
    pub const OVERFLOW: u64 = 3;
    /// 1 + the highest z layer holding a fluid cell, and nz - the lowest
    /// (cells_classify; 0 when no cell is fluid).
    pub const FLUID_TOP: u64 = 4;
    pub const FLUID_BOTTOM: u64 = 5;
    pub const COUNT: u64 = 6;
}

/// The diffuse particles of the whitewater (`sim::passes::whitewater`):
/// their kinds (the `tag.w` lane), the sentinel of an id not yet given,
/// the emission's bound and the classification's thresholds.
pub mod diffuse {
    /// In the air: ballistic, with air drag.
    pub const SPRAY: u32 = 0;
    /// On the surface band: carried by the liquid.
    pub const FOAM: u32 = 1;
    /// Under the surface: buoyant, dragged towards the liquid's velocity.
    pub const BUBBLE: u32 = 2;
    /// Removed (lifetime over, left through an open face, into a sink or a
    /// solid); its slot is freed at the frame's end.
    pub const DEAD: u32 = 3;
    /// `tag.z` of a particle emitted since the last frame: the host gives
    /// ids at the frame's end, in emission order.
    pub const NO_ID: u32 = u32::MAX;
    /// Most diffuse particles one cell emits in one substep (the tag's
    /// `cell * EMIT_MAX + k` key stays unique below 2^32 / 8 cells).
    pub const EMIT_MAX: u32 = 8;
    /// Liquid fraction (trilinear rho / rho0) below which a diffuse
    /// particle is spray, and above which a bubble; foam in between: a
    /// band about one cell thick around the half-density surface.
    pub const SPRAY_BELOW: f32 = 0.25;
    pub const BUBBLE_ABOVE: f32 = 0.75;
    /// A wave crest counts where the liquid moves outward: the cosine
    /// between its velocity and the surface normal is at least this
    /// (Ihmsen et al. 2012).
    pub const CREST_ALIGN: f32 = 0.6;
}

/// Threads per workgroup of every kernel.
pub const WG: u32 = 64;

/// Smallest share of a cell left between a fluid cell centre and the free
/// surface: keeps the ghost-fluid coefficient 1/theta bounded (Gibou 2002).
pub const THETA_MIN: f32 = 0.1;
/// Farthest past the air cell's centre the surface is placed.
pub const THETA_MAX: f32 = 1.5;
/// Least density ratio of a fluid cell. Half density is the level set's
/// zero, but a cell just above it would take theta below THETA_MIN towards
/// the air over it, and the floor would put a pressure of THETA_MIN h rho g
/// into a cell that sits on the surface: between two such cells of one row
/// that pressure drove the surface sideways (a tank filled to a row of cell
/// centres sloshed). A cell under this bound is spray (on the liquid's skin
/// it moves with the liquid), q = 0 at its centre, and the surface found
/// from the cell below reaches past it (THETA_MAX): 1/2 + THETA_MIN (1/2) /
/// (1 - THETA_MIN), the density at which theta towards an empty cell is
/// exactly THETA_MIN.
pub const FLUID_MIN_DENSITY: f32 = 0.5556;

/// Largest |velocity component| the P2G fixed-point sums take, m/s; faster
/// is an error (the overflow flag), not a clamp.
pub const VMAX: f32 = 1000.0;
/// Fixed-point scale of the flood columns' velocity sums.
pub const VSCALE: f32 = 1024.0;

/// The seeding relaxation's step in cells per unit density error and
/// lattice gradient (particles_relax). The descent is stable below about
/// 0.6 whatever the particles per cell (the curvature of the error and the
/// step both scale with them); 0.4 leaves a margin.
pub const RELAX_STEP: f32 = 0.4;
/// Largest move per relaxation step, in cells: a bad cell cannot fling a
/// particle.
pub const RELAX_MAX_MOVE: f32 = 0.1;

/// The WGSL `const` block every kernel starts with: each constant above
/// under its Rust name (slots as `SLOT_<NAME>`). Floats are written in
/// Rust's shortest round-trip form, so WGSL parses the very same f32.
pub fn wgsl_prelude() -> String {
    let u = |name: &str, v: u64| format!("const {name}: u32 = {v}u;\n");
    let f = |name: &str, v: f32| format!("const {name}: f32 = {v:?};\n");
    let mut s = String::from("// Emitted by src/sim/contract.rs (the one definition).\n");
    for (name, v) in [
        ("AIR", cell::AIR),
        ("FLUID", cell::FLUID),
        ("SOLID", cell::SOLID),
        ("SPRAY", cell::SPRAY),
        ("OPEN", cell::OPEN),
        ("WG", WG),
        ("WW_SPRAY", diffuse::SPRAY),
        ("WW_FOAM", diffuse::FOAM),
        ("WW_BUBBLE", diffuse::BUBBLE),
        ("WW_DEAD", diffuse::DEAD),
        ("WW_NO_ID", diffuse::NO_ID),
        ("WW_EMIT_MAX", diffuse::EMIT_MAX),
    ] {
        s += &u(name, v as u64);
    }
    for (name, v) in [
        ("SLOT_MAX_SPEED", slot::MAX_SPEED),
        ("SLOT_MAX_RESIDUAL", slot::MAX_RESIDUAL),
        ("SLOT_MAX_RHS", slot::MAX_RHS),
        ("SLOT_OVERFLOW", slot::OVERFLOW),
        ("SLOT_FLUID_TOP", slot::FLUID_TOP),
        ("SLOT_FLUID_BOTTOM", slot::FLUID_BOTTOM),
    ] {
        s += &u(name, v);
    }
    for (name, v) in [
        ("THETA_MIN", THETA_MIN),
        ("THETA_MAX", THETA_MAX),
        ("FLUID_MIN_DENSITY", FLUID_MIN_DENSITY),
        ("VMAX", VMAX),
        ("VSCALE", VSCALE),
        ("RELAX_STEP", RELAX_STEP),
        ("RELAX_MAX_MOVE", RELAX_MAX_MOVE),
        ("WW_SPRAY_BELOW", diffuse::SPRAY_BELOW),
        ("WW_BUBBLE_ABOVE", diffuse::BUBBLE_ABOVE),
        ("WW_CREST_ALIGN", diffuse::CREST_ALIGN),
    ] {
        s += &f(name, v);
    }
    s
}

/// Names the prelude declares (tests/shaders.rs: no shader may declare one
/// of them again).
pub fn wgsl_names() -> Vec<String> {
    wgsl_prelude()
        .lines()
        .filter_map(|l| l.strip_prefix("const "))
        .filter_map(|l| l.split(':').next())
        .map(str::to_string)
        .collect()
}

#[cfg(test)]
mod tests {
    #[test]
    fn floats_round_trip_through_their_wgsl_text() {
        for line in super::wgsl_prelude()
            .lines()
            .filter(|l| l.contains(": f32 = "))
        {
            let text = line.split("= ").nth(1).unwrap().trim_end_matches(';');
            let v: f32 = text.parse().unwrap();
            assert_eq!(format!("{v:?}"), text, "{line}");
        }
    }
}
