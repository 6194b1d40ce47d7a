// Solid boundary condition on the MAC faces (obstacles are static):
// - a face between a solid cell (or the domain wall) and a non-solid cell
//   carries the solid's normal velocity, 0, and is valid;
// - a face with solid on both sides is inside the solid: no liquid sees it
//   directly, so it is marked invalid and the extrapolation fills it from
//   the liquid. A zero there would act as friction on every particle whose
//   stencil reaches into the wall (free slip must be free slip on obstacles
//   and terrain as it is on the domain floor, where the stencil is clamped).
// - a face of the domain that the scene makes open is not a wall: its
//   velocity is left free (outflow), unless the cell inside is solid.
// Run on the P2G field (before faces_old is taken: the advection field then
// satisfies the wall condition) and again after the body forces.

@group(0) @binding(1) var<storage, read_write> faces: array<f32>;
@group(0) @binding(2) var<storage, read> cell_type: array<u32>;
@group(0) @binding(3) var<storage, read_write> valid: array<u32>;

fn solid_at(c: vec3<i32>) -> bool {
    if (!cell_inside(c)) { return !beyond_open(c); }
    return cell_type[cell_index(c)] == SOLID;
}

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let f = thread_id(wg, nwg, lid);
    if (f >= face_count()) { return; }
    let axis = face_axis(f);
    let c = face_decode(axis, f);
    let s0 = solid_at(c - unit(axis));
    let s1 = solid_at(c);
    if (s0 && s1) {
        valid[f] = 0u;
    } else if (s0 || s1) {
        faces[f] = 0.0;
        valid[f] = 1u;
    }
}
