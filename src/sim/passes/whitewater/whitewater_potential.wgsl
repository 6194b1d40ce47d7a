// How many diffuse particles each cell emits this substep (Ihmsen et al.
// 2012, "Unified spray, foam and air bubbles for particle-based fluids",
// on the grid). Only surface cells emit: fluid cells with an air or spray
// face neighbour. Three potentials, each clamped into [0, 1] by its
// [min, max] (ww_potential):
//   kinetic energy  |u|^2 / 2 of the cell's velocity, J/kg;
//   trapped air     the mean over the six neighbours j of
//                   |u_ij| (1 - u_ij . x_ij / |u_ij|), with u_ij = u_i - u_j
//                   and x_ij the unit vector from j to i: neighbours that
//                   close in on or shear past the cell count, ones that
//                   move apart do not (m/s);
//   wave crest      the mean over the neighbours behind the surface
//                   (offset . n < 0) of 1 - n_i . n_j, where the liquid
//                   moves outward (u . n >= WW_CREST_ALIGN |u|): 0 on a
//                   flat surface, larger on a sharper crest.
// The cell asks for expected * energy * (trapped air + wave crest)
// particles, rounded up or down at random (the chance of rounding up is
// the fraction), at most WW_EMIT_MAX. A resting tank's liquid is slower
// than the energy's min everywhere, so it emits nothing.

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let i = thread_id(wg, nwg, lid);
    if (i >= cell_count()) { return; }
    let n = emission(i);
    ww_count[i] = n;
    if (n > 0u) { atomicAdd(&ww_state[1], n); }
}

fn emission(i: u32) -> u32 {
    if (cell_type[i] != FLUID) { return 0u; }
    let c = cell_decode(i);
    var surface = false;
    for (var k = 0u; k < 6u; k = k + 1u) {
        let q = c + ww_offset(k);
        if (cell_inside(q) && is_air(cell_type[cell_index(q)])) { surface = true; }
    }
    if (!surface) { return 0u; }
    let u = ww_cell_velocity(c);
    let energy = ww_potential(0.5 * dot(u, u), W.energy);
    if (energy <= 0.0) { return 0u; }

    var air = 0.0;
    for (var k = 0u; k < 6u; k = k + 1u) {
        let q = c + ww_offset(k);
        if (!cell_inside(q) || cell_type[cell_index(q)] != FLUID) { continue; }
        let d = u - ww_cell_velocity(q);
        let l = length(d);
        if (l > 1.0e-6) {
            air = air + l * (1.0 - dot(d, -vec3<f32>(ww_offset(k))) / l);
        }
    }
    air = air / 6.0;

    var crest = 0.0;
    let nrm = ww_normal(c);
    let speed = length(u);
    if (speed > 1.0e-6 && dot(u, nrm) >= WW_CREST_ALIGN * speed) {
        for (var k = 0u; k < 6u; k = k + 1u) {
            let off = ww_offset(k);
            if (dot(vec3<f32>(off), nrm) >= 0.0) { continue; }
            let q = c + off;
            if (!cell_inside(q) || solid[cell_index(q)] != 0u) { continue; }
            let nq = ww_normal(q);
            if (dot(nq, nq) == 0.0) { continue; }
            crest = crest + (1.0 - dot(nrm, nq));
        }
        crest = crest / 6.0;
    }

    let wanted = W.expected * energy
        * (ww_potential(air, W.trapped_air) + ww_potential(crest, W.wave_crest));
    let drawn = floor(min(wanted, f32(WW_EMIT_MAX)) + ww_random(i, W.serial, 0u));
    return min(u32(drawn), WW_EMIT_MAX);
}
