// Cell types: solid from the obstacles (static), fluid where at least one
// particle lies (not the seed's "non-zero velocity", which misses liquid at
// rest) and inside the liquid level set by a margin (rho >= 0.556 rho0,
// FLUID_MIN_DENSITY in common.wgsl), spray where other particles lie, air
// elsewhere. Fluid cells also record the z-slab the solvers run over. While the seeding is relaxed, cells the blocks'
// density reaches (rest_target > 0) are fluid too, so the density just
// outside a block's surface is matched as well (density_rhs.wgsl).
// First the density splat of cut cells is scaled to what a full cell
// reads (collision/cut.rs `density_scale`): every later pass sees it.

@group(0) @binding(1) var<storage, read> solid: array<u32>;
@group(0) @binding(2) var<storage, read> count: array<u32>;
@group(0) @binding(3) var<storage, read_write> cell_type: array<u32>;
@group(0) @binding(4) var<storage, read> rest_target: array<f32>;
@group(0) @binding(5) var<storage, read_write> density: array<i32>;
@group(0) @binding(6) var<storage, read> density_scale: array<f32>;
@group(0) @binding(7) var<storage, read> face_open: array<f32>;
@group(0) @binding(8) var<storage, read_write> reduce: array<atomic<u32>>;

// Whether a neighbour across an open face holds a particle.
fn wet_neighbour(c: vec3<i32>) -> bool {
    for (var k = 0u; k < 6u; k = k + 1u) {
        let jn = neighbour_cell(c, k);
        if (jn < 0 || face_open[neighbour_face(c, k)] == 0.0) { continue; }
        if (count[u32(jn)] > 0u) { return true; }
    }
    return false;
}

// Whether liquid covers c: the cell above holds particles (c is not a dry
// bank cell), or c lies under a ceiling (its top face closed: the underside
// of an obstacle, a lid) with particles in the open cell below. Under a
// ceiling nothing can lie above, and such a cell as air is a q = 0 sink
// pressed against the solid: the liquid drains into it and packs there
// (measured under a lid, tests/motion.rs).
fn covered(c: vec3<i32>) -> bool {
    let up = neighbour_cell(c, 5u);
    if (up >= 0 && count[u32(up)] > 0u) { return true; }
    let down = neighbour_cell(c, 4u);
    return face_open[neighbour_face(c, 5u)] == 0.0 && down >= 0
        && face_open[neighbour_face(c, 4u)] != 0.0 && count[u32(down)] > 0u;
}

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let c = thread_id(wg, nwg, lid);
    if (c >= cell_count()) { return; }
    let scale = density_scale[c];
    if (scale != 1.0) {
        density[c] = i32(round(f32(density[c]) * scale));
    }
    var t = AIR;
    if (solid[c] != 0u) {
        t = SOLID;
    } else if (P.relax_to_target != 0.0) {
        if (count[c] > 0u || rest_target[c] > 1.0e-3) { t = FLUID; }
    } else if (scale > 1.0 && (count[c] > 0u || (wet_neighbour(cell_decode(c)) && covered(cell_decode(c))))) {
        // A cut cell (collision/cut.rs) with liquid in it, or next to it
        // and under it, is liquid whatever its density reads: its open part
        // may be too thin for a particle, and as air (or spray) it would be
        // a q = 0 sink under water into which the liquid drains. A dry bank
        // cell (nothing above it, and no ceiling) stays air: as liquid it would hold no
        // pressure and pull the shore water down. (Measured on water at
        // rest over a 30 degree slope, docs/method.md: of the rules tried,
        // this one leaves the least spurious motion.)
        t = FLUID;
    } else if (count[c] > 0u) {
        t = select(SPRAY, FLUID, density_ratio(density[c]) >= FLUID_MIN_DENSITY);
    }
    cell_type[c] = t;
    if (t == FLUID) {
        // The z-slab the solvers run over (common.wgsl active_cell).
        let k = c / (P.dims.x * P.dims.y);
        atomicMax(&reduce[SLOT_FLUID_TOP], k + 1u);
        atomicMax(&reduce[SLOT_FLUID_BOTTOM], P.dims.z - k);
    }
}
