// Bed friction, Manning's law (docs/flood.md, "Bed friction"). The
// depth-averaged momentum balance of a flow of depth H over a bed of
// roughness n loses tau_b / rho = g n^2 |U| U / H^(1/3) per unit area, so
// the depth-averaged velocity obeys dU/dt = -g n^2 |U| U / H^(4/3). This
// solver resolves no turbulent shear that would carry the bed stress up the
// column (free slip, inviscid), so the stress is spread over the column as
// the depth-averaged law does: every horizontal face of the water column
// gets, implicit in time (it can slow the flow to rest, never reverse it),
//   u <- u / (1 + dt g n^2 |u| / H^(4/3)),
// |u| the horizontal speed at the face at the start of the substep
// (faces_old: the linearised implicit form, and no face reads another that
// this pass writes, so the result does not depend on thread order), H the column's water depth above
// its bed (h times the sum of rho/rho0 over the wet cells, fluid or spray,
// from the bed up to the first empty or solid one), n the bed's Manning
// coefficient: `bed_n` of the solid cell under the column, or P.manning_n on
// the domain floor. Only water that touches the bed is braked: a column
// with an empty (AIR) cell between the face's cell and the bed (a jet, a
// fall, a sheet flying over a rough floor) has no bed stress. A face takes
// the mean of the (one or two) fluid-side columns it joins.
// (With H = dz, one cell of water, this is the bed-layer form
// u / (1 + dt g n^2 |u| / (H^(1/3) dz)).)

@group(0) @binding(1) var<storage, read_write> faces: array<f32>;
@group(0) @binding(2) var<storage, read> cell_type: array<u32>;
@group(0) @binding(3) var<storage, read> density: array<i32>;
@group(0) @binding(4) var<storage, read> bed_n: array<f32>;
@group(0) @binding(5) var<storage, read> faces_old: array<f32>;

struct Column {
    depth: f32,
    n: f32,
};

// The column of cell c: its depth and its bed's n (depth 0 where an empty
// cell lies between c and the bed).
fn column(c: vec3<i32>) -> Column {
    var kb = c.z - 1;
    var n = P.manning_n;
    loop {
        if (kb < 0) { break; }
        let j = cell_index(vec3<i32>(c.x, c.y, kb));
        if (cell_type[j] == SOLID) {
            n = bed_n[j];
            break;
        }
        if (cell_type[j] == AIR) { return Column(0.0, 0.0); }
        kb = kb - 1;
    }
    var s = 0.0;
    for (var k = kb + 1; k < i32(P.dims.z); k = k + 1) {
        let j = cell_index(vec3<i32>(c.x, c.y, k));
        if (cell_type[j] == SOLID || cell_type[j] == AIR) { break; }
        s = s + max(density_ratio(density[j]), 0.0);
    }
    return Column(s * P.h, n);
}

// The other horizontal velocity component at face (axis, c1) at the start
// of the substep: the mean of
// the four faces of axis `o` around it (those inside the grid).
fn cross_velocity(axis: u32, c1: vec3<i32>) -> f32 {
    let o = 1u - axis;
    var s = 0.0;
    var w = 0.0;
    for (var a = -1; a <= 0; a = a + 1) {
        for (var b = 0; b <= 1; b = b + 1) {
            let q = c1 + unit(axis) * a + unit(o) * b;
            if (!face_inside(o, q)) { continue; }
            s = s + faces_old[face_index(o, q)];
            w = w + 1.0;
        }
    }
    return select(0.0, s / w, w > 0.0);
}

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let f = thread_id(wg, nwg, lid);
    if (f >= face_count()) { return; }
    let axis = face_axis(f);
    if (axis == 2u) { return; }
    let c1 = face_decode(axis, f);
    let c0 = c1 - unit(axis);
    var depth = 0.0;
    var n = 0.0;
    var sides = 0.0;
    var fluid = false;
    for (var s = 0; s < 2; s = s + 1) {
        let c = select(c0, c1, s == 1);
        if (!cell_inside(c)) { continue; }
        let t = cell_type[cell_index(c)];
        if (t == SOLID) { return; }
        if (t != FLUID) { continue; }
        fluid = true;
        let col = column(c);
        depth = depth + col.depth;
        n = n + col.n;
        sides = sides + 1.0;
    }
    if (!fluid) { return; }
    depth = depth / sides;
    n = n / sides;
    if (n <= 0.0 || depth <= 0.0) { return; }
    let u = faces[f];
    let speed = length(vec2<f32>(faces_old[f], cross_velocity(axis, c1)));
    let g = length(P.gravity.xyz);
    let k = P.dt * g * n * n * speed / pow(depth, 4.0 / 3.0);
    faces[f] = u / (1.0 + k);
}
