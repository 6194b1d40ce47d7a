//! Obstacles that move (`motion` keys): the moving-solid boundary
//! condition on the native engine, checked against what a rigid body in a
//! tank must do (docs/collision.md). The WGSL side of every pass it touches
//! is held to the native one in tests/passes.rs.

use flip::collision::{self, motion::Motion};
use flip::scene::Scene;
use flip::sim::NativeWorld;
use std::path::Path;

/// A 1 x 0.25 m tank, water 0.2 m deep, and a box 0.2 m long spanning the
/// tank's width that starts above the water (bottom at 0.3 m), is pushed
/// down to a bottom at 0.1 m over 1 s, held 1 s, pulled back out over 1 s
/// and held 1 s.
const PUSHED: &str = r#"{
  "domain": { "min": [0,0,0], "max": [1,0.25,0.5], "cell_size": 0.03125 },
  "fluid": [ { "box": { "min": [0,0,0], "max": [1,0.25,0.2] } } ],
  "obstacles": [ { "box": { "min": [0.4,0,0.3], "max": [0.6,0.25,0.45] },
                   "motion": [[0,[0,0,0],[0,0,0]], [1,[0,0,-0.2],[0,0,0]],
                              [2,[0,0,-0.2],[0,0,0]], [3,[0,0,0],[0,0,0]]] } ],
  "output": { "fps": 10, "frames": 40 }
}"#;

fn scene(json: &str) -> Scene {
    let s = Scene::parse(json, Path::new("motion.json")).unwrap();
    s.validate(Path::new("motion.json")).unwrap();
    s
}

/// A world of `scene` with its motion set.
fn world(scene: &Scene) -> (NativeWorld, Motion) {
    let dir = Path::new(".");
    let solids = collision::build(scene, dir).unwrap();
    let mut w = NativeWorld::new(scene, &solids).unwrap();
    let base = collision::build_at(scene, dir, 0.0).unwrap();
    let motion = Motion::build(scene, dir, base)
        .unwrap()
        .expect("a moving obstacle");
    w.set_motion(motion.clone());
    (w, motion)
}

/// Steps `w` to time `t` (CFL 1), calling `each` after every substep.
fn run_to<P: flip::sim::Passes>(
    w: &mut flip::sim::World<P>,
    scene: &Scene,
    t: f64,
    mut each: impl FnMut(&flip::sim::World<P>),
) {
    let h = scene.domain.cell_size;
    while t - w.time() > 1e-9 {
        let dt = flip::sim::timestep::next_dt(t - w.time(), w.max_speed(), h, 9.81, 1.0);
        w.step(dt).unwrap();
        each(w);
    }
}

/// Mean depth of the water beside the box, from the particles there:
/// count x particle volume / area. Particles keep the collision margin m
/// from every solid, so the water beside the box lies at x < 0.4 - m or
/// x > 0.6 + m, on a free area of (0.8 - 2 m) x 0.25 m. Sloshing moves
/// water within that area, not in or out of it, so the mean is the level
/// the displaced volume sets.
fn free_depth(w: &NativeWorld, scene: &Scene) -> f64 {
    let p = w.read_particles().unwrap();
    let n = p
        .positions
        .iter()
        .filter(|x| x[0] < 0.4 || x[0] > 0.6)
        .count() as f64;
    n * scene.particle_volume() / free_area(scene)
}

/// The collision margin (metres): particles keep it from solids.
fn margin(scene: &Scene) -> f64 {
    collision::cut::MARGIN_CELLS * scene.domain.cell_size
}

/// The area beside the pushed box that particles may take, m^2.
fn free_area(scene: &Scene) -> f64 {
    (0.8 - 2.0 * margin(scene)) * 0.25
}

/// The liquid's volume (the level set of the particles' density, the
/// manifest's `fluid_volume`), m^3.
fn liquid_volume(w: &NativeWorld, scene: &Scene) -> f64 {
    let p = w.read_particles().unwrap();
    let grid = collision::scene_grid(scene);
    flip::metrics::liquid_volume(
        &p.positions,
        &grid,
        scene.physics.particles_per_cell,
        None,
        None,
    )
    .total()
}

/// The largest depths of a particle inside the moving box, metres: in the
/// moving distance field the simulation sees (`motion`'s field at the
/// current pose, trilinear between cell centres) and in the box's exact
/// shape (where the cell-centred field rounds the box's edges off).
fn deepest_inside(w: &NativeWorld, motion: &Motion) -> (f64, f64) {
    let (_, pose) = w.obstacle_poses()[0];
    let field = motion.at(w.time(), 0.0).field;
    let p = w.read_particles().unwrap();
    let (min, max) = ([0.4, 0.0, 0.3], [0.6, 0.25, 0.45]);
    p.positions
        .iter()
        .fold((0.0f64, 0.0f64), |(in_field, in_box), x| {
            let x = [x[0] as f64, x[1] as f64, x[2] as f64];
            let r = pose.inverse(x);
            let exact = (0..3)
                .map(|a| (r[a] - min[a]).min(max[a] - r[a]))
                .fold(f64::INFINITY, f64::min);
            (in_field.max(-field.sdf_at(x)), in_box.max(exact))
        })
}

#[test]
fn a_box_pushed_into_a_tank_raises_the_level_by_the_displaced_volume() {
    let sc = scene(PUSHED);
    let h = sc.domain.cell_size;
    let (mut w, motion) = world(&sc);
    let seeded = w.read_particles().unwrap().len() as f64 * sc.particle_volume();
    let level0 = seeded / 0.25;
    let volume0 = liquid_volume(&w, &sc);
    let mut worst = (0.0f64, 0.0f64);
    let mut deepest = |w: &NativeWorld| {
        let (f, b) = deepest_inside(w, &motion);
        worst = (worst.0.max(f), worst.1.max(b));
    };
    run_to(&mut w, &sc, 1.5, &mut deepest);
    // Held with its bottom at 0.1 m: V = level A_free + (0.1 - m) A_box,
    // with the box's footprint grown by the margin the particles keep from
    // it (A_box = (0.2 + 2 m) x 0.25; the margin shell is 3.6% of the
    // displaced volume here, and leaving it out reads +7.4%). Averaged over
    // the last half second of the hold, substep by substep. Measured +3.4%:
    // the water under the box holds 3.5% fewer particles than its volume
    // at the seeding's density (bound 5%; docs/collision.md).
    // Also counted: the particles in the sliver under the lid, between the
    // last whole cell's top (z = 3 h) and the margin below the box's
    // bottom, a cut cell. As air (the cell holds no particle and nothing
    // lies above it) it was a q = 0 sink the water packed into: 1.94
    // times its share, 1.52 as liquid (cells_classify.wgsl `covered`;
    // particles stack on the margin, so the share is not 1).
    let seeded_n = w.read_particles().unwrap().len() as f64;
    let lid = 0.1 - margin(&sc);
    let (mut sum, mut n, mut sliver) = (0.0, 0, 0.0);
    run_to(&mut w, &sc, 2.0, |w| {
        deepest(w);
        sum += free_depth(w, &sc);
        let p = w.read_particles().unwrap();
        sliver += p
            .positions
            .iter()
            .filter(|x| x[0] > 0.4 && x[0] < 0.6 && x[2] as f64 >= 3.0 * h && (x[2] as f64) < 0.1)
            .count() as f64;
        n += 1;
    });
    let share = seeded_n / (1.0 * 0.25 * 0.2) * 0.2 * 0.25 * (lid - 3.0 * h);
    let packed = sliver / n as f64 / share;
    println!("the sliver under the lid holds {packed:.2} times its share of particles");
    assert!(
        packed <= 1.75,
        "the sliver under the lid holds {packed} times its share"
    );
    let rise = sum / n as f64 - level0;
    // Particle volumes count the seeding's density (its particles per
    // cubic metre of the 0.2 m slab it filled): the water under the box
    // counts that much too.
    let per_m3 = level0 / 0.2;
    let m = margin(&sc);
    let want = (seeded - per_m3 * (0.2 + 2.0 * m) * 0.25 * (0.1 - m)) / free_area(&sc) - level0;
    println!(
        "level {level0:.4} m, beside the pushed box +{rise:.5} m (displaced volume / free area +{want:.5})"
    );
    assert!((rise - want).abs() <= 0.05 * want, "rise {rise} vs {want}");
    run_to(&mut w, &sc, 4.0, &mut deepest);
    // Pulled out: the liquid's volume is back to the start's, within half
    // the project's +-1% (none lost in the box, none made by the push).
    let change = liquid_volume(&w, &sc) / volume0 - 1.0;
    let back = change * volume0 / 0.25;
    println!(
        "pulled out: volume {:+.3}% (level {back:+.5} m) from the start; deepest particle inside the box: {:.3} h in the moving distance field, {:.3} h in the exact box",
        100.0 * change,
        worst.0 / h,
        worst.1 / h
    );
    assert!(
        change.abs() <= 0.005,
        "volume changed {:.3}%",
        100.0 * change
    );
    assert!(
        worst.0 <= 0.25 * h,
        "a particle was {:.3} h inside the moving distance field",
        worst.0 / h
    );
}

/// Piston wave-maker (Dean & Dalrymple, Water Wave Mechanics for Engineers
/// and Scientists, 1991, 6.2): a paddle of stroke S moving as
/// (S / 2) sin(w t) in water of depth d makes progressive waves of height
/// H = S 2 (cosh 2kd - 1) / (sinh 2kd + 2kd) and the paddle's period, k
/// from w^2 = g k tanh(kd). Here d = 0.25 m, kd = 1 (T = 1.149 s). The paddle ramps up over its first period; the gauge at
/// x = 2 m (1.8 m from it) sees steady waves from 3 s until the far wall's
/// reflection returns (7.5 s at the group speed). S = 0.06 m gives waves
/// of 2.4 cells (H = 0.0589 m): measured -6.6%, period -0.15%
/// (docs/collision.md).
fn piston(backend: &str) -> (Scene, f64, f64) {
    let (d, kd, stroke) = (0.25f64, 1.0f64, 0.06f64);
    let k = kd / d;
    let w = (9.81 * k * kd.tanh()).sqrt();
    let period = 2.0 * std::f64::consts::PI / w;
    let mut keys = Vec::new();
    for i in 0..=200 {
        let t = i as f64 * period / 24.0;
        let ramp = (t / period).min(1.0);
        let x = ramp * 0.5 * stroke * (w * t).sin();
        keys.push(format!("[{t:.6},[{x:.8},0,0],[0,0,0]]"));
    }
    let json = format!(
        r#"{{
      "domain": {{ "min": [0,0,0], "max": [6,0.05,0.4], "cell_size": 0.025 }},
      "fluid": [ {{ "box": {{ "min": [0.2,0,0], "max": [6,0.05,{d}] }} }} ],
      "obstacles": [ {{ "box": {{ "min": [0.1,0,0], "max": [0.2,0.05,0.35] }},
                       "motion": [{}] }} ],
      "pressure": {{ "backend": "{backend}" }},
      "output": {{ "fps": 40, "frames": 281 }}
    }}"#,
        keys.join(",")
    );
    let h = 2.0 * stroke * ((2.0 * kd).cosh() - 1.0) / ((2.0 * kd).sinh() + 2.0 * kd);
    (scene(&json), period, h)
}

/// Water depth at x = 2 m (the columns within 0.05 m of it), from the
/// particles there.
fn gauge<P: flip::sim::Passes>(w: &flip::sim::World<P>, scene: &Scene) -> f64 {
    let p = w.read_particles().unwrap();
    let n = p
        .positions
        .iter()
        .filter(|x| (x[0] as f64 - 2.0).abs() < 0.05)
        .count() as f64;
    n * scene.particle_volume() / (0.1 * 0.05)
}

/// Amplitude of the component at angular frequency `w` of `s` (time,
/// elevation about its mean) by least squares, the samples weighted by
/// their spans (they are at substeps, not evenly spaced).
fn amplitude(s: &[(f64, f64)], mean: f64, w: f64) -> f64 {
    let (mut a, mut b, mut total) = (0.0, 0.0, 0.0);
    for p in s.windows(2) {
        let t = 0.5 * (p[0].0 + p[1].0);
        let (e, dt) = (0.5 * (p[0].1 + p[1].1) - mean, p[1].0 - p[0].0);
        a += e * (w * t).cos() * dt;
        b += e * (w * t).sin() * dt;
        total += dt;
    }
    2.0 * (a * a + b * b).sqrt() / total
}

/// Wave height and period of `series` (time, elevation) over whole
/// periods of the paddle: twice the amplitude of the elevation's
/// component at the paddle's frequency (a fit the particles' noise does
/// not inflate as crest-to-trough would), and the period of the strongest
/// component within 10% of it.
fn waves(series: &[(f64, f64)], period: f64) -> (f64, f64) {
    let t0 = series[0].0;
    let whole = ((series.last().unwrap().0 - t0) / period).floor() * period;
    let s: Vec<(f64, f64)> = series
        .iter()
        .copied()
        .filter(|p| p.0 - t0 < whole)
        .collect();
    let mean = s.iter().map(|p| p.1).sum::<f64>() / s.len() as f64;
    let w = 2.0 * std::f64::consts::PI / period;
    let peak = (-1000..=1000)
        .map(|i| w * (1.0 + 1e-4 * i as f64))
        .max_by(|a, b| amplitude(&s, mean, *a).total_cmp(&amplitude(&s, mean, *b)))
        .unwrap();
    (
        2.0 * amplitude(&s, mean, w),
        2.0 * std::f64::consts::PI / peak,
    )
}

#[test]
fn a_piston_paddle_makes_the_waves_of_linear_wavemaker_theory() {
    let (sc, period, want_h) = piston("cpu");
    let (mut w, _) = world(&sc);
    let mut series = Vec::new();
    run_to(&mut w, &sc, 3.2, |_| {});
    run_to(&mut w, &sc, 7.2, |w| series.push((w.time(), gauge(w, &sc))));
    let (h, t) = waves(&series, period);
    println!(
        "piston, kd = 1: wave height {h:.4} m against {want_h:.4} m ({:+.1}%), period {t:.4} s against {period:.4} s ({:+.2}%)",
        100.0 * (h / want_h - 1.0),
        100.0 * (t / period - 1.0)
    );
    assert!(
        (h / want_h - 1.0).abs() <= 0.10,
        "wave height {h} vs {want_h}"
    );
    assert!((t / period - 1.0).abs() <= 0.02, "period {t} vs {period}");
}

#[path = "common/gpu.rs"]
mod shared_gpu;

/// The piston on both engines (lavapipe here: minutes, so run by hand with
/// `cargo test --test motion -- --ignored`): the waves at x = 1 m over
/// 1.5-3.2 s, their heights within 1% of each other.
#[test]
#[ignore]
fn the_piston_makes_the_same_waves_on_both_engines() {
    let (sc, period, _) = piston("gpu");
    let dir = Path::new(".");
    let solids = collision::build(&sc, dir).unwrap();
    let motion = || {
        let base = collision::build_at(&sc, dir, 0.0).unwrap();
        Motion::build(&sc, dir, base).unwrap().unwrap()
    };
    let near = |p: &flip::frame::PointFrame| {
        let n = p
            .positions
            .iter()
            .filter(|x| (x[0] as f64 - 1.0).abs() < 0.05)
            .count() as f64;
        n * sc.particle_volume() / (0.1 * 0.05)
    };
    let mut n = NativeWorld::new(&sc, &solids).unwrap();
    n.set_motion(motion());
    let mut g = flip::sim::FlipWorld::new(shared_gpu::gpu(), &sc, &solids).unwrap();
    g.set_motion(motion());
    let (mut sn, mut sg) = (Vec::new(), Vec::new());
    run_to(&mut n, &sc, 1.5, |_| {});
    run_to(&mut n, &sc, 3.2, |w| {
        sn.push((w.time(), near(&w.read_particles().unwrap())))
    });
    run_to(&mut g, &sc, 1.5, |_| {});
    run_to(&mut g, &sc, 3.2, |w| {
        sg.push((w.time(), near(&w.read_particles().unwrap())))
    });
    let (hn, tn) = waves(&sn, period);
    let (hg, tg) = waves(&sg, period);
    println!(
        "piston at x = 1 m: native H {hn:.5} m T {tn:.4} s; WGSL H {hg:.5} m T {tg:.4} s ({:+.2}% in height)",
        100.0 * (hg / hn - 1.0)
    );
    assert!(
        (hg / hn - 1.0).abs() <= 0.01,
        "heights {hg} (WGSL) vs {hn} (native)"
    );
}

#[path = "common/shapes.rs"]
mod shapes;

/// A sphere of radius 0.08 m (an STL, so the body-frame distance field)
/// diving through a tank 0.3 m deep at 5 m/s: from the air above the left
/// end (centre at x 0.12, z 0.40) down to z 0.15 at mid-tank and back up
/// into the air above the right end (x 0.88), 0.455 m each way in 0.091 s;
/// then held there.
fn fast_sphere(dir: &Path) -> Scene {
    let tris = shapes::icosphere([0.12, 0.125, 0.40], 0.08, 3);
    std::fs::write(
        dir.join("sphere.stl"),
        flip::collision::stl::to_binary_stl(&tris),
    )
    .unwrap();
    let json = r#"{
      "domain": { "min": [0,0,0], "max": [1,0.25,0.5], "cell_size": 0.03125 },
      "fluid": [ { "box": { "min": [0,0,0], "max": [1,0.25,0.3] } } ],
      "obstacles": [ { "stl": "sphere.stl",
                       "motion": [[0,[0,0,0],[0,0,0]], [0.091,[0.38,0,-0.25],[0,0,0]],
                                  [0.182,[0.76,0,0],[0,0,0]]] } ],
      "output": { "fps": 50, "frames": 25 }
    }"#;
    let path = dir.join("sphere.json");
    let s = Scene::parse(json, &path).unwrap();
    s.validate(&path).unwrap();
    s
}

#[test]
fn a_fast_sphere_carries_no_water_keeps_the_volume_and_the_energy_balance() {
    let t = tempfile::tempdir().unwrap();
    let sc = fast_sphere(t.path());
    let dir = t.path();
    let h = sc.domain.cell_size;
    let solids = collision::build(&sc, dir).unwrap();
    let mut w = NativeWorld::new(&sc, &solids).unwrap();
    let base = collision::build_at(&sc, dir, 0.0).unwrap();
    w.set_motion(Motion::build(&sc, dir, base).unwrap().unwrap());
    let phys = &sc.physics;
    let mass = flip::metrics::particle_mass(h, phys.particles_per_cell, phys.density);
    let energy = |w: &NativeWorld| {
        let p = w.read_particles().unwrap();
        let e = flip::metrics::energy(&p.positions, &p.velocities, mass, phys.gravity);
        e.kinetic + e.potential
    };
    let e0 = energy(&w);
    let v0 = liquid_volume(&w, &sc);
    // The deepest particle inside the sphere, metres below its surface.
    let inside = |w: &NativeWorld| {
        let c = w.obstacle_poses()[0].1.apply([0.12, 0.125, 0.40]);
        let p = w.read_particles().unwrap();
        p.positions
            .iter()
            .map(|x| {
                let d: f64 = (0..3).map(|a| (x[a] as f64 - c[a]).powi(2)).sum();
                0.08 - d.sqrt()
            })
            .fold(0.0, f64::max)
    };
    let (mut carried, mut worst_gain) = (0.0f64, f64::NEG_INFINITY);
    for k in 1..=25 {
        run_to(&mut w, &sc, k as f64 * 0.02, |w| {
            carried = carried.max(inside(w))
        });
        let gain = energy(&w) - e0 - w.solid_work();
        worst_gain = worst_gain.max(gain);
    }
    let dv = liquid_volume(&w, &sc) / v0 - 1.0;
    println!(
        "sphere at 5 m/s: deepest particle inside it {:.3} h; volume {:+.3}%; work {:.3} J, E(0) {e0:.3} J, worst E(t) - E(0) - work {worst_gain:+.4} J ({:+.3}% of E(0))",
        carried / h,
        100.0 * dv,
        w.solid_work(),
        100.0 * worst_gain / e0
    );
    assert!(
        carried <= 0.25 * h,
        "a particle {:.3} h inside the sphere",
        carried / h
    );
    assert!(dv.abs() <= 0.01, "volume changed {:.3}%", 100.0 * dv);
    assert!(
        worst_gain <= 0.01 * e0,
        "energy gained beyond the solid's work: {worst_gain} J"
    );
}

/// Motion the engine cannot follow is refused, naming the field (or the
/// motion file and its sample).
#[test]
fn bad_motion_is_refused_naming_the_field() {
    let base = |obstacle: &str| {
        format!(
            r#"{{ "domain": {{ "min": [0,0,0], "max": [1,1,1], "cell_size": 0.125 }},
                 "fluid": [ {{ "box": {{ "min": [0,0,0], "max": [0.5,1,0.5] }} }} ],
                 "obstacles": [ {obstacle} ] }}"#
        )
    };
    let cases = [
        (
            r#"{ "box": { "min": [0.6,0,0], "max": [0.8,1,0.5] }, "motion": [[1,[0,0,0],[0,0,0]], [1,[0,0,0.1],[0,0,0]]] }"#,
            "obstacles[0].motion[1]",
            "times must increase",
        ),
        (
            r#"{ "box": { "min": [0.6,0,0], "max": [0.8,1,0.5] }, "motion": [[0,[0,0,0],[0,0,0]]], "remove_at": 1 }"#,
            "obstacles[0].remove_at",
            "not removed",
        ),
        (
            r#"{ "box": { "min": [0.6,0,0], "max": [0.8,1,0.5] }, "motion": [[0,[0,0,0],[0,0,0]]], "motion_file": "m.json" }"#,
            "obstacles[0]",
            "not both",
        ),
        (
            r#"{ "box": { "min": [0.6,0,0], "max": [0.8,1,0.5] }, "motion": [[0,[0,0,0],[0,0,1e999]]] }"#,
            "obstacles[0]",
            "",
        ),
    ];
    for (ob, field, what) in cases {
        let text = base(ob);
        let err = match Scene::parse(&text, Path::new("m.json"))
            .and_then(|s| s.validate(Path::new("m.json")).map(|_| s))
        {
            Ok(_) => panic!("accepted: {ob}"),
            Err(e) => e.to_string(),
        };
        assert!(err.contains(field) && err.contains(what), "{field}: {err}");
    }
    // A motion file whose matrix scales: the file and the sample named.
    let t = tempfile::tempdir().unwrap();
    std::fs::write(
        t.path().join("moves.json"),
        r#"{ "samples": [ { "time": 0, "matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]] },
                          { "time": 1, "matrix": [[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]] } ] }"#,
    )
    .unwrap();
    let path = t.path().join("scene.json");
    let text =
        base(r#"{ "box": { "min": [0.6,0,0], "max": [0.8,1,0.5] }, "motion_file": "moves.json" }"#);
    let sc = Scene::parse(&text, &path).unwrap();
    let err = match flip::bake::Prepared::new(sc, &path) {
        Ok(_) => panic!("a scaling matrix was accepted"),
        Err(e) => e.to_string(),
    };
    assert!(
        err.contains("moves.json") && err.contains("samples[1]") && err.contains("not rigid"),
        "{err}"
    );
}

/// A box given in its own frame (round the origin, outside the domain) and
/// placed by a motion file, as the add-on writes a moving cube: it is where
/// the matrices put it, at t = 0 and later.
#[test]
fn a_box_in_its_own_frame_is_placed_by_its_motion_file() {
    let t = tempfile::tempdir().unwrap();
    std::fs::write(
        t.path().join("cube_motion.json"),
        r#"{ "samples": [ { "time": 0, "matrix": [[1,0,0,0.5],[0,1,0,0.125],[0,0,1,0.3],[0,0,0,1]] },
                          { "time": 1, "matrix": [[1,0,0,0.7],[0,1,0,0.125],[0,0,1,0.3],[0,0,0,1]] } ] }"#,
    )
    .unwrap();
    let json = r#"{ "domain": { "min": [0,0,0], "max": [1,0.25,0.5], "cell_size": 0.03125 },
      "fluid": [ { "box": { "min": [0,0,0], "max": [1,0.25,0.1] } } ],
      "obstacles": [ { "box": { "min": [-0.1,-0.125,-0.05], "max": [0.1,0.125,0.05] },
                       "motion_file": "cube_motion.json" } ] }"#;
    let path = t.path().join("scene.json");
    let sc = Scene::parse(json, &path).unwrap();
    sc.validate(&path).unwrap();
    let solids = collision::build(&sc, t.path()).unwrap();
    let g = solids.grid;
    let solid_at = |f: &flip::collision::SolidField, x: [f64; 3]| {
        let c = x.map(|v| (v / g.cell_size) as u32);
        f.solid[g.index(c[0], c[1], c[2])] != 0
    };
    assert!(solid_at(&solids, [0.5, 0.1, 0.3]) && !solid_at(&solids, [0.7, 0.1, 0.3]));
    let base = collision::build_at(&sc, t.path(), 0.0).unwrap();
    let m = Motion::build(&sc, t.path(), base).unwrap().unwrap();
    let later = m.at(1.0, 0.01).field;
    assert!(solid_at(&later, [0.75, 0.1, 0.3]) && !solid_at(&later, [0.5, 0.1, 0.3]));
    let solid_cells = later.solid.iter().filter(|&&s| s != 0).count();
    // 0.2 x 0.25 x 0.1 m: 6.4 x 8 x 3.2 cells of 1/32 m.
    assert!(
        (140..=200).contains(&solid_cells),
        "{solid_cells} solid cells"
    );
}

/// The cut cells' density factors, recomputed in the movers' bands only,
/// are the whole grid's to the bit (a box half in the water, a sphere
/// under it).
#[test]
fn the_band_density_factors_are_the_whole_grids() {
    let t = tempfile::tempdir().unwrap();
    for sc in [scene(PUSHED), fast_sphere(t.path())] {
        let dir = if sc.obstacles[0].stl.is_some() {
            t.path()
        } else {
            Path::new(".")
        };
        let base = collision::build_at(&sc, dir, 0.0).unwrap();
        let m = Motion::build(&sc, dir, base).unwrap().unwrap();
        for time in [0.05, 0.09, 1.5] {
            let f = m.at(time, 0.01).field;
            let whole =
                collision::cut::density_scale(&f, &f.closed(), sc.physics.particles_per_cell);
            assert!(whole.iter().any(|&v| v != 1.0), "no cut cell at {time} s");
            let same = f
                .density_scale
                .iter()
                .zip(&whole)
                .all(|(a, b)| a.to_bits() == b.to_bits());
            assert!(
                same,
                "band factors differ from the whole grid's at {time} s"
            );
        }
    }
}
