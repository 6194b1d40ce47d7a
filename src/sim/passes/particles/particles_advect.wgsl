// Particle advection: RK2 (midpoint) in space through the substep's
// projected end field (`faces`), so in time the positions take the
// velocity the substep's kick has just given (symplectic Euler, or
// leapfrog with the velocities at half steps): the scheme keeps an
// oscillation's energy bounded, where averaging the start and end fields
// (the trapezoidal rule beside the explicit kick) gains it (1 + w^2 dt^2 / 2
// per step for a harmonic oscillator; docs/method.md). A free fall runs
// g sum(dt^2) / 2 ahead of z0 - g t^2 / 2. The density projection's
// displacement grad psi (density_rhs.wgsl) is added to the position only.
// Then collisions: a path that would cross into an obstacle slides along
// its surface (no particle jumps a one-cell wall, whatever the speed),
// particles are projected out of solids along the distance-field gradient
// (normal velocity into the solid removed) and kept inside the domain walls.
// A particle that ends beyond an open face of the domain is removed: marked
// dead (pos.w = 1, common.wgsl), its slot and its last state kept, skipped
// by every particle pass from then on; one that ends in a sink cell (scene
// `sinks`, one flag per cell in `sink`) likewise, marked 2 so the tally
// books it apart. vel.w (the particle's origin: -(block + 1) seeded, s + 1 emitted by
// source s) is kept.

@group(0) @binding(1) var<storage, read_write> pos: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> vel: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> faces: array<f32>;
@group(0) @binding(4) var<storage, read> sdf: array<f32>;
@group(0) @binding(5) var<storage, read_write> reduce: array<atomic<u32>>;
@group(0) @binding(6) var<storage, read> solid: array<u32>;
// grad psi on the faces (faces_psi_gradient.wgsl).
@group(0) @binding(7) var<storage, read> shift: array<f32>;
// 1 in a sink's cells; a scene without sinks binds a buffer shorter than
// the grid (every sink test then reads false).
@group(0) @binding(8) var<storage, read> sink: array<u32>;
// The moving solids' velocity on the faces (motion.wgsl): the push-out
// removes the velocity into a solid relative to the solid's own.
@group(0) @binding(9) var<storage, read> solid_vel: array<f32>;

fn displacement(x: vec3<f32>) -> vec3<f32> {
    var d = vec3<f32>(0.0);
    for (var a = 0u; a < 3u; a = a + 1u) {
        let st = face_stencil(a, x);
        for (var k = 0u; k < 8u; k = k + 1u) {
            d[a] = d[a] + corner_weight(k, st.fr) * shift[face_index(a, st.base + corner(k))];
        }
    }
    // A projection step never moves a particle more than half a cell.
    let len = length(d);
    let cap = 0.5 * P.h;
    if (len > cap) { d = d * (cap / len); }
    return d;
}

fn solid_cell(x: vec3<f32>) -> bool {
    return solid[cell_index(cell_of(x))] != 0u;
}

fn grid_velocity(x: vec3<f32>) -> vec3<f32> {
    var u = vec3<f32>(0.0);
    for (var a = 0u; a < 3u; a = a + 1u) {
        let st = face_stencil(a, x);
        for (var k = 0u; k < 8u; k = k + 1u) {
            u[a] = u[a] + corner_weight(k, st.fr) * faces[face_index(a, st.base + corner(k))];
        }
    }
    return u;
}

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let p = thread_id(wg, nwg, lid);
    if (p >= P.dims.w) { return; }
    if (particle_dead(pos[p].w)) { return; }
    let x = pos[p].xyz;
    var v = vel[p].xyz;
    let k1 = grid_velocity(x);
    let xm = x + 0.5 * P.dt * k1;
    let k2 = grid_velocity(xm);
    var xn = x + P.dt * k2 + displacement(x);

    // March the straight path in quarter cells against the distance field.
    // A step that ends closer to an obstacle than the margin is put back
    // on the margin along the field's normal, and the motion into the
    // obstacle is removed from the rest of the path and from the velocity
    // (the particle slides along the surface, whatever its slope: a cell
    // test here would be a stair). Only if that still leaves it inside does
    // the particle stop where it is. A one-cell wall spans four steps, so no
    // particle jumps it.
    let m = P.collision_margin;
    // The interpolated distance changes by at most sqrt(3) per metre, so a
    // path shorter than the clearance at its start needs no march.
    let phi0 = sample_sdf(x);
    if (phi0 >= 0.0 && phi0 < 1.7321 * length(xn - x) + m) {
        let steps = max(min(u32(ceil(length(xn - x) * P.inv_h * 4.0)), 256u), 1u);
        var dd = (xn - x) / f32(steps);
        var q = x;
        for (var s = 1u; s <= steps; s = s + 1u) {
            var nq = q + dd;
            let phi = sample_sdf(nq);
            if (phi < m) {
                let g = sdf_gradient(nq);
                let len = length(g);
                if (len > 1.0e-12) {
                    let n = g / len;
                    nq = nq + (m - phi) * n;
                    let dn = dot(dd, n);
                    if (dn < 0.0) { dd = dd - dn * n; }
                    let vn = dot(v - solid_velocity(nq), n);
                    if (vn < 0.0) { v = v - vn * n; }
                }
                if (sample_sdf(nq) < 0.0 || solid_cell(nq)) { break; }
            }
            q = nq;
        }
        xn = q;
    }

    let pushed = push_out(xn, v, m);
    xn = pushed.x;
    v = pushed.v;

    // The interpolated distance field rounds off convex corners; a particle
    // it leaves inside a solid cell steps out through the nearest free face.
    let c = cell_of(xn);
    if (solid[cell_index(c)] != 0u) {
        var best = 1.0e30;
        var best_x = xn;
        var best_axis = 0u;
        var best_sign = 0.0;
        for (var a = 0u; a < 3u; a = a + 1u) {
            for (var s = -1; s <= 1; s = s + 2) {
                let q = c + unit(a) * s;
                if (!cell_inside(q) || solid[cell_index(q)] != 0u) { continue; }
                var face = P.origin[a] + f32(c[a]) * P.h - m;
                if (s > 0) { face = P.origin[a] + f32(c[a] + 1) * P.h + m; }
                let d = abs(face - xn[a]);
                if (d < best) {
                    best = d;
                    best_x = xn;
                    best_x[a] = face;
                    best_axis = a;
                    best_sign = f32(s);
                }
            }
        }
        if (best < 1.0e30) {
            xn = best_x;
            // Remove the velocity component pointing back into the solid
            // (relative to a moving one).
            let us = solid_velocity(xn)[best_axis];
            if ((v[best_axis] - us) * best_sign < 0.0) { v[best_axis] = us; }
        }
    }

    let lo = P.origin.xyz + vec3<f32>(m);
    let hi = P.origin.xyz + vec3<f32>(P.dims.xyz) * P.h - vec3<f32>(m);
    var dead = 0.0;
    for (var a = 0u; a < 3u; a = a + 1u) {
        if (domain_face_open(a, 0u) && xn[a] < lo[a]) {
            if (xn[a] < lo[a] - m) { dead = 1.0; }
            continue;
        }
        if (domain_face_open(a, 1u) && xn[a] > hi[a]) {
            if (xn[a] > hi[a] + m) { dead = 1.0; }
            continue;
        }
        if (xn[a] < lo[a]) {
            xn[a] = lo[a];
            v[a] = max(v[a], 0.0);
        }
        if (xn[a] > hi[a]) {
            xn[a] = hi[a];
            v[a] = min(v[a], 0.0);
        }
    }
    // Sinks remove what ends in their cells; never while the seeding is
    // relaxed (dt = 0), which moves particles without time passing.
    if (dead == 0.0 && P.dt > 0.0 && arrayLength(&sink) >= cell_count()) {
        if (sink[cell_index(cell_of(xn))] != 0u) { dead = 2.0; }
    }
    pos[p] = vec4<f32>(xn, dead);
    vel[p] = vec4<f32>(v, vel[p].w);
    let speed = length(v);
    // NaN would compare false everywhere: report it as infinity.
    atomicMax(&reduce[SLOT_MAX_SPEED], select(0x7f800000u, ordered_bits(speed), speed == speed));
}
