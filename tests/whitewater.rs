//! The whitewater (spray, foam, bubbles; `sim::passes::whitewater`) against
//! what it must do: a resting tank emits nothing, a dam break emits where
//! its front runs and hits the wall, spray without drag flies the
//! parabola, foam stays on the surface, bubbles rise and surface as foam,
//! `max_particles` holds, and the frames are the same at any thread count
//! and through `--resume` (the engines held together pass by pass is
//! tests/passes.rs's `whitewater_matches`).

#[path = "common/bake.rs"]
mod common;
#[path = "common/gpu.rs"]
mod shared_gpu;

use flip::cache::ply::read_diffuse;
use flip::cache::Cache;
use flip::frame::DiffuseFrame;
use flip::sim::contract::diffuse::{BUBBLE, FOAM, NO_ID, SPRAY};
use flip::sim::whitewater::Diffuse;
use flip::sim::NativeWorld;
use std::path::Path;

/// The dam break of samples/dam_break at 1/20 m (40 x 20 x 20 cells),
/// whitewater on with `extra` settings, `frames` frames at 30 fps.
fn dam_break(backend: &str, frames: u32, extra: &str) -> String {
    format!(
        r#"{{"domain": {{"min": [0,0,0], "max": [2,1,1], "cell_size": 0.05}},
            "fluid": [{{"box": {{"min": [0,0,0], "max": [0.5,1,0.5]}}}}],
            "pressure": {{"backend": "{backend}", "tolerance": 1e-4, "max_iterations": 300}},
            "output": {{"fps": 30, "frames": {frames}}},
            "whitewater": {{"enabled": true {extra}}}}}"#
    )
}

fn bake(json: &str, dir: &Path) -> Cache {
    common::bake_to(shared_gpu::gpu(), json, dir)
}

/// Every frame's whitewater, in frame order.
fn whitewater(c: &Cache) -> Vec<DiffuseFrame> {
    c.manifest
        .frames
        .iter()
        .map(|f| {
            let rel = f.extra["whitewater"].as_str().unwrap();
            read_diffuse(&c.dir.join(rel)).unwrap()
        })
        .collect()
}

#[test]
fn a_resting_tank_emits_nothing_for_two_seconds() {
    let json = r#"{"domain": {"min": [0,0,0], "max": [1,0.5,0.6], "cell_size": 0.05},
        "fluid": [{"box": {"min": [0,0,0], "max": [1,0.5,0.3]}}],
        "pressure": {"backend": "cpu"},
        "output": {"fps": 10, "frames": 21},
        "whitewater": {"enabled": true}}"#;
    let t = tempfile::tempdir().unwrap();
    let c = bake(json, t.path());
    let ww = whitewater(&c);
    assert_eq!(ww.len(), 21);
    for (i, f) in ww.iter().enumerate() {
        assert!(
            f.is_empty(),
            "frame {}: {} diffuse particles",
            i + 1,
            f.len()
        );
    }
    for f in &c.manifest.frames {
        assert_eq!(f.extra["whitewater_count"], serde_json::json!([0, 0, 0]));
    }
}

/// Emission per frame: the particles first seen in that frame (ids above
/// the last frame's largest), their count and mean x.
fn emission(ww: &[DiffuseFrame]) -> Vec<(usize, f64)> {
    let mut seen: Option<u32> = None;
    ww.iter()
        .map(|f| {
            let fresh: Vec<usize> = (0..f.len())
                .filter(|&i| seen.is_none_or(|s| f.ids[i] > s))
                .collect();
            if let Some(&m) = f.ids.iter().max() {
                seen = Some(seen.map_or(m, |s| s.max(m)));
            }
            let x = fresh.iter().map(|&i| f.positions[i][0] as f64).sum::<f64>()
                / fresh.len().max(1) as f64;
            (fresh.len(), x)
        })
        .collect()
}

#[test]
fn a_dam_break_emits_along_its_front_and_at_the_wall() {
    let t = tempfile::tempdir().unwrap();
    let c = bake(&dam_break("cpu", 31, ""), t.path());
    let ww = whitewater(&c);
    let e = emission(&ww);
    for (i, (n, x)) in e.iter().enumerate() {
        let f = &ww[i];
        let k = f.counts();
        println!(
            "frame {:2} t {:.3} s: {n:5} emitted, mean x {x:.3} m; alive spray {} foam {} bubble {}",
            i + 1,
            i as f64 / 30.0,
            k[0],
            k[1],
            k[2]
        );
    }
    // Ids rise along each file and are never given twice.
    for f in &ww {
        assert!(f.ids.windows(2).all(|w| w[0] < w[1]));
        assert!(f.ids.iter().all(|&id| id != NO_ID));
    }
    // Nothing at the start (the column has not moved yet).
    assert_eq!(e[0].0 + e[1].0, 0, "emission before the column moved");
    let total: usize = e.iter().map(|p| p.0).sum();
    assert!(total > 10_000, "only {total} emitted");
    // The emission's centroid follows the flow: the column's foot as it
    // collapses, the front's tip as it runs (it reaches the wall at x = 2 m
    // by t = 0.53 s), then the impact at the wall; it never moves back by
    // a cell before the impact.
    let arrival = 16; // frame 17, t = 0.533 s
    let upstream: Vec<f64> = e[..=arrival]
        .iter()
        .filter(|p| p.0 > 0)
        .map(|p| p.1)
        .collect();
    assert!(
        upstream.windows(2).all(|w| w[1] > w[0] - 0.05),
        "the emission does not follow the front: {upstream:?}"
    );
    assert!(
        upstream[0] < 0.8 && *upstream.last().unwrap() > 1.8,
        "{upstream:?}"
    );
    // The most emitting frame is after the impact, at the wall.
    let (peak, &(n, x)) = e.iter().enumerate().max_by_key(|(_, p)| p.0).unwrap();
    println!("peak: frame {} ({n} emitted, mean x {x:.3} m)", peak + 1);
    assert!(peak >= arrival, "peak emission at frame {}", peak + 1);
    assert!(x > 1.8, "peak emission at mean x {x:.3} m");
    // All three kinds are present once the wave has broken.
    let k = ww[30].counts();
    assert!(k.iter().all(|&n| n > 0), "kinds at frame 31: {k:?}");
}

/// A resting tank 0.3 m deep on a 1/20 m grid, for single diffuse
/// particles: `settings` are the whitewater's.
fn still_tank(settings: &str) -> (flip::scene::Scene, flip::collision::SolidField) {
    let json = format!(
        r#"{{"domain": {{"min": [0,0,0], "max": [4,0.5,4], "cell_size": 0.1}},
            "fluid": [{{"box": {{"min": [0,0,0], "max": [4,0.5,0.3]}}}}],
            "pressure": {{"backend": "cpu"}},
            "whitewater": {{"enabled": true {settings}}}}}"#
    );
    let scene = common::scene(&json);
    let solids = flip::collision::build(&scene, Path::new(".")).unwrap();
    (scene, solids)
}

fn particle(x: [f32; 3], v: [f32; 3], life: f32, key: u32) -> Diffuse {
    Diffuse {
        pos: [x[0], x[1], x[2], 0.0],
        vel: [v[0], v[1], v[2], life],
        tag: [0, key, NO_ID, FOAM],
    }
}

#[test]
fn spray_without_drag_flies_the_parabola_within_one_percent() {
    let (scene, solids) = still_tank(r#", "drag": 0"#);
    let mut w = NativeWorld::new(&scene, &solids).unwrap();
    let (x0, v0) = ([0.5f32, 0.25, 3.0], [3.0f32, 0.0, 2.0]);
    w.write_whitewater(&[particle(x0, v0, 10.0, 0)]).unwrap();
    let dt = 1.0 / 120.0;
    for _ in 0..60 {
        w.step(dt).unwrap();
    }
    let d = w.read_whitewater().unwrap().unwrap();
    let t = 60.0 * dt;
    let g = -9.81;
    let want = [
        x0[0] as f64 + v0[0] as f64 * t,
        x0[1] as f64,
        x0[2] as f64 + v0[2] as f64 * t + 0.5 * g * t * t,
    ];
    let travelled = ((want[0] - x0[0] as f64).powi(2) + (want[2] - x0[2] as f64).powi(2)).sqrt();
    let err = (0..3)
        .map(|a| (d[0].pos[a] as f64 - want[a]).powi(2))
        .sum::<f64>()
        .sqrt();
    println!(
        "spray after {t} s at {:?}, parabola {want:?}: off by {err:.2e} m of {travelled:.3} m",
        &d[0].pos[..3]
    );
    assert_eq!(d[0].kind(), SPRAY);
    assert!(err < 0.01 * travelled, "off by {err} m");
}

#[test]
fn spray_with_drag_tends_to_its_terminal_speed() {
    let (scene, solids) = still_tank(r#", "drag": 4"#);
    let mut w = NativeWorld::new(&scene, &solids).unwrap();
    w.write_whitewater(&[particle([2.0, 0.25, 3.9], [0.0, 0.0, 0.0], 10.0, 0)])
        .unwrap();
    for _ in 0..60 {
        w.step(1.0 / 120.0).unwrap();
    }
    let d = w.read_whitewater().unwrap().unwrap();
    // v(t) = (g / k) (1 - e^-kt) at t = 0.5 s.
    let want = -9.81 / 4.0 * (1.0 - (-4.0f64 * 0.5).exp());
    assert!(
        (d[0].vel[2] as f64 - want).abs() < 1e-3 * want.abs(),
        "{} vs {want}",
        d[0].vel[2]
    );
}

#[test]
fn bubbles_released_at_depth_rise_and_surface_as_foam() {
    let (scene, solids) = still_tank("");
    let mut w = NativeWorld::new(&scene, &solids).unwrap();
    let bubbles: Vec<Diffuse> = (0..20)
        .map(|i| particle([0.3 + 0.17 * i as f32, 0.25, 0.08], [0.0; 3], 20.0, i))
        .collect();
    w.write_whitewater(&bubbles).unwrap();
    let dt = 1.0 / 60.0;
    let mut kinds_seen = Vec::new();
    let mut z_before = 0.08f32;
    for step in 0..180 {
        w.step(dt).unwrap();
        let d = w.read_whitewater().unwrap().unwrap();
        let z = d.iter().map(|p| p.pos[2]).sum::<f32>() / d.len() as f32;
        if step < 40 {
            assert!(
                z > z_before - 1e-4,
                "bubbles sank at step {step}: {z} < {z_before}"
            );
            assert!(d.iter().all(|p| p.kind() == BUBBLE), "step {step}");
        }
        z_before = z;
        kinds_seen.push(d.iter().filter(|p| p.kind() == FOAM).count());
    }
    let d = w.read_whitewater().unwrap().unwrap();
    let surface = 0.3f32;
    println!(
        "after 3 s: foam {}/20, heights {:?}",
        kinds_seen.last().unwrap(),
        d.iter().map(|p| p.pos[2]).collect::<Vec<_>>()
    );
    assert!(d.iter().all(|p| p.kind() == FOAM), "not all foam after 3 s");
    assert!(
        d.iter().all(|p| (p.pos[2] - surface).abs() < 0.1),
        "foam not within one cell of the surface"
    );
}

#[test]
fn foam_stays_within_one_cell_of_the_surface() {
    let t = tempfile::tempdir().unwrap();
    let c = bake(&dam_break("cpu", 46, ""), t.path());
    let ww = whitewater(&c);
    let grid = flip::grid::Grid {
        origin: [0.0; 3],
        cell_size: 0.05,
        dims: [40, 20, 20],
    };
    let (mut near, mut total) = (0usize, 0usize);
    for (f, entry) in ww.iter().zip(&c.manifest.frames).skip(10) {
        // The liquid's level set as the bake measures it: rho / rho0 of the
        // frame's particles at the cell centres; the surface is its 0.5
        // contour.
        let points = c.points(entry.frame).unwrap();
        let rho = flip::metrics::density(&points.positions, &grid, None);
        let ratio = |q: [i32; 3]| -> Option<f64> {
            let inside = (0..3).all(|a| q[a] >= 0 && q[a] < grid.dims[a] as i32);
            inside.then(|| rho[grid.index(q[0] as u32, q[1] as u32, q[2] as u32)] / 8.0)
        };
        for i in (0..f.len()).filter(|&i| f.kinds[i] == FOAM as u8) {
            let x = f.positions[i];
            let c0 = [0, 1, 2].map(|a| (x[a] / 0.05).floor() as i32);
            // Within one cell of the surface: the 3 x 3 x 3 cells around
            // the particle's hold both sides of the 0.5 contour.
            let (mut wet, mut dry) = (false, false);
            for dz in -1..=1 {
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        if let Some(r) = ratio([c0[0] + dx, c0[1] + dy, c0[2] + dz]) {
                            wet |= r >= 0.5;
                            dry |= r < 0.5;
                        }
                    }
                }
            }
            total += 1;
            near += usize::from(wet && dry);
        }
    }
    let share = near as f64 / total.max(1) as f64;
    println!(
        "foam within one cell of the surface: {near} of {total} ({:.1}%)",
        100.0 * share
    );
    assert!(total > 500, "only {total} foam particles seen");
    // 98.4% measured; foam left where it was emitted, not carried by the
    // liquid, reads 95.0%.
    assert!(
        share > 0.97,
        "{:.1}% of the foam near the surface",
        100.0 * share
    );
}

#[test]
fn max_particles_is_never_exceeded_on_either_engine() {
    for backend in ["cpu", "gpu"] {
        let t = tempfile::tempdir().unwrap();
        let c = bake(
            &dam_break(backend, 20, r#", "max_particles": 300"#),
            t.path(),
        );
        let ww = whitewater(&c);
        let most = ww.iter().map(|f| f.len()).max().unwrap();
        println!("{backend}: at most {most} of 300");
        assert!(most <= 300, "{backend}: {most} diffuse particles");
        assert!(most >= 250, "{backend}: the cap was never reached ({most})");
    }
}

#[test]
fn frames_are_the_same_at_one_two_and_four_threads() {
    let json = dam_break("cpu", 16, "");
    let bake_with = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let t = tempfile::tempdir().unwrap();
        let c = pool.install(|| bake(&json, t.path()));
        let files: Vec<Vec<u8>> = c
            .manifest
            .frames
            .iter()
            .flat_map(|f| {
                [
                    std::fs::read(c.dir.join(&f.points)).unwrap(),
                    std::fs::read(c.dir.join(f.extra["whitewater"].as_str().unwrap())).unwrap(),
                ]
            })
            .collect();
        (files, t)
    };
    let (one, _a) = bake_with(1);
    assert!(one.last().unwrap().len() > 300, "no whitewater to compare");
    for threads in [2, 4] {
        let (other, _b) = bake_with(threads);
        assert!(one == other, "{threads} threads differ from one");
    }
}

#[test]
fn the_wgsl_engine_emits_the_same_kind_of_whitewater() {
    // The kernels on lavapipe against the native passes over a whole bake
    // (pass by pass they agree to rounding: tests/passes.rs): totals and
    // kinds within a few percent once the rounding has grown.
    let t = tempfile::tempdir().unwrap();
    let g = whitewater(&bake(&dam_break("gpu", 16, ""), t.path()));
    let u = tempfile::tempdir().unwrap();
    let n = whitewater(&bake(&dam_break("cpu", 16, ""), u.path()));
    for (i, (a, b)) in g.iter().zip(&n).enumerate() {
        let (ka, kb) = (a.counts(), b.counts());
        println!("frame {}: wgsl {ka:?} native {kb:?}", i + 1);
    }
    let (a, b) = (g[15].len() as f64, n[15].len() as f64);
    assert!(b > 300.0);
    assert!((a - b).abs() < 0.1 * b, "wgsl {a} vs native {b}");
}

/// Every frame's liquid and whitewater files of a cache, in frame order.
fn files(out: &Path, frames: u32) -> Vec<Vec<u8>> {
    (1..=frames)
        .flat_map(|n| {
            ["points", "whitewater"]
                .map(|d| std::fs::read(out.join(format!("{d}/frame_{n:06}.ply"))).unwrap())
        })
        .collect()
}

#[test]
fn resume_with_whitewater_is_byte_identical() {
    let t = tempfile::tempdir().unwrap();
    let json = dam_break("cpu", 14, "").replace(
        r#""frames": 14}"#,
        r#""frames": 14, "checkpoint_every": 4}"#,
    );
    let scene = t.path().join("scene.json");
    std::fs::write(&scene, json).unwrap();
    let run = |out: &Path, extra: &[&str], kill: Option<&str>| {
        let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_flip"));
        c.arg("bake")
            .arg(&scene)
            .arg("-o")
            .arg(out)
            .arg("-q")
            .args(extra);
        match kill {
            Some(k) => c.env("FLIP_TEST_KILL_AT", k),
            None => c.env_remove("FLIP_TEST_KILL_AT"),
        };
        c.output().unwrap()
    };
    let reference = t.path().join("ref");
    assert!(run(&reference, &[], None).status.success());
    let cache = t.path().join("cache");
    let o = run(&cache, &[], Some("after:11"));
    assert!(!o.status.success(), "the bake was not killed");
    let r = run(&cache, &["--resume"], None);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{err}");
    assert!(err.contains("continuing after frame 8"), "{err}");
    let (a, b) = (files(&reference, 14), files(&cache, 14));
    assert!(a.last().unwrap().len() > 1000, "no whitewater to compare");
    for (i, (x, y)) in a.iter().zip(&b).enumerate() {
        assert!(
            x == y,
            "{} of frame {} differs after --resume",
            ["points", "whitewater"][i % 2],
            i / 2 + 1
        );
    }
}

/// The liquid points' render attributes: speed is |v|, a seeded
/// particle's age is the clock and its source its block, a source's
/// particles are younger than the clock and numbered after the blocks.
#[test]
fn the_liquid_points_carry_speed_vorticity_age_and_source() {
    let json = r#"{"domain": {"min": [0,0,0], "max": [1,0.25,0.5], "cell_size": 0.0625},
        "fluid": [{"box": {"min": [0,0,0], "max": [0.25,0.25,0.25]}},
                  {"box": {"min": [0.75,0,0], "max": [1,0.25,0.25]}}],
        "sources": [{"box": {"min": [0.4,0,0.3], "max": [0.6,0.25,0.45]}, "velocity": [0,0,-1],
                     "hydrograph": [[0, 0.02], [1, 0.02]]}],
        "pressure": {"backend": "cpu"},
        "output": {"fps": 20, "frames": 11}}"#;
    let t = tempfile::tempdir().unwrap();
    let c = bake(json, t.path());
    assert_eq!(
        c.manifest.extra["point_sources"],
        serde_json::json!(["fluid[0]", "fluid[1]", "sources[0]"])
    );
    let last = c.manifest.frames.last().unwrap();
    let points = c.points(last.frame).unwrap();
    let a = flip::cache::ply::read_point_attributes(&c.dir.join(&last.points))
        .unwrap()
        .expect("attributes in the PLY");
    let t_end = last.time as f32;
    let mut seen = [0usize; 3];
    let mut vort_max = 0f32;
    for i in 0..points.len() {
        let v = points.velocities[i];
        let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        assert!((a.speed[i] - speed).abs() <= 1e-6 * speed.max(1.0));
        let s = a.source[i] as usize;
        seen[s] += 1;
        match s {
            0 | 1 => assert!((a.age[i] - t_end).abs() < 1e-6, "seeded age {}", a.age[i]),
            2 => assert!(
                a.age[i] > 0.0 && a.age[i] < t_end,
                "source age {}",
                a.age[i]
            ),
            _ => panic!("source {s}"),
        }
        vort_max = vort_max.max(a.vorticity[i]);
    }
    println!("per source {seen:?}, largest vorticity {vort_max} 1/s");
    assert!(seen.iter().all(|&n| n > 50), "{seen:?}");
    // The source's oldest particles were emitted at t = 0, its youngest
    // within the last frame: the ages span the bake.
    let ages: Vec<f32> = (0..points.len())
        .filter(|&i| a.source[i] == 2)
        .map(|i| a.age[i])
        .collect();
    let (lo, hi) = ages
        .iter()
        .fold((f32::MAX, 0f32), |(l, h), &x| (l.min(x), h.max(x)));
    assert!(lo < 0.06 && hi > t_end - 0.06, "source ages {lo} .. {hi}");
    assert!(vort_max > 0.5, "no vorticity in a splashing tank");
}

/// `flip inspect` checks the whitewater files: a whole cache passes, a
/// file cut short or a count the manifest misstates is named.
#[test]
fn inspect_checks_the_whitewater_files() {
    let t = tempfile::tempdir().unwrap();
    let c = bake(&dam_break("cpu", 20, ""), t.path());
    let inspect = || {
        std::process::Command::new(env!("CARGO_BIN_EXE_flip"))
            .arg("inspect")
            .arg(t.path())
            .output()
            .unwrap()
    };
    let o = inspect();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rel = c.manifest.frames[19].extra["whitewater"]
        .as_str()
        .unwrap()
        .to_owned();
    let path = t.path().join(&rel);
    let bytes = std::fs::read(&path).unwrap();
    assert!(bytes.len() > 1000);
    std::fs::write(&path, &bytes[..bytes.len() - 10]).unwrap();
    let o = inspect();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(
        !o.status.success() && err.contains("frame 20") && err.contains("whitewater"),
        "{err}"
    );
    std::fs::write(&path, &bytes).unwrap();
    // A count the manifest misstates.
    let mpath = t.path().join("cache.json");
    let text = std::fs::read_to_string(&mpath).unwrap();
    let mut m: serde_json::Value = serde_json::from_str(&text).unwrap();
    m["frames"][19]["whitewater_count"][1] = serde_json::json!(1);
    std::fs::write(&mpath, serde_json::to_string(&m).unwrap()).unwrap();
    let o = inspect();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(
        !o.status.success() && err.contains("the manifest says"),
        "{err}"
    );
}
