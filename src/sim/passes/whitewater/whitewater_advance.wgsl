// One substep of every diffuse particle emitted before this one. Its kind
// comes from the liquid fraction where it is (ww_fraction, the liquid's
// density at the substep's start): spray below WW_SPRAY_BELOW, a bubble
// above WW_BUBBLE_ABOVE, foam between (a band about one cell thick around
// the half-density surface). Then, by kind:
//   spray   ballistic with linear air drag k (dv/dt = g - k v), integrated
//           exactly over the substep (so drag 0 is the parabola to
//           rounding, whatever the substep);
//   foam    carried by the liquid's velocity (midpoint rule);
//   bubble  dv/dt = -buoyancy g + bubble_drag (u - v), implicit in the
//           drag, then moved by v: it rises, and turns into foam where the
//           fraction falls under WW_BUBBLE_ABOVE near the surface.
// Collisions as the liquid's push-out (distance field, the velocity into
// a solid removed relative to a moving one), the domain's walls as theirs;
// a particle is removed (WW_DEAD) when its lifetime runs out, beyond an
// open face, in a sink, or still in a solid cell.

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let p = thread_id(wg, nwg, lid);
    if (p >= W.count) { return; }
    var d = diffuse[p];
    if (d.tag.w == WW_DEAD) { return; }
    let dt = P.dt;
    let g = P.gravity.xyz;
    let x = d.pos.xyz;
    var v = d.vel.xyz;
    let life = d.vel.w - dt;
    let f = ww_fraction(x);
    var kind = WW_FOAM;
    if (f < WW_SPRAY_BELOW) { kind = WW_SPRAY; }
    if (f > WW_BUBBLE_ABOVE) { kind = WW_BUBBLE; }

    var xn = x;
    if (kind == WW_SPRAY) {
        let k = W.drag;
        if (k * dt < 1.0e-4) {
            xn = x + dt * v + (0.5 * dt * dt) * g;
            v = v + dt * g;
        } else {
            let e = exp(-k * dt);
            let terminal = g / k;
            xn = x + dt * terminal + (v - terminal) * ((1.0 - e) / k);
            v = terminal + (v - terminal) * e;
        }
    } else if (kind == WW_FOAM) {
        let u1 = ww_liquid_velocity(x);
        let u2 = ww_liquid_velocity(x + (0.5 * dt) * u1);
        xn = x + dt * u2;
        v = u2;
    } else {
        let u = ww_liquid_velocity(x);
        let kd = W.bubble_drag;
        v = (v + dt * (kd * u - W.buoyancy * g)) / (1.0 + dt * kd);
        xn = x + dt * v;
    }

    let m = P.collision_margin;
    let pushed = push_out(xn, v, m);
    xn = pushed.x;
    v = pushed.v;

    let lo = P.origin.xyz + vec3<f32>(m);
    let hi = P.origin.xyz + vec3<f32>(P.dims.xyz) * P.h - vec3<f32>(m);
    var dead = life <= 0.0;
    for (var a = 0u; a < 3u; a = a + 1u) {
        if (domain_face_open(a, 0u) && xn[a] < lo[a]) {
            if (xn[a] < lo[a] - m) { dead = true; }
            continue;
        }
        if (domain_face_open(a, 1u) && xn[a] > hi[a]) {
            if (xn[a] > hi[a] + m) { dead = true; }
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
    let cell = cell_index(cell_of(xn));
    if (solid[cell] != 0u) { dead = true; }
    if (arrayLength(&sink) >= cell_count() && sink[cell] != 0u) { dead = true; }
    d.pos = vec4<f32>(xn, 0.0);
    d.vel = vec4<f32>(v, life);
    d.tag.w = select(kind, WW_DEAD, dead);
    diffuse[p] = d;
}
