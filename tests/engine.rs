//! The engine judged against physics, on the real GPU path (lavapipe here):
//! hydrostatics, projection, free fall, Ritter's dam-break front, volume,
//! determinism, and the cache read back by an independent PLY reader.

#[path = "common/bake.rs"]
mod shared_bake;
#[path = "common/gpu.rs"]
mod shared_gpu;

use flip::cache::PointFrame;
use flip::collision;
use flip::sim::FlipWorld;
use shared_bake::{bake_to, scene};
use shared_gpu::gpu;
use std::path::Path;

fn centroid(f: &PointFrame) -> [f64; 3] {
    let mut c = [0.0; 3];
    for p in &f.positions {
        for a in 0..3 {
            c[a] += p[a] as f64;
        }
    }
    c.map(|x| x / f.len() as f64)
}

const G: f64 = 9.81;

#[test]
fn hydrostatic_tank_stays_at_rest_and_keeps_its_volume() {
    let gpu = gpu();
    let dir = tempfile::tempdir().unwrap();
    // Half-full tank, 0.25 m of water, jittered seeding (the default), 2 s.
    let h = 0.03125;
    let cache = bake_to(
        gpu,
        r#"{ "domain": { "min": [0,0,0], "max": [0.5,0.25,0.5], "cell_size": 0.03125 },
             "fluid": [ { "box": { "min": [0,0,0], "max": [0.5,0.25,0.25] } } ],
             "pressure": { "tolerance": 1e-5, "max_iterations": 3000 },
             "output": { "fps": 30, "frames": 61 } }"#,
        dir.path(),
    );
    let m = &cache.manifest;
    assert!(m.complete);
    // The issue's bar. Measured 0.0003 m/s; 0.018 m/s before the seeding's
    // cell-scale density error was relaxed (particles_relax.wgsl).
    let limit = 1e-3;
    let v0 = m.frames[0].fluid_volume;
    let e0 = m.frames[0].kinetic_energy + m.frames[0].potential_energy;
    for f in &m.frames {
        assert!(
            f.max_speed < limit,
            "frame {}: max speed {} >= {limit}",
            f.frame,
            f.max_speed
        );
        let drift = (f.fluid_volume - v0).abs() / v0;
        assert!(drift < 0.01, "frame {}: volume drift {drift}", f.frame);
        let e = f.kinetic_energy + f.potential_energy;
        assert!(
            e <= e0 + 1e-3 * e0,
            "frame {}: energy rose from {e0} to {e} J",
            f.frame
        );
    }
    assert!((m.frames.last().unwrap().time - 2.0).abs() < 1e-9);
    // The seeding is jittered, and no particle wanders more than h/10.
    let first = cache.points(1).unwrap();
    let last = cache.points(61).unwrap();
    let off_lattice = first
        .positions
        .iter()
        .filter(|p| ((p[0] as f64 / (h / 2.0)).fract() - 0.5).abs() > 0.05)
        .count();
    assert!(off_lattice > first.len() / 2, "seeding is not jittered");
    let moved = first
        .positions
        .iter()
        .zip(&last.positions)
        .map(|(a, b)| {
            (0..3)
                .map(|k| ((a[k] - b[k]) as f64).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .fold(0.0, f64::max);
    assert!(
        moved <= h / 10.0,
        "a particle moved {moved} m (h/10 = {})",
        h / 10.0
    );
}

#[test]
fn free_fall_follows_the_symplectic_euler_path() {
    let gpu = gpu();
    let dir = tempfile::tempdir().unwrap();
    let cache = bake_to(
        gpu,
        r#"{ "domain": { "min": [0,0,0], "max": [0.5,0.5,1.0], "cell_size": 0.0625 },
             "fluid": [ { "box": { "min": [0.1875,0.1875,0.6875], "max": [0.3125,0.3125,0.8125] } } ],
             "output": { "fps": 30, "frames": 10 } }"#,
        dir.path(),
    );
    let z0 = centroid(&cache.points(1).unwrap())[2];
    let f = cache.manifest.frame(10).unwrap();
    let t = f.time;
    assert!((t - 0.3).abs() < 1e-9);
    let z = centroid(&cache.points(10).unwrap())[2];
    // The advection moves particles through the substep's end field
    // (symplectic Euler, docs/method.md): after the kick v_k = -g t_k the
    // particle moves v_k dt_k, so the drop is g sum(t_k dt_k) =
    // g (t^2 + sum dt_k^2) / 2, half a kick ahead of z0 - g t^2 / 2. The
    // substeps are replayed as the bake chose them: from the speed read
    // back after each one, g t_k.
    let (mut now, mut sum_dt2) = (0.0f64, 0.0f64);
    for frame in 1..=9 {
        let end = frame as f64 / 30.0;
        while end - now > 1e-12 {
            let dt = flip::sim::timestep::next_dt(end - now, G * now, 0.0625, G, 1.0);
            now += dt;
            sum_dt2 += dt * dt;
        }
    }
    let drop = 0.5 * G * (t * t + sum_dt2);
    println!(
        "free fall over {t} s: fell {:.5} m, symplectic Euler {drop:.5} m, z0 - g t^2/2 {:.5} m",
        z0 - z,
        0.5 * G * t * t
    );
    assert!(
        ((z0 - z) - drop).abs() < 0.01 * drop,
        "fell {} m, expected {drop} m",
        z0 - z
    );
}

#[test]
fn dam_break_respects_ritter_conserves_volume_and_stays_in_the_domain() {
    let gpu = gpu();
    let dir = tempfile::tempdir().unwrap();
    let (x0, h0) = (0.25, 0.25);
    let cache = bake_to(
        gpu,
        r#"{ "domain": { "min": [0,0,0], "max": [1,0.125,0.5], "cell_size": 0.03125 },
             "fluid": [ { "box": { "min": [0,0,0], "max": [0.25,0.125,0.25] } } ],
             "pressure": { "tolerance": 1e-5, "max_iterations": 2000 },
             "output": { "fps": 30, "frames": 91 } }"#,
        dir.path(),
    );
    let m = &cache.manifest;
    let v0 = m.frames[0].fluid_volume;
    let mut front_moved = false;
    for e in &m.frames {
        let f = cache.points(e.frame).unwrap();
        let front = f
            .positions
            .iter()
            .map(|p| p[0] as f64)
            .fold(f64::MIN, f64::max);
        let ritter = x0 + 2.0 * (G * h0).sqrt() * e.time;
        if ritter < 1.0 {
            // One cell of slack: the seeded front sits half a sub-spacing from x0.
            assert!(
                front <= ritter + 0.03125,
                "frame {}: front {front} ahead of Ritter {ritter}",
                e.frame
            );
        }
        front_moved |= front > x0 + 0.2;
        // From below: against Ritter's front at the time origin fitted at 16
        // cells per h0 (t - 0.19 sqrt(h0 / g), tests/hydraulics.rs), this
        // 8-cells-per-h0 front has travelled 0.53-0.65 of the distance at
        // t = 0.17-0.27 s (the thin tip's lag, docs/method.md); half of it
        // bounds it, so a stuck or a half-speed front fails.
        let shifted = x0 + 2.0 * (G * h0).sqrt() * (e.time - 0.19 * (h0 / G).sqrt()).max(0.0);
        if e.time >= 0.15 && shifted < 1.0 {
            assert!(
                front - x0 >= 0.5 * (shifted - x0),
                "frame {}: front {front} at less than half the shifted Ritter travel ({shifted})",
                e.frame
            );
        }
        for p in f.positions.iter().chain(f.velocities.iter()) {
            assert!(p.iter().all(|x| x.is_finite()), "frame {}: NaN", e.frame);
        }
        for p in &f.positions {
            assert!(
                p[0] >= 0.0
                    && p[0] <= 1.0
                    && p[1] >= 0.0
                    && p[1] <= 0.125
                    && p[2] >= 0.0
                    && p[2] <= 0.5,
                "frame {}: particle outside the domain at {p:?}",
                e.frame
            );
        }
        // The level-set volume sees expansion as well as compression; in a
        // layer two to four cells deep its splash-time swings reach 2%
        // (the 2 x 1 x 1 m dam break at 1/32 m stays within -1.04%..+0.10%).
        let drift = (e.fluid_volume - v0).abs() / v0;
        assert!(
            drift < 0.03,
            "frame {}: volume drift {:.2}%",
            e.frame,
            drift * 100.0
        );
    }
    assert!(front_moved, "the column never collapsed");
}

#[test]
fn particles_never_enter_a_box_obstacle() {
    let gpu = gpu();
    let dir = tempfile::tempdir().unwrap();
    let json = r#"{ "domain": { "min": [0,0,0], "max": [1,0.125,0.5], "cell_size": 0.03125 },
             "fluid": [ { "box": { "min": [0,0,0], "max": [0.25,0.125,0.25] } } ],
             "obstacles": [ { "box": { "min": [0.5,0,0], "max": [0.625,0.125,0.125] } } ],
             "output": { "fps": 30, "frames": 31 } }"#;
    let cache = bake_to(gpu, json, dir.path());
    let sc = scene(json);
    let solids = collision::build(&sc, Path::new(".")).unwrap();
    let g = solids.grid;
    assert!(solids.solid_count() > 0);
    let mut hit = false;
    for e in &cache.manifest.frames {
        for p in &cache.points(e.frame).unwrap().positions {
            let c = g.cell_of([p[0] as f64, p[1] as f64, p[2] as f64]);
            assert_eq!(
                solids.solid[g.index(c[0], c[1], c[2])],
                0,
                "frame {}: particle {p:?} in a solid cell",
                e.frame
            );
            hit |= p[0] > 0.45 && p[0] < 0.5 && p[2] < 0.125;
        }
    }
    assert!(hit, "the surge never reached the obstacle");
}

#[test]
fn projection_leaves_divergence_below_the_tolerance() {
    let gpu = gpu();
    let tol = 1e-5;
    let sc = scene(
        r#"{ "domain": { "min": [0,0,0], "max": [0.5,0.25,0.5], "cell_size": 0.03125 },
             "fluid": [ { "box": { "min": [0,0,0], "max": [0.125,0.25,0.375] } } ],
             "physics": { "density_correction": 0.0 },
             "pressure": { "tolerance": 1e-5, "max_iterations": 5000 } }"#,
    );
    let solids = collision::build(&sc, Path::new(".")).unwrap();
    let mut world = FlipWorld::new(gpu, &sc, &solids).unwrap();
    let dt = 1.0 / 60.0;
    for _ in 0..6 {
        world.step(dt).unwrap();
    }
    let st = world.step(dt).unwrap();
    assert!(
        st.pressure.residual <= tol,
        "solver stopped at {}",
        st.pressure.residual
    );
    let faces: Vec<f32> =
        bytemuck::pod_collect_to_vec(&world.passes.read_faces(&world.passes.state.faces).unwrap());
    let types: Vec<u32> = bytemuck::pod_collect_to_vec(
        &world
            .passes
            .read_cells(&world.passes.state.cell_type)
            .unwrap(),
    );
    let rhs: Vec<f32> =
        bytemuck::pod_collect_to_vec(&world.passes.read_cells(&world.passes.state.rhs).unwrap());
    let [nx, ny, nz] = solids.grid.dims.map(|n| n as usize);
    let h = solids.grid.cell_size;
    let (nu, nv) = ((nx + 1) * ny * nz, nx * (ny + 1) * nz);
    let u = |i: usize, j: usize, k: usize| faces[i + (nx + 1) * (j + ny * k)] as f64;
    let v = |i: usize, j: usize, k: usize| faces[nu + i + nx * (j + (ny + 1) * k)] as f64;
    let w = |i: usize, j: usize, k: usize| faces[nu + nv + i + nx * (j + ny * k)] as f64;
    let (mut max_div, mut max_b, mut fluid) = (0f64, 0f64, 0);
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let c = i + nx * (j + ny * k);
                if types[c] != 1 {
                    continue;
                }
                fluid += 1;
                let div = (u(i + 1, j, k) - u(i, j, k) + v(i, j + 1, k) - v(i, j, k)
                    + w(i, j, k + 1)
                    - w(i, j, k))
                    / h;
                max_div = max_div.max(div.abs());
                max_b = max_b.max((rhs[c] as f64).abs());
            }
        }
    }
    assert!(fluid > 100);
    // b = -h^2 div0 / dt, so the divergence before projection was max|b| dt / h^2.
    let div_before = max_b * dt / (h * h);
    let speed_scale = world.max_speed().max(1e-6);
    // After: |div| <= tol * |div before|, plus f32 rounding of face differences.
    let allowed = tol * div_before + 1e-5 * speed_scale / h;
    assert!(
        max_div <= allowed,
        "max |div u| = {max_div:e} > {allowed:e} (before: {div_before:e})"
    );
    assert!(
        div_before > 1e3 * allowed,
        "the test needs a flow to project (div before {div_before:e})"
    );
}

#[test]
fn bakes_are_deterministic_and_readable_by_an_independent_ply_reader() {
    let gpu = gpu();
    let json = r#"{ "domain": { "min": [0,0,0], "max": [0.5,0.25,0.25], "cell_size": 0.03125 },
             "fluid": [ { "box": { "min": [0,0,0], "max": [0.125,0.25,0.125] } } ],
             "pressure": { "max_iterations": 200 },
             "output": { "fps": 30, "frames": 12 } }"#;
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let ca = bake_to(gpu, json, a.path());
    bake_to(gpu, json, b.path());
    for e in &ca.manifest.frames {
        let fa = std::fs::read(a.path().join(&e.points)).unwrap();
        let fb = std::fs::read(b.path().join(&e.points)).unwrap();
        assert!(fa == fb, "frame {} differs between two bakes", e.frame);
    }
    // ply-rs reads frame 12 to the same values.
    use ply_rs_bw::parser::Parser;
    use ply_rs_bw::ply::{DefaultElement, Property};
    let e = ca.manifest.frame(12).unwrap();
    let mut file = std::fs::File::open(a.path().join(&e.points)).unwrap();
    let ply = Parser::<DefaultElement>::new().read_ply(&mut file).unwrap();
    let verts = &ply.payload["vertex"];
    let ours = ca.points(12).unwrap();
    assert_eq!(verts.len() as u64, e.count);
    assert_eq!(verts.len(), ours.len());
    let get = |el: &DefaultElement, k: &str| match el.get(k) {
        Some(Property::Float(x)) => *x as f64,
        Some(Property::UInt(x)) => *x as f64,
        other => panic!("property {k}: {other:?}"),
    };
    for (i, el) in verts.iter().enumerate() {
        assert_eq!(get(el, "x"), ours.positions[i][0] as f64);
        assert_eq!(get(el, "z"), ours.positions[i][2] as f64);
        assert_eq!(get(el, "vy"), ours.velocities[i][1] as f64);
        assert_eq!(get(el, "id"), i as f64);
    }
    let moved = ours
        .positions
        .iter()
        .zip(&ca.points(1).unwrap().positions)
        .any(|(p, q)| p != q);
    assert!(moved);
}
