// Solid boundary condition: zero normal velocity on every face that touches
// a solid cell or the domain walls (obstacles are static).

@group(0) @binding(1) var<storage, read_write> faces: array<f32>;
@group(0) @binding(2) var<storage, read> cell_type: array<u32>;

fn solid_at(c: vec3<i32>) -> bool {
    return !cell_inside(c) || cell_type[cell_index(c)] == SOLID;
}

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let f = thread_id(wg, nwg, lid);
    if (f >= face_count()) { return; }
    let axis = face_axis(f);
    let c = face_decode(axis, f);
    if (solid_at(c) || solid_at(c - unit(axis))) {
        faces[f] = 0.0;
    }
}
