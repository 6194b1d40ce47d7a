// The moving solids' velocity at a point: the face field `solid_vel` (each
// MAC face's solid velocity along its axis over the substep,
// collision/motion.rs) sampled as the liquid's velocity is; zero while no
// solid moves. Appended to the kernels that call it; reads their
// `solid_vel` binding.

// The push-out of a point closer to the solids than the margin m: up to
// three projections along the distance field's normal (one is exact on a
// face; edges and corners of the interpolated field need a second look),
// each removing the velocity into the solid relative to the solid's own.
// The liquid's (particles_advect) and the whitewater's (whitewater_advance).
struct PushOut {
    x: vec3<f32>,
    v: vec3<f32>,
};

fn push_out(x0: vec3<f32>, v0: vec3<f32>, m: f32) -> PushOut {
    var x = x0;
    var v = v0;
    for (var it = 0; it < 3; it = it + 1) {
        let phi = sample_sdf(x);
        if (phi >= m) { break; }
        let grad = sdf_gradient(x);
        let len = length(grad);
        if (len <= 1.0e-12) { break; }
        let n = grad / len;
        x = x + (m - phi) * n;
        let vn = dot(v - solid_velocity(x), n);
        if (vn < 0.0) { v = v - vn * n; }
    }
    return PushOut(x, v);
}

fn solid_velocity(x: vec3<f32>) -> vec3<f32> {
    var u = vec3<f32>(0.0);
    if (P.motion.x == 0.0) { return u; }
    for (var a = 0u; a < 3u; a = a + 1u) {
        let st = face_stencil(a, x);
        var s = 0.0;
        for (var k = 0u; k < 8u; k = k + 1u) {
            s = s + corner_weight(k, st.fr) * solid_vel[face_index(a, st.base + corner(k))];
        }
        u[a] = s;
    }
    return u;
}
