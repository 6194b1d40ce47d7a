// The whitewater's bindings, structs and helpers, shared by its three
// kernels (whitewater_potential, whitewater_emit, whitewater_advance),
// appended to each (they call its functions). The layouts mirror
// sim/passes/whitewater/mod.rs (tests/shaders.rs checks `Whitewater`).

struct Whitewater {
    expected: f32,          // diffuse particles per surface cell this substep at full potential
    serial: u32,            // the substep's number (emission key, random seed)
    count: u32,             // slots in use at the substep's start
    capacity: u32,          // slots in the buffer (max_particles)
    trapped_air: vec2<f32>, // [min, max] of each potential
    wave_crest: vec2<f32>,
    energy: vec2<f32>,
    lifetime: vec2<f32>,    // [min, max] seconds
    drag: f32,              // spray's air drag, 1/s
    bubble_drag: f32,       // bubbles' drag towards the liquid, 1/s
    buoyancy: f32,          // bubbles' buoyancy, a multiple of -g
    pad: f32,
};

struct Diffuse {
    pos: vec4<f32>,         // xyz, w: 0
    vel: vec4<f32>,         // xyz, w: lifetime left
    tag: vec4<u32>,         // emission substep, cell * WW_EMIT_MAX + draw, id, kind
};

@group(0) @binding(1) var<storage, read> W: Whitewater;
@group(0) @binding(2) var<storage, read_write> diffuse: array<Diffuse>;
// [0]: slots in use (the emission's allocator), [1]: the substep's
// requested emission (the sum of ww_count).
@group(0) @binding(3) var<storage, read_write> ww_state: array<atomic<u32>>;
// Diffuse particles each cell asks to emit this substep.
@group(0) @binding(4) var<storage, read_write> ww_count: array<u32>;
@group(0) @binding(5) var<storage, read> faces: array<f32>;
@group(0) @binding(6) var<storage, read> density: array<i32>;
@group(0) @binding(7) var<storage, read> cell_type: array<u32>;
@group(0) @binding(8) var<storage, read> solid: array<u32>;
@group(0) @binding(9) var<storage, read> sdf: array<f32>;
@group(0) @binding(10) var<storage, read> sink: array<u32>;
@group(0) @binding(11) var<storage, read> solid_vel: array<f32>;

fn ww_hash(x: u32) -> u32 {
    let s = x * 747796405u + 2891336453u;
    let w = ((s >> ((s >> 28u) + 4u)) ^ s) * 277803737u;
    return (w >> 22u) ^ w;
}

// Uniform in [0, 1), 24 bits, from three integers (cell, substep, draw).
fn ww_random(a: u32, b: u32, c: u32) -> f32 {
    return f32(ww_hash(a ^ ww_hash(b ^ ww_hash(c))) >> 8u) * (1.0 / 16777216.0);
}

// The share of [lo, hi] that v covers: 0 at or below lo, 1 at or above hi.
fn ww_potential(v: f32, range: vec2<f32>) -> f32 {
    return (min(v, range.y) - min(v, range.x)) / (range.y - range.x);
}

// The six face neighbours' offsets: -x, +x, -y, +y, -z, +z.
fn ww_offset(k: u32) -> vec3<i32> {
    return unit(k / 2u) * select(-1, 1, (k & 1u) == 1u);
}

// Liquid fraction at x: the trilinear rho / rho0 of the cell centres
// around it, solids and the outside of the grid left out (weights
// renormalised), so a wall does not read as air.
fn ww_fraction(x: vec3<f32>) -> f32 {
    let g = cell_lattice(x);
    let b = floor(g);
    let fr = g - b;
    let base = vec3<i32>(b);
    var s = 0.0;
    var wsum = 0.0;
    for (var k = 0u; k < 8u; k = k + 1u) {
        let c = base + corner(k);
        if (!cell_inside(c)) { continue; }
        let j = cell_index(c);
        if (solid[j] != 0u) { continue; }
        let w = corner_weight(k, fr);
        s = s + w * density_ratio(density[j]);
        wsum = wsum + w;
    }
    return select(0.0, s / wsum, wsum > 1.0e-6);
}

// The liquid's velocity at x: trilinear on each face grid (the substep's
// end field, extrapolated into the air around the liquid).
fn ww_liquid_velocity(x: vec3<f32>) -> vec3<f32> {
    var u = vec3<f32>(0.0);
    for (var a = 0u; a < 3u; a = a + 1u) {
        let st = face_stencil(a, x);
        var s = 0.0;
        for (var k = 0u; k < 8u; k = k + 1u) {
            s = s + corner_weight(k, st.fr) * faces[face_index(a, st.base + corner(k))];
        }
        u[a] = s;
    }
    return u;
}

// A cell's velocity: the mean of its two faces on each axis.
fn ww_cell_velocity(c: vec3<i32>) -> vec3<f32> {
    var u = vec3<f32>(0.0);
    for (var a = 0u; a < 3u; a = a + 1u) {
        u[a] = 0.5 * (faces[face_index(a, c)] + faces[face_index(a, c + unit(a))]);
    }
    return u;
}

// rho / rho0 of cell c; `fallback` outside the grid and in solids.
fn ww_ratio(c: vec3<i32>, fallback: f32) -> f32 {
    if (!cell_inside(c)) { return fallback; }
    let j = cell_index(c);
    if (solid[j] != 0u) { return fallback; }
    return density_ratio(density[j]);
}

// The liquid's outward unit normal at cell c (minus the density's central
// gradient); zero where the density changes by less than a quarter of the
// rest density across the two neighbours (inside the bulk, in the air).
fn ww_normal(c: vec3<i32>) -> vec3<f32> {
    let r = ww_ratio(c, 0.0);
    var g = vec3<f32>(0.0);
    for (var a = 0u; a < 3u; a = a + 1u) {
        g[a] = ww_ratio(c + unit(a), r) - ww_ratio(c - unit(a), r);
    }
    let l = length(g);
    if (l < 0.25) { return vec3<f32>(0.0); }
    return -g / l;
}
