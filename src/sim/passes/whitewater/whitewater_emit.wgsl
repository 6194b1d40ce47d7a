// Places the diffuse particles whitewater_potential asked for: each cell's
// count (scaled by free / requested in every cell alike when the substep
// asks for more than the free slots), in a block of slots taken from the
// allocator ww_state[0]. Each particle lies at a random point of its cell,
// moves with the liquid's velocity there, draws its lifetime in
// W.lifetime and is foam until its first advance classifies it. Its tag
// is its emission key (substep, cell * WW_EMIT_MAX + draw), no id yet
// (the frame's end gives ids in key order, sim/whitewater.rs). The set
// emitted does not depend on which cell takes its block first; only the
// slots do, and the frame's end sorts them.

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let i = thread_id(wg, nwg, lid);
    if (i >= cell_count()) { return; }
    let asked = ww_count[i];
    if (asked == 0u) { return; }
    let requested = atomicLoad(&ww_state[1]);
    let free = W.capacity - min(W.count, W.capacity);
    var n = asked;
    if (requested > free) {
        n = u32(floor(f32(asked) * (f32(free) / f32(requested))));
    }
    if (n == 0u) { return; }
    let first = atomicAdd(&ww_state[0], n);
    let c = cell_decode(i);
    for (var k = 0u; k < n; k = k + 1u) {
        let slot = first + k;
        if (slot >= W.capacity) { break; }
        let r = vec3<f32>(ww_random(i, W.serial, 4u * k + 1u),
                          ww_random(i, W.serial, 4u * k + 2u),
                          ww_random(i, W.serial, 4u * k + 3u));
        let x = P.origin.xyz + (vec3<f32>(c) + r) * P.h;
        let life = mix(W.lifetime.x, W.lifetime.y, ww_random(i, W.serial, 4u * k + 4u));
        diffuse[slot] = Diffuse(vec4<f32>(x, 0.0), vec4<f32>(ww_liquid_velocity(x), life),
                                vec4<u32>(W.serial, i * WW_EMIT_MAX + k, WW_NO_ID, WW_FOAM));
    }
}
