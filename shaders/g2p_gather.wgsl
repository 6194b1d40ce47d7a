// Grid to particle: FLIP (particle velocity plus the grid's change) blended
// with PIC (the grid velocity) by flip_ratio.

@group(0) @binding(1) var<storage, read> pos: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> vel: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> faces: array<f32>;
@group(0) @binding(4) var<storage, read> faces_old: array<f32>;


fn sample_new(axis: u32, x: vec3<f32>) -> f32 {
    let d = vec3<f32>(face_dims(axis));
    let g = clamp(face_lattice(axis, x), vec3<f32>(0.0), d - vec3<f32>(1.0));
    let base = min(floor(g), d - vec3<f32>(2.0));
    let fr = g - base;
    var s = 0.0;
    for (var k = 0u; k < 8u; k = k + 1u) {
        s = s + corner_weight(k, fr) * faces[face_index(axis, vec3<i32>(base) + corner(k))];
    }
    return s;
}

fn sample_old(axis: u32, x: vec3<f32>) -> f32 {
    let d = vec3<f32>(face_dims(axis));
    let g = clamp(face_lattice(axis, x), vec3<f32>(0.0), d - vec3<f32>(1.0));
    let base = min(floor(g), d - vec3<f32>(2.0));
    let fr = g - base;
    var s = 0.0;
    for (var k = 0u; k < 8u; k = k + 1u) {
        s = s + corner_weight(k, fr) * faces_old[face_index(axis, vec3<i32>(base) + corner(k))];
    }
    return s;
}

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let p = thread_id(wg, nwg, lid);
    if (p >= P.dims.w) { return; }
    let x = pos[p].xyz;
    var v = vel[p].xyz;
    var pic = vec3<f32>(0.0);
    var old = vec3<f32>(0.0);
    for (var a = 0u; a < 3u; a = a + 1u) {
        pic[a] = sample_new(a, x);
        old[a] = sample_old(a, x);
    }
    let flip = v + (pic - old);
    vel[p] = vec4<f32>(mix(pic, flip, P.flip_ratio), 0.0);
}
