//! The solver judged against physics (issue: water that obeys physics), on
//! the real GPU path (lavapipe here): energy may only fall in a closed tank,
//! volume may neither shrink nor swell, free slip is free slip on obstacles,
//! no particle jumps a thin wall, fixed-point overflow is named, a block
//! slides down a frictionless incline at g sin(theta) (cut cells), and the
//! surge front of a laboratory dam break (Martin & Moyce 1952).

#[path = "common/shapes.rs"]
mod shapes;
#[path = "common/bake.rs"]
mod shared_bake;
#[path = "common/gpu.rs"]
mod shared_gpu;

use flip::cache::{Cache, PointFrame};
use shared_bake::{bake_to, try_bake};
use shared_gpu::gpu;
use std::path::Path;

const G: f64 = 9.81;

/// Front of a surge: the x below which all but `stray` particles lie (a few
/// droplets thrown ahead are not the front).
fn front(f: &PointFrame, stray: usize) -> f64 {
    let mut x: Vec<f64> = f.positions.iter().map(|p| p[0] as f64).collect();
    x.sort_by(|a, b| b.total_cmp(a));
    x[stray.min(x.len() - 1)]
}

#[test]
fn dam_break_never_gains_energy_and_keeps_its_volume() {
    let gpu = gpu();
    let dir = tempfile::tempdir().unwrap();
    // The 2 x 1 x 1 m dam break as a 2 x 0.25 x 1 m slab, cell 1/16 m, 2 s.
    let cache = bake_to(
        gpu,
        r#"{ "domain": { "min": [0,0,0], "max": [2,0.25,1], "cell_size": 0.0625 },
             "fluid": [ { "box": { "min": [0,0,0], "max": [0.5,0.25,0.5] } } ],
             "output": { "fps": 30, "frames": 61 } }"#,
        dir.path(),
    );
    let m = &cache.manifest;
    let f0 = &m.frames[0];
    let e0 = f0.kinetic_energy + f0.potential_energy;
    // 1000 kg/m^3 * 0.0625 m^3 of water: PE = m g z_centroid.
    let mass = 1000.0 * 0.5 * 0.25 * 0.5;
    assert!((f0.potential_energy - mass * G * 0.25).abs() < 0.01 * f0.potential_energy);
    // What a collapse can release: E(0) minus the PE of the water lying flat.
    let releasable = e0 - mass * G * 0.5 * (0.5 * 0.5 / 2.0);
    let v0 = f0.fluid_volume;
    let (mut max_gain, mut ke_peak, mut vmin, mut vmax) = (f64::MIN, 0f64, f64::MAX, f64::MIN);
    for f in &m.frames {
        max_gain = max_gain.max(f.kinetic_energy + f.potential_energy - e0);
        ke_peak = ke_peak.max(f.kinetic_energy);
        vmin = vmin.min(f.fluid_volume / v0 - 1.0);
        vmax = vmax.max(f.fluid_volume / v0 - 1.0);
    }
    println!(
        "dam break 1/16 m: max E(t)-E(0) = {:+.2}% of {releasable:.1} J, KE peak {ke_peak:.1} J, volume {:+.2}% .. {:+.2}%",
        100.0 * max_gain / releasable,
        100.0 * vmin,
        100.0 * vmax
    );
    assert!(
        max_gain <= 0.01 * releasable,
        "the solver added {max_gain:.2} J ({:.1}% of the releasable {releasable:.1} J)",
        100.0 * max_gain / releasable
    );
    assert!(
        ke_peak > 0.3 * releasable,
        "the column never collapsed (KE peak {ke_peak} J)"
    );
    // 1/16 m is coarse (the final layer is two cells deep): +-4% here, +-1%
    // is the target at 1/32 and 1/64 m (benchmarks, docs/method.md).
    assert!(
        vmin > -0.04 && vmax < 0.04,
        "volume {vmin:+.3} .. {vmax:+.3}"
    );
}

#[test]
fn front_on_an_obstacle_floor_keeps_pace_with_the_domain_floor() {
    let gpu = gpu();
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let h = 0.03125;
    let on_domain = bake_to(
        gpu,
        r#"{ "domain": { "min": [0,0,0], "max": [1,0.125,0.375], "cell_size": 0.03125 },
             "fluid": [ { "box": { "min": [0,0,0], "max": [0.25,0.125,0.25] } } ],
             "output": { "fps": 30, "frames": 10 } }"#,
        a.path(),
    );
    // Same tank 0.125 m deeper, with a box obstacle filling that slab.
    let on_box = bake_to(
        gpu,
        r#"{ "domain": { "min": [0,0,-0.125], "max": [1,0.125,0.375], "cell_size": 0.03125 },
             "fluid": [ { "box": { "min": [0,0,0], "max": [0.25,0.125,0.25] } } ],
             "obstacles": [ { "box": { "min": [-1,-1,-1], "max": [2,1,0] } } ],
             "output": { "fps": 30, "frames": 10 } }"#,
        b.path(),
    );
    for frame in [4, 7, 10] {
        let fa = front(&on_domain.points(frame).unwrap(), 2);
        let fb = front(&on_box.points(frame).unwrap(), 2);
        println!("frame {frame}: front {fa:.4} m on the domain floor, {fb:.4} m on the box");
        assert!(
            (fa - fb).abs() <= h,
            "frame {frame}: front {fb} m on the obstacle vs {fa} m on the domain floor"
        );
    }
}

#[test]
fn a_fast_jet_never_crosses_a_one_cell_wall() {
    let gpu = gpu();
    let dir = tempfile::tempdir().unwrap();
    let h = 0.03125;
    // A 20 m/s jet at a wall one cell thick, cfl 2 so a substep spans 2 cells.
    let cache = bake_to(
        gpu,
        r#"{ "domain": { "min": [0,0,0], "max": [1,0.125,0.5], "cell_size": 0.03125 },
             "fluid": [ { "box": { "min": [0.0625,0,0.125], "max": [0.25,0.125,0.25] },
                          "velocity": [20, 0, 0] } ],
             "obstacles": [ { "box": { "min": [0.5,0,0], "max": [0.53125,0.125,0.5] } } ],
             "physics": { "cfl": 2.0 },
             "output": { "fps": 60, "frames": 8 } }"#,
        dir.path(),
    );
    let mut reached = false;
    for e in &cache.manifest.frames {
        for p in &cache.points(e.frame).unwrap().positions {
            assert!(
                p[0] < 0.5,
                "frame {}: particle {p:?} beyond the wall",
                e.frame
            );
            reached |= p[0] > 0.5 - 2.0 * h;
        }
    }
    assert!(reached, "the jet never reached the wall");
}

#[test]
fn a_particle_faster_than_the_fixed_point_takes_is_an_error_that_says_so() {
    let gpu = gpu();
    let dir = tempfile::tempdir().unwrap();
    let err = try_bake(
        gpu,
        r#"{ "domain": { "min": [0,0,0], "max": [0.5,0.25,0.5], "cell_size": 0.0625 },
             "fluid": [ { "box": { "min": [0,0,0], "max": [0.125,0.25,0.125] }, "velocity": [1500, 0, 0] } ],
             "physics": { "max_substeps": 100000 },
             "output": { "fps": 30, "frames": 3 } }"#,
        dir.path(),
    )
    .map(|_| ())
    .expect_err("a 1500 m/s block must not bake silently");
    let msg = err.to_string();
    assert!(msg.contains("1000 m/s"), "{msg}");
    // The frame before the failure is on disk and valid.
    let cache = Cache::open(dir.path()).unwrap();
    assert_eq!(cache.manifest.frames.len(), 1);
}

/// Surge front of Martin & Moyce's (1952) two-dimensional collapse, n^2 = 2
/// (height twice the width a), against their measurements
/// (tests/data/martin_moyce_1952.csv, T = t sqrt(2g/a), Z = x/a).
#[test]
fn surge_front_follows_martin_and_moyce() {
    let gpu = gpu();
    let dir = tempfile::tempdir().unwrap();
    let a = 0.25;
    let fps = 60.0;
    let cache = bake_to(
        gpu,
        r#"{ "domain": { "min": [0,0,0], "max": [2.25,0.125,0.625], "cell_size": 0.03125 },
             "fluid": [ { "box": { "min": [0,0,0], "max": [0.25,0.125,0.5] } } ],
             "output": { "fps": 60, "frames": 37 } }"#,
        dir.path(),
    );
    let data = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/martin_moyce_1952.csv"),
    )
    .unwrap();
    let scale = (2.0 * G / a).sqrt();
    let (mut worst, mut sum, mut n) = (0f64, 0f64, 0);
    // (T, measured Z, simulated Z), dimensionless.
    let mut points: Vec<(f64, f64, f64)> = Vec::new();
    for line in data
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with('T'))
    {
        let mut it = line.split(',').map(|s| s.trim().parse::<f64>().unwrap());
        let (tt, z) = (it.next().unwrap(), it.next().unwrap());
        let t = tt / scale;
        if z * a > 2.0 {
            continue;
        }
        // The front at the measurement's time, linear between two frames.
        let k = (t * fps).floor() as u32 + 1;
        let (Some(e0), Some(e1)) = (cache.manifest.frame(k), cache.manifest.frame(k + 1)) else {
            continue;
        };
        let x0 = front(&cache.points(k).unwrap(), 4);
        let x1 = front(&cache.points(k + 1).unwrap(), 4);
        let s = (t - e0.time) / (e1.time - e0.time);
        let sim = (x0 + s * (x1 - x0)) / a;
        let err = (sim - z) / z;
        println!(
            "T {tt:.3} (t {t:.3} s): Z measured {z:.3}, simulated {sim:.3} ({:+.1}%)",
            100.0 * err
        );
        worst = worst.max(err.abs());
        sum += err.abs();
        n += 1;
        points.push((tt, z, sim));
    }
    assert!(n >= 6, "only {n} measurements compared");
    // The shape: the front leads the measurement at every point (the
    // experiment's gate took time to lift; a solver that lags is wrong
    // otherwise), and once the surge is under way (T >= 3) it runs at the
    // measured speed: least-squares slopes dZ/dT within 5% (measured
    // -2.5%), whatever the offset the start left. (A bed of Manning n =
    // 0.03 slows the front until it lags at T = 4.4 and 5.1: these checks
    // fail, while the mean error alone improves to about 6.5% and passes.)
    assert!(
        points.iter().all(|p| p.2 > p.1),
        "the front lags the measurement somewhere: {points:?}"
    );
    let slope = |pick: fn(&(f64, f64, f64)) -> f64| {
        let late: Vec<&(f64, f64, f64)> = points.iter().filter(|p| p.0 >= 3.0).collect();
        let m = late.len() as f64;
        let (tx, zy) = (
            late.iter().map(|p| p.0).sum::<f64>() / m,
            late.iter().map(|p| pick(p)).sum::<f64>() / m,
        );
        let num: f64 = late.iter().map(|p| (p.0 - tx) * (pick(p) - zy)).sum();
        let den: f64 = late.iter().map(|p| (p.0 - tx).powi(2)).sum();
        num / den
    };
    let (measured, simulated) = (slope(|p| p.1), slope(|p| p.2));
    println!(
        "late front speed dZ/dT: measured {measured:.3}, simulated {simulated:.3} ({:+.1}%)",
        100.0 * (simulated / measured - 1.0)
    );
    assert!(
        (simulated / measured - 1.0).abs() <= 0.05,
        "late front speed {simulated} vs {measured}"
    );
    println!(
        "Martin & Moyce n^2=2: mean |error| {:.1}%, worst {:.1}% over {n} points",
        100.0 * sum / n as f64,
        100.0 * worst
    );
    // Free-slip FLIP runs ahead of the measured front at first (the gate of
    // the experiment took time to lift, the tank floor has friction): the
    // figure is reported in docs/method.md; 15% catches a solver that is
    // really wrong (the old velocity-kicking density correction: 17.5%).
    assert!(
        sum / n as f64 <= 0.15,
        "mean front error {:.1}%",
        100.0 * sum / n as f64
    );
}

#[test]
fn a_block_slides_down_a_frictionless_30_degree_incline_at_g_sin_theta() {
    // Only gravity and the incline's normal force act on the water (free
    // slip, no air pressure), so its centroid moves along the slope at
    // g sin(theta) however the block deforms, until it reaches the bottom.
    // The voxel staircase before cut cells read 0.76 g sin(theta) here: the
    // figure sees the solid boundary's error (docs/method.md).
    let gpu = gpu();
    let dir = tempfile::tempdir().unwrap();
    let theta = 30f64.to_radians();
    let z0 = 1.25;
    let ground = |x: f64, _y: f64| z0 - x * theta.tan();
    let tris = shapes::heightfield(ground, [-0.1, 2.1], [-0.1, 0.35], 1, 1);
    let stl = dir.path().join("incline.stl");
    std::fs::write(&stl, flip::collision::stl::to_binary_stl(&tris)).unwrap();
    let json = format!(
        r#"{{ "domain": {{ "min": [0,0,0], "max": [2,0.25,1.5], "cell_size": 0.03125 }},
             "fluid": [ {{ "box": {{ "min": [0.25,0,0], "max": [0.65,0.25,{top}] }} }} ],
             "obstacles": [ {{ "stl": {stl:?}, "fill": "below" }} ],
             "output": {{ "fps": 30, "frames": 16 }} }}"#,
        top = ground(0.25, 0.0) + 0.1,
        stl = stl.to_str().unwrap(),
    );
    let out = dir.path().join("cache");
    let cache = bake_to(gpu, &json, &out);
    let along = |f: &PointFrame| {
        let n = f.positions.len() as f64;
        f.positions
            .iter()
            .map(|p| p[0] as f64 * theta.cos() - p[2] as f64 * theta.sin())
            .sum::<f64>()
            / n
    };
    let s0 = along(&cache.points(1).unwrap());
    // Least squares of s - s0 = a q over the frames before the front
    // reaches the foot of the slope (x = 1.9 m), q = (t^2 + sum dt^2) / 2:
    // the advection (symplectic Euler, tests/engine.rs) moves a body under
    // a constant force a sum(dt^2) / 2 ahead of a t^2 / 2. Each frame's
    // substeps are taken as even (frame length / substeps); the frame's
    // last two are in fact halves of what is left, so sum dt^2 is a
    // little more than this.
    let (mut num, mut den, mut frames) = (0.0, 0.0, 0);
    let mut sum_dt2 = 0.0;
    for (k, e) in cache.manifest.frames.iter().enumerate().skip(1) {
        let f = cache.points(k as u32 + 1).unwrap();
        if f.positions.iter().any(|p| p[0] > 1.9) {
            break;
        }
        let span = e.time - cache.manifest.frames[k - 1].time;
        sum_dt2 += span * span / e.substeps.max(1) as f64;
        let q = (e.time * e.time + sum_dt2) / 2.0;
        let s = along(&f) - s0;
        println!(
            "t {:.3} s: centroid moved {s:.4} m along the slope, g sin(theta) t^2/2 = {:.4} m",
            e.time,
            G * theta.sin() * q
        );
        num += s * q;
        den += q * q;
        frames += 1;
    }
    assert!(
        frames >= 8,
        "the front reached the bottom after {frames} frames"
    );
    let a = num / den;
    let ratio = a / (G * theta.sin());
    println!("incline 30 deg, 1/32 m: centroid acceleration {a:.3} m/s^2 = {ratio:.4} g sin(theta) over {frames} frames");
    assert!(
        (ratio - 1.0).abs() <= 0.02,
        "centroid acceleration {a:.3} m/s^2 is {ratio:.3} of g sin(theta)"
    );
}

#[test]
#[ignore = "open (issue 11): 0.42 m/s measured at the shoreline (the flat tank of the same depth: 0.0001 m/s); docs/method.md"]
fn water_at_rest_over_a_30_degree_slope_stays_at_rest() {
    // A tank whose floor is a 30 degree STL slope, filled flat to 0.3 m: the
    // water must not move. Measured 0.42 m/s; filled to 0.3125 m (a cell
    // face) 0.08 m/s; 0.49 and 0.65 before the spray-skin rule.
    let gpu = gpu();
    let dir = tempfile::tempdir().unwrap();
    let theta = 30f64.to_radians();
    let ground = |x: f64, _y: f64| 0.3 - x * theta.tan();
    let tris = shapes::heightfield(ground, [-0.1, 0.6], [-0.1, 0.35], 1, 1);
    let stl = dir.path().join("slope.stl");
    std::fs::write(&stl, flip::collision::stl::to_binary_stl(&tris)).unwrap();
    let json = format!(
        r#"{{ "domain": {{ "min": [0,0,0], "max": [0.5,0.25,0.5], "cell_size": 0.03125 }},
             "fluid": [ {{ "box": {{ "min": [0,0,0], "max": [0.5,0.25,0.3] }} }} ],
             "obstacles": [ {{ "stl": {stl:?}, "fill": "below" }} ],
             "output": {{ "fps": 30, "frames": 31 }} }}"#,
        stl = stl.to_str().unwrap(),
    );
    let cache = bake_to(gpu, &json, &dir.path().join("cache"));
    let worst = cache
        .manifest
        .frames
        .iter()
        .map(|f| f.max_speed)
        .fold(0.0, f64::max);
    println!("water at rest over a 30 degree slope, 1 s: max speed {worst:.4} m/s");
    let limit = 0.02 * (G * 0.3).sqrt();
    assert!(worst < limit, "max speed {worst} m/s >= {limit}");
}

#[test]
fn a_tank_filled_to_a_row_of_cell_centres_stays_at_rest() {
    // The resting tank of tests/engine.rs, 0.30 m deep instead of 0.25: the
    // seeded surface lies on the centres of a row of cells, which read half
    // density. Measured 0.0001 m/s; 0.46 m/s before spray on the liquid's
    // skin followed the liquid, 0.19 before fluid cells needed
    // FLUID_MIN_DENSITY (common.wgsl). The bar is the issue's.
    //
    // The same tank with a pressure solve stopped at 1e-2 must move: this
    // figure is the one that sees the solver's tolerance (the dam break's
    // energy and volume read the same from 1e-5 to 0.5), so it is what the
    // default tolerance (1e-4) was chosen by: measured 0.00013 m/s at 1e-5
    // and 1e-4, 0.00024 at 1e-3, 0.0027 at 1e-2, 0.021 at 1e-1.
    let gpu = gpu();
    let dir = tempfile::tempdir().unwrap();
    let worst = |pressure: &str, name: &str| {
        let cache = bake_to(
            gpu,
            &format!(
                r#"{{ "domain": {{ "min": [0,0,0], "max": [0.5,0.25,0.5], "cell_size": 0.03125 }},
                     "fluid": [ {{ "box": {{ "min": [0,0,0], "max": [0.5,0.25,0.3] }} }} ],
                     {pressure}
                     "output": {{ "fps": 30, "frames": 31 }} }}"#
            ),
            &dir.path().join(name),
        );
        cache
            .manifest
            .frames
            .iter()
            .map(|f| f.max_speed)
            .fold(0.0, f64::max)
    };
    let at_default = worst("", "default");
    let loose = worst(r#""pressure": { "tolerance": 1e-2 },"#, "loose");
    println!(
        "tank filled to a row of cell centres, 1 s: max speed {at_default:.5} m/s (pressure tolerance 1e-2: {loose:.5})"
    );
    assert!(at_default <= 1e-3, "max speed {at_default} m/s > 1e-3");
    assert!(
        loose > 5.0 * at_default,
        "a solve stopped at 1e-2 should stir the tank ({loose} vs {at_default} m/s): the figure does not see the solver"
    );
}

/// The liquid under z = f(x) over [0, lx] x [0, ly], down to z = 0, as a
/// closed mesh (faces out): the height field on top, a flat bottom, four
/// sides following its edges.
fn liquid_under(f: impl Fn(f64) -> f64, lx: f64, ly: f64, n: usize) -> Vec<shapes::Triangle> {
    let x = |i: usize| lx * i as f64 / n as f64;
    let mut t = shapes::heightfield(|xx, _| f(xx), [0.0, lx], [0.0, ly], n, 1);
    t.push([[0.0, 0.0, 0.0], [lx, ly, 0.0], [lx, 0.0, 0.0]]);
    t.push([[0.0, 0.0, 0.0], [0.0, ly, 0.0], [lx, ly, 0.0]]);
    for i in 0..n {
        let (a, b) = (x(i), x(i + 1));
        // y = 0 side (faces -y) and y = ly side (faces +y).
        t.push([[a, 0.0, 0.0], [b, 0.0, 0.0], [b, 0.0, f(b)]]);
        t.push([[a, 0.0, 0.0], [b, 0.0, f(b)], [a, 0.0, f(a)]]);
        t.push([[a, ly, 0.0], [b, ly, f(b)], [b, ly, 0.0]]);
        t.push([[a, ly, 0.0], [a, ly, f(a)], [b, ly, f(b)]]);
    }
    // x = 0 side (faces -x) and x = lx side (faces +x).
    t.push([[0.0, 0.0, 0.0], [0.0, ly, f(0.0)], [0.0, ly, 0.0]]);
    t.push([[0.0, 0.0, 0.0], [0.0, 0.0, f(0.0)], [0.0, ly, f(0.0)]]);
    t.push([[lx, 0.0, 0.0], [lx, ly, 0.0], [lx, ly, f(lx)]]);
    t.push([[lx, 0.0, 0.0], [lx, ly, f(lx)], [lx, 0.0, f(lx)]]);
    t
}

/// The first standing wave of a closed tank, L = 1 m long, water d = 0.3 m
/// deep (1/32 m cells), released from a cosine surface of amplitude 0.03 m,
/// baked for 3 s at 60 fps: per frame (time, the share of the particles in
/// the left half minus the right's, kinetic + potential energy).
fn slosh() -> Vec<(f64, f64, f64)> {
    let dir = tempfile::tempdir().unwrap();
    let (l, d, a) = (1.0f64, 0.3f64, 0.03f64);
    let k = std::f64::consts::PI / l;
    let tris = liquid_under(|x| d + a * (k * x).cos(), l, 0.0625, 64);
    std::fs::write(
        dir.path().join("wave.stl"),
        flip::collision::stl::to_binary_stl(&tris),
    )
    .unwrap();
    let json = r#"{ "domain": { "min": [0,0,0], "max": [1,0.0625,0.5], "cell_size": 0.03125 },
         "fluid": [ { "stl": "wave.stl" } ],
         "pressure": { "backend": "cpu" },
         "output": { "fps": 60, "frames": 181, "checkpoint_every": 0 } }"#;
    let path = dir.path().join("scene.json");
    std::fs::write(&path, json).unwrap();
    let prep = flip::bake::prepare(&path).unwrap();
    let out = dir.path().join("out");
    let opts = flip::bake::BakeOptions {
        out: out.clone(),
        force: true,
        ..Default::default()
    };
    let stop = std::sync::atomic::AtomicBool::new(false);
    flip::bake::bake(gpu(), &prep, &opts, &stop, |_| {}).unwrap();
    let c = Cache::open(&out).unwrap();
    c.manifest
        .frames
        .iter()
        .map(|f| {
            let p = c.points(f.frame).unwrap();
            let left = p
                .positions
                .iter()
                .filter(|x| (x[0] as f64) < 0.5 * l)
                .count();
            let s = (2.0 * left as f64 - p.len() as f64) / p.len() as f64;
            (f.time, s, f.kinetic_energy + f.potential_energy)
        })
        .collect()
}

/// Sloshing (issue 28): the tank of `slosh` swings with the linear theory's
/// period T = 2 pi / sqrt(g k tanh(k d)), k = pi / L (1.319 s), within 3%
/// (measured -0.12%), from the zero crossings of the left-right signal.
#[test]
fn a_tank_sloshes_with_the_linear_period() {
    let signal = slosh();
    let crossings: Vec<f64> = signal
        .windows(2)
        .filter(|w| (w[0].1 >= 0.0) != (w[1].1 >= 0.0))
        .map(|w| w[0].0 + (w[1].0 - w[0].0) * w[0].1 / (w[0].1 - w[1].1))
        .collect();
    let period = 2.0 * (crossings.last().unwrap() - crossings[0]) / (crossings.len() - 1) as f64;
    let k = std::f64::consts::PI;
    let exact = 2.0 * std::f64::consts::PI / (G * k * (k * 0.3).tanh()).sqrt();
    let peaks: Vec<f64> = crossings
        .windows(2)
        .map(|w| {
            signal
                .iter()
                .filter(|s| s.0 > w[0] && s.0 < w[1])
                .map(|s| s.1.abs())
                .fold(0.0, f64::max)
        })
        .collect();
    println!(
        "sloshing: crossings {crossings:.3?}, period {period:.4} s vs linear theory {exact:.4} s ({:+.2}%); |signal| peaks {peaks:.4?}",
        100.0 * (period / exact - 1.0)
    );
    assert!(crossings.len() >= 4, "{crossings:?}");
    assert!(
        (period / exact - 1.0).abs() < 0.03,
        "period {period} vs {exact}"
    );
}

/// Energy in the sloshing tank may only fall (a closed tank, no moving
/// solid). The advection moves particles through the substep's projected
/// end field (symplectic Euler): its kinetic plus potential energy is not
/// conserved step by step but oscillates about a conserved nearby value by
/// O(w dt) of the wave's energy (w dt is about 0.1 here), so the bound is
/// on that excursion (5% of the wave's energy; measured 3.1%, at 0.4 s)
/// and on the trend: the mean over the last period below the first's.
/// The trapezoid (start + end) / 2, the scheme this replaced, gained
/// 0.087 J, 63% of the wave's energy, over the same 3 s.
#[test]
fn a_sloshing_tank_never_gains_energy() {
    let signal = slosh();
    let e0 = signal[0].2;
    let gain = signal.iter().map(|s| s.2 - e0).fold(f64::MIN, f64::max);
    // The wave's energy: the potential the cosine surface releases when it
    // is flat, rho g W a^2 L / 4 (1000 * 9.81 * 0.0625 * 0.03^2 / 4 = 0.138 J).
    let wave = 1000.0 * G * 0.0625 * 0.03f64.powi(2) / 4.0;
    let k = std::f64::consts::PI;
    let period = 2.0 * std::f64::consts::PI / (G * k * (k * 0.3).tanh()).sqrt();
    let mean = |from: f64, to: f64| {
        let e: Vec<f64> = signal
            .iter()
            .filter(|s| s.0 >= from && s.0 < to)
            .map(|s| s.2)
            .collect();
        e.iter().sum::<f64>() / e.len() as f64
    };
    let end = signal.last().unwrap().0;
    let (first, last) = (mean(0.0, period), mean(end - period, end));
    let periods = (end - period) / period;
    println!(
        "sloshing: largest gain {gain:.4} J ({:.1}% of the wave's {wave:.4} J); mean energy over the first period {first:.4} J, the last {last:.4} J: {:.1}% of the wave's energy lost per period",
        100.0 * gain / wave,
        100.0 * (first - last) / wave / periods
    );
    assert!(gain < 0.05 * wave, "gained {gain} J of {wave} J");
    assert!(last < first, "the energy rose: {first} J -> {last} J");
}
