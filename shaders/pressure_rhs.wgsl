// Right-hand side of the pressure Poisson equation, per fluid cell:
//   A q = h^2 (target - div u) / dt,   q = p / rho,
// where A is the 7-point Laplacian (times -h^2) with solid neighbours dropped
// (Neumann) and air neighbours at q = 0 (free surface). `target` is the
// seed's density correction: where particles are packed denser than at rest,
// a positive divergence pushes them apart so the liquid keeps its volume.

@group(0) @binding(1) var<storage, read> faces: array<f32>;
@group(0) @binding(2) var<storage, read> cell_type: array<u32>;
@group(0) @binding(3) var<storage, read> density: array<i32>;
@group(0) @binding(4) var<storage, read_write> rhs: array<f32>;
@group(0) @binding(5) var<storage, read_write> reduce: array<atomic<u32>>;

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let i = thread_id(wg, nwg, lid);
    if (i >= cell_count()) { return; }
    if (cell_type[i] != FLUID) {
        rhs[i] = 0.0;
        return;
    }
    let c = cell_decode(i);
    var div = 0.0;
    for (var a = 0u; a < 3u; a = a + 1u) {
        div = div + faces[face_index(a, c + unit(a))] - faces[face_index(a, c)];
    }
    div = div * P.inv_h;
    let ratio = f32(density[i]) / (P.fixed_scale * P.rest_density);
    let excess = clamp(ratio - 1.0, 0.0, 1.0);
    let target_div = P.density_correction * excess / P.dt;
    let b = P.h * P.h * (target_div - div) / P.dt;
    rhs[i] = b;
    atomicMax(&reduce[2], ordered_bits(abs(b)));
}
