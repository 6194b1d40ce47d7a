// Free-surface helpers, appended to the kernels that call surface_theta_at
// (they declare `density: array<i32>` and `cell_type: array<u32>`).
//
// The ghost-fluid share theta between a fluid and an air cell comes from
// the liquid level set phi = 1/2 - rho/rho0 (common.wgsl), with rho
// smoothed across the face: a [1 2 1] x [1 2 1] / 16 average over the
// 3 x 3 cells in the plane of the face, solids left out. Across the face
// (along the normal) nothing is smoothed, so a flat surface is found
// exactly where it is; along it, the particles' sampling noise (a jittered
// seeding, spray) is damped before it becomes a pressure difference
// between neighbouring columns.

// Type of cell c; outside the grid is solid.
fn type_at(c: vec3<i32>) -> u32 {
    if (!cell_inside(c)) { return SOLID; }
    return cell_type[cell_index(c)];
}

fn tangential_density(c: vec3<i32>, axis: u32) -> f32 {
    let t1 = unit((axis + 1u) % 3u);
    let t2 = unit((axis + 2u) % 3u);
    var s = 0.0;
    var wsum = 0.0;
    for (var a = -1; a <= 1; a = a + 1) {
        for (var b = -1; b <= 1; b = b + 1) {
            let q = c + t1 * a + t2 * b;
            if (!cell_inside(q)) { continue; }
            let j = cell_index(q);
            if (cell_type[j] == SOLID) { continue; }
            let w = f32((2 - abs(a)) * (2 - abs(b)));
            s = s + w * density_ratio(density[j]);
            wsum = wsum + w;
        }
    }
    return select(0.0, s / wsum, wsum > 0.0);
}

// Share of the way from fluid cell `cf` to its air neighbour `ca` (along
// `axis`) at which the liquid surface lies.
fn surface_theta_at(cf: vec3<i32>, ca: vec3<i32>, axis: u32) -> f32 {
    return surface_theta(tangential_density(cf, axis), tangential_density(ca, axis));
}
