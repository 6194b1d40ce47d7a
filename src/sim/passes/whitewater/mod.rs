//! The whitewater's passes (Ihmsen et al. 2012, on the grid): diffuse
//! particles (spray, foam, bubbles) advanced through the substep's liquid
//! (`whitewater_advance.wgsl`), then emitted from the liquid's surface
//! cells where its potentials say air is trapped, a crest breaks and the
//! liquid is fast (`whitewater_potential.wgsl` counts each cell's share,
//! `whitewater_emit.wgsl` places them, scaled down in every cell alike
//! when the substep would exceed `max_particles`). The three kernels share
//! one binding list and the helpers of `diffuse.wgsl`; `native.rs` is the
//! same rules in Rust. Diffuse particles never act on the liquid nor on
//! each other, so each one's path is its own: a slot's order does not
//! change what it does, and the host sorts them by their emission key at
//! every frame's end (`sim::whitewater`), which makes the frames the same
//! on any schedule.

pub mod gpu;
pub mod native;

use bytemuck::{Pod, Zeroable};

/// This group's kernel files (`sim::shaders` assembles every group's).
pub const WGSL: &[(&str, &str)] = &[
    (
        "whitewater_potential",
        include_str!("whitewater_potential.wgsl"),
    ),
    ("whitewater_emit", include_str!("whitewater_emit.wgsl")),
    (
        "whitewater_advance",
        include_str!("whitewater_advance.wgsl"),
    ),
];

/// The kernels' shared bindings, structs and helpers (appended to the
/// kernels that call one of its functions, as the lattice's helpers are).
pub const DIFFUSE: &str = include_str!("diffuse.wgsl");

/// One diffuse particle as both engines store it (`Diffuse` in
/// diffuse.wgsl).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Pod, Zeroable)]
pub struct Diffuse {
    /// xyz: position, grid-local metres; w: 0.
    pub pos: [f32; 4],
    /// xyz: velocity, m/s; w: lifetime left, s.
    pub vel: [f32; 4],
    /// x: the substep it was emitted in; y: its cell * EMIT_MAX + its
    /// draw (x, y: the emission key, unique); z: its id
    /// (`contract::diffuse::NO_ID` until the frame's end gives one); w: its
    /// kind (`contract::diffuse`).
    pub tag: [u32; 4],
}

impl Diffuse {
    pub fn kind(&self) -> u32 {
        self.tag[3]
    }

    /// The emission key the host sorts by.
    pub fn key(&self) -> (u32, u32) {
        (self.tag[0], self.tag[1])
    }
}

/// Bytes of one diffuse particle (the buffer's and the budget's).
pub const DIFFUSE_BYTES: u64 = std::mem::size_of::<Diffuse>() as u64;

/// The whitewater's parameters for one substep (`Whitewater` in
/// diffuse.wgsl; tests/shaders.rs checks the layout against this struct).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Pod, Zeroable)]
pub struct WhitewaterParams {
    /// Diffuse particles a surface cell emits this substep where every
    /// potential is at its maximum: emission_rate h^3 dt.
    pub expected: f32,
    /// The substep's number since the bake began (the emission key's
    /// first half, and the random draws' seed).
    pub serial: u32,
    /// Slots in use at the substep's start, and the buffer's capacity.
    pub count: u32,
    pub capacity: u32,
    /// [min, max] of the trapped-air (m/s), wave-crest and kinetic-energy
    /// (J/kg) potentials; the lifetime's range (s).
    pub trapped_air: [f32; 2],
    pub wave_crest: [f32; 2],
    pub energy: [f32; 2],
    pub lifetime: [f32; 2],
    /// Air drag of spray, bubbles' drag towards the liquid (1/s), bubbles'
    /// buoyancy (a multiple of -g).
    pub drag: f32,
    pub bubble_drag: f32,
    pub buoyancy: f32,
    pub pad: f32,
}

/// The random draw both engines make: a PCG hash (Jarzynski & Olano
/// 2020) of three integers, as a float in [0, 1) with 24 bits.
pub fn random(a: u32, b: u32, c: u32) -> f32 {
    (hash(a ^ hash(b ^ hash(c))) >> 8) as f32 * (1.0 / 16_777_216.0)
}

fn hash(x: u32) -> u32 {
    let s = x.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
    let w = ((s >> ((s >> 28) + 4)) ^ s).wrapping_mul(277_803_737);
    (w >> 22) ^ w
}

/// The share of [lo, hi] that `v` covers (Ihmsen et al. 2012's clamped
/// potential): 0 at or below lo, 1 at or above hi.
pub fn potential(v: f32, range: [f32; 2]) -> f32 {
    (v.min(range[1]) - v.min(range[0])) / (range[1] - range[0])
}
