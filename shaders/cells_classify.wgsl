// Cell types: solid from the obstacles (static), fluid where at least one
// particle lies (not the seed's "non-zero velocity", which misses liquid at
// rest), air elsewhere.

@group(0) @binding(1) var<storage, read> solid: array<u32>;
@group(0) @binding(2) var<storage, read> count: array<u32>;
@group(0) @binding(3) var<storage, read_write> cell_type: array<u32>;

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let c = thread_id(wg, nwg, lid);
    if (c >= cell_count()) { return; }
    var t = AIR;
    if (solid[c] != 0u) {
        t = SOLID;
    } else if (count[c] > 0u) {
        t = FLUID;
    }
    cell_type[c] = t;
}
