// Particle to grid: trilinear weights of each particle onto the three face
// grids (velocity) and onto cell centres (density), accumulated in fixed
// point with integer atomics so the sums do not depend on thread order.

@group(0) @binding(1) var<storage, read> pos: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> vel: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> mom: array<atomic<i32>>;     // per face: sum w * v
@group(0) @binding(4) var<storage, read_write> wsum: array<atomic<i32>>;    // per face: sum w
@group(0) @binding(5) var<storage, read_write> density: array<atomic<i32>>; // per cell: sum w
@group(0) @binding(6) var<storage, read_write> count: array<atomic<u32>>;   // per cell: particles

const VMAX: f32 = 1000.0;

fn fixed(x: f32) -> i32 {
    return i32(round(clamp(x, -VMAX, VMAX) * P.fixed_scale));
}

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let p = thread_id(wg, nwg, lid);
    if (p >= P.dims.w) { return; }
    let x = pos[p].xyz;
    let v = vel[p].xyz;
    for (var axis = 0u; axis < 3u; axis = axis + 1u) {
        let g = face_lattice(axis, x);
        let base = vec3<i32>(floor(g));
        let fr = g - floor(g);
        for (var k = 0u; k < 8u; k = k + 1u) {
            let c = base + corner(k);
            if (!face_inside(axis, c)) { continue; }
            let w = corner_weight(k, fr);
            let f = face_index(axis, c);
            atomicAdd(&wsum[f], fixed(w));
            atomicAdd(&mom[f], fixed(w * v[axis]));
        }
    }
    let g = cell_lattice(x);
    let base = vec3<i32>(floor(g));
    let fr = g - floor(g);
    for (var k = 0u; k < 8u; k = k + 1u) {
        // Clamped, not dropped: weight that would fall behind a wall is kept
        // in the wall cell (a mirror image), so liquid packed against walls
        // and the floor shows its true density.
        let c = clamp(base + corner(k), vec3<i32>(0), vec3<i32>(P.dims.xyz) - vec3<i32>(1));
        atomicAdd(&density[cell_index(c)], fixed(corner_weight(k, fr)));
    }
    atomicAdd(&count[cell_index(cell_of(x))], 1u);
}
