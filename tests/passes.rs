//! The two engines held together phase by phase (the phases of
//! `sim::substep`): the WGSL kernels on the adapter (lavapipe here) and the
//! native passes start a phase from the same fields, run it, and what each
//! wrote is compared; then the native fields are loaded into both, so the
//! next phase starts equal again. A change to one side of a phase fails that
//! phase's test only. The same for the seeding relaxation's phases (`RELAX`),
//! the forces without the density projection, and the substep's end (the
//! maximum speed and the flood columns, sampled on both sides).
//!
//! Bounds: integer fields (the fixed-point density splat, counts, cell
//! types, valid flags) bit for bit; float fields within `ULPS` units in the
//! last place, or an absolute `1e-6` of the field's largest magnitude near
//! zero; the solves (different programs on the two sides: the WGSL MGPCG
//! and the native one, docs/pressure.md) within `SOLVE` of the solution's
//! largest magnitude.

#[path = "common/gpu.rs"]
mod shared_gpu;

use flip::sim::{FlipWorld, NativeWorld, Passes, PhaseFields};
use std::path::Path;

/// Float phases: units in the last place (the compilers may fuse or reorder
/// a multiply-add; nothing else differs).
const ULPS: u32 = 64;
/// Iterative solves: share of the solution's largest magnitude.
const SOLVE: f32 = 2e-2;

/// A tank with a cut-cell obstacle (obstacle faces: `faces_constrain`), a
/// rough bed (bed friction) and an open face; the density projection on.
const SCENE: &str = r#"{
  "domain": { "min": [0,0,0], "max": [1,0.25,0.5], "cell_size": 0.0625 },
  "fluid": [ { "box": { "min": [0,0,0], "max": [0.375,0.25,0.3125] }, "velocity": [0.4, 0, 0] } ],
  "obstacles": [ { "box": { "min": [0.55,0,0], "max": [0.68,0.25,0.17] } } ],
  "boundaries": { "x_max": "open" },
  "physics": { "manning_n": 0.03 },
  "pressure": { "tolerance": 1e-5, "max_iterations": 400 }
}"#;

/// The same tank with its obstacle moving (0.5 m/s along x and down,
/// turning about z): the passes that read the solids' velocity
/// (faces_constrain, pressure_rhs, particles_advect) see it.
const MOVING: &str = r#"{
  "domain": { "min": [0,0,0], "max": [1,0.25,0.5], "cell_size": 0.0625 },
  "fluid": [ { "box": { "min": [0,0,0], "max": [0.375,0.25,0.3125] }, "velocity": [0.4, 0, 0] } ],
  "obstacles": [ { "box": { "min": [0.45,0,0.02], "max": [0.58,0.25,0.19] },
                   "motion": [[0,[0,0,0],[0,0,0]], [1,[-0.5,0,-0.1],[0,0,30]]] } ],
  "boundaries": { "x_max": "open" },
  "physics": { "manning_n": 0.03 },
  "pressure": { "tolerance": 1e-5, "max_iterations": 400 }
}"#;

/// Which fields a phase writes, and how they compare.
#[derive(Clone, Copy)]
enum Bound {
    Ulps,
    Solve,
    /// Particle positions moved by a solve's gradient: the displacement
    /// from the phase's start within `SOLVE` of the largest displacement.
    Shift,
}

fn close(a: f32, b: f32, scale: f32, bound: Bound) -> bool {
    if a == b {
        return true;
    }
    match bound {
        Bound::Solve | Bound::Shift => (a - b).abs() <= SOLVE * scale,
        Bound::Ulps => {
            let ulps = (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs();
            (a.signum() == b.signum() && ulps <= ULPS as u64) || (a - b).abs() <= 1e-6 * scale
        }
    }
}

/// The first difference of two float fields beyond `bound`, as a message.
fn compare_f32(name: &str, a: &[f32], b: &[f32], bound: Bound) -> Option<String> {
    if a.len() != b.len() {
        return Some(format!("{name}: {} vs {} values", a.len(), b.len()));
    }
    let scale = a
        .iter()
        .chain(b)
        .fold(0f32, |m, x| m.max(x.abs()))
        .max(1e-12);
    let bad: Vec<usize> = (0..a.len())
        .filter(|&i| !close(a[i], b[i], scale, bound))
        .collect();
    bad.first().map(|&i| {
        format!(
            "{name}: {} of {} values differ, first at {i}: wgsl {} native {} (largest |value| {scale})",
            bad.len(),
            a.len(),
            a[i],
            b[i]
        )
    })
}

fn compare_exact<T: PartialEq + std::fmt::Debug>(name: &str, a: &[T], b: &[T]) -> Option<String> {
    let bad: Vec<usize> = (0..a.len().min(b.len()))
        .filter(|&i| a[i] != b[i])
        .collect();
    if a.len() != b.len() {
        return Some(format!("{name}: {} vs {} values", a.len(), b.len()));
    }
    bad.first().map(|&i| {
        format!(
            "{name}: {} of {} values differ, first at {i}: wgsl {:?} native {:?}",
            bad.len(),
            a.len(),
            a[i],
            b[i]
        )
    })
}

fn lanes(v: &[[f32; 4]]) -> Vec<f32> {
    v.iter().flatten().copied().collect()
}

/// A field of `PhaseFields` by name.
fn field(f: &PhaseFields, name: &str) -> Vec<f32> {
    match name {
        "faces" => f.faces.clone(),
        "faces_old" => f.faces_old.clone(),
        "ghost" => f.ghost.clone(),
        "rhs" => f.rhs.clone(),
        "pressure" => f.pressure.clone(),
        "psi" => f.psi.clone(),
        "positions" => lanes(&f.positions),
        "velocities" => lanes(&f.velocities),
        _ => panic!("no field {name}"),
    }
}

/// Both engines from the same particles: a native dam break a few substeps
/// in (moving liquid, a warm pressure), as `with_particles` worlds.
fn engines<'a>(gpu: &'a flip::gpu::GpuContext, json: &str) -> (FlipWorld<'a>, NativeWorld, f64) {
    let scene = flip::scene::Scene::parse(json, Path::new("passes.json")).unwrap();
    let solids = flip::collision::build(&scene, Path::new(".")).unwrap();
    let mut start = NativeWorld::new(&scene, &solids).unwrap();
    let dt = 1.0 / 240.0;
    for _ in 0..6 {
        start.step(dt).unwrap();
    }
    let snap = start.snapshot().unwrap();
    let g = FlipWorld::restore(gpu, &scene, &solids, &snap).unwrap();
    let n = NativeWorld::restore(&scene, &solids, &snap).unwrap();
    (g, n, dt)
}

/// The substep's phases in `sim::substep::substep`'s order, each with the
/// fields it writes and their bound.
type Phase = (
    &'static str,
    fn(&mut dyn Passes) -> flip::Result<()>,
    &'static [(&'static str, Bound)],
);

const PHASES: &[Phase] = &[
    (
        "transfer",
        |p| p.transfer(),
        &[("faces", Bound::Ulps), ("ghost", Bound::Ulps)],
    ),
    (
        "extrapolate",
        |p| p.extrapolate(),
        &[("faces", Bound::Ulps)],
    ),
    (
        "forces",
        |p| p.forces(true),
        &[
            ("faces", Bound::Ulps),
            ("faces_old", Bound::Ulps),
            ("rhs", Bound::Ulps),
        ],
    ),
    (
        "density_solve",
        |p| p.density_solve(1e-3, 2).map(|_| ()),
        &[("psi", Bound::Solve)],
    ),
    (
        "pressure_rhs",
        |p| p.pressure_rhs(),
        &[("rhs", Bound::Ulps)],
    ),
    (
        "pressure_solve",
        |p| p.pressure_solve(1e-5, 400).map(|_| ()),
        &[("pressure", Bound::Solve)],
    ),
    (
        "pressure_apply",
        |p| p.pressure_apply(),
        &[("faces", Bound::Ulps)],
    ),
    (
        "extrapolate (after the projection)",
        |p| p.extrapolate(),
        &[("faces", Bound::Ulps)],
    ),
    (
        "advect",
        |p| p.advect(),
        &[("positions", Bound::Ulps), ("velocities", Bound::Ulps)],
    ),
];

/// How a run starts: the substep's `begin`, or the relaxation's.
#[derive(Clone, Copy, PartialEq)]
enum Start {
    Substep,
    Relax,
}

/// Runs `phases` one by one on both engines, loading the native fields
/// into both before each phase; returns the differences found in phase
/// `check` (every phase's when `None`), and, for a substep, in its end
/// (the maximum speed and the flood columns).
fn run_phases(start: Start, phases: &[Phase], check: Option<&str>) -> Vec<String> {
    run_phases_in(SCENE, start, phases, check)
}

/// `run_phases` in the scene `json`; a scene with a moving obstacle has
/// it placed at t = 0.2 s on both engines, its velocity on the faces.
fn run_phases_in(json: &str, start: Start, phases: &[Phase], check: Option<&str>) -> Vec<String> {
    let gpu = shared_gpu::gpu();
    let (mut g, mut n, dt) = engines(gpu, json);
    g.passes.enable_flood_columns();
    n.passes.enable_flood_columns();
    let mut params = n.params();
    params.dt = dt as f32;
    let scene = flip::scene::Scene::parse(json, Path::new("passes.json")).unwrap();
    let base = flip::collision::build_at(&scene, Path::new("."), 0.0).unwrap();
    if let Some(m) = flip::collision::motion::Motion::build(&scene, Path::new("."), base).unwrap() {
        let update = flip::sim::substep::SolidUpdate::moved(0.2, m.at(0.2, dt));
        assert!(update.velocity.iter().any(|&v| v != 0.0));
        g.passes.apply_solids(&update);
        n.passes.apply_solids(&update);
        params.motion[0] = 1.0;
    }
    let count = params.dims[3];
    match start {
        Start::Substep => {
            g.passes.begin(&params).unwrap();
            n.passes.begin(&params).unwrap();
        }
        Start::Relax => {
            // As `sim::substep::relax` sets it up.
            params.dt = 0.0;
            params.density_correction = 1.0;
            params.relax_to_target = 1.0;
            g.passes.relax_begin(&params).unwrap();
            n.passes.relax_begin(&params).unwrap();
        }
    }
    let mut problems = Vec::new();
    let begun = start;
    for (name, run, outputs) in phases {
        let start = n.passes.read_fields(count).unwrap();
        g.passes.write_fields(&start).unwrap();
        n.passes.write_fields(&start).unwrap();
        run(&mut g.passes).unwrap();
        run(&mut n.passes).unwrap();
        if check.is_some_and(|c| c != *name) {
            continue;
        }
        let (a, b) = (
            g.passes.read_fields(count).unwrap(),
            n.passes.read_fields(count).unwrap(),
        );
        let mut found: Vec<String> = outputs
            .iter()
            .filter_map(|(f, bound)| {
                let (mut fa, mut fb) = (field(&a, f), field(&b, f));
                if let Bound::Shift = bound {
                    let f0 = field(&start, f);
                    for ((x, y), x0) in fa.iter_mut().zip(fb.iter_mut()).zip(&f0) {
                        (*x, *y) = (*x - x0, *y - x0);
                    }
                }
                compare_f32(f, &fa, &fb, *bound)
            })
            .collect();
        // Integer fields every phase may write: bit for bit.
        found.extend(compare_exact("cell_type", &a.cell_type, &b.cell_type));
        found.extend(compare_exact("density", &a.density, &b.density));
        found.extend(compare_exact("count", &a.count, &b.count));
        // (The relaxation's validity flags are no output: the native
        // schedule skips the normalisation that writes them, because the
        // faces are cleared before the displacement; the next substep's
        // transfer writes them anew.)
        if begun == Start::Substep {
            found.extend(compare_exact("valid", &a.valid, &b.valid));
        }
        problems.extend(found.into_iter().map(|f| format!("{name}: {f}")));
    }
    if begun == Start::Relax {
        return problems;
    }
    let (ea, eb) = (g.passes.end().unwrap(), n.passes.end().unwrap());
    if check.is_none_or(|c| c == "end") {
        if !close(ea.max_speed as f32, eb.max_speed as f32, 1.0, Bound::Ulps) {
            problems.push(format!(
                "end: max speed wgsl {} native {}",
                ea.max_speed, eb.max_speed
            ));
        }
        match (ea.columns, eb.columns) {
            (Some(a), Some(b)) => {
                problems.extend(compare_f32("column depth", &a.depth, &b.depth, Bound::Ulps));
                problems.extend(compare_f32("column speed", &a.speed, &b.speed, Bound::Ulps));
                problems.extend(compare_f32("column u", &a.u, &b.u, Bound::Ulps));
                problems.extend(compare_f32("column v", &a.v, &b.v, Bound::Ulps));
            }
            (a, b) => problems.push(format!(
                "end: flood columns wgsl {} native {}",
                a.is_some(),
                b.is_some()
            )),
        }
    }
    problems
}

fn check(phase: &str) {
    let problems = run_phases(Start::Substep, PHASES, Some(phase));
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn transfer_matches() {
    check("transfer");
}

#[test]
fn extrapolate_matches() {
    check("extrapolate");
}

#[test]
fn forces_match() {
    check("forces");
}

#[test]
fn density_solve_matches() {
    check("density_solve");
}

#[test]
fn pressure_rhs_matches() {
    check("pressure_rhs");
}

#[test]
fn pressure_solve_matches() {
    check("pressure_solve");
}

#[test]
fn pressure_apply_matches() {
    check("pressure_apply");
}

#[test]
fn extrapolate_after_the_projection_matches() {
    check("extrapolate (after the projection)");
}

#[test]
fn advect_matches() {
    check("advect");
}

#[test]
fn end_matches() {
    check("end");
}

fn check_moving(phase: &str) {
    let problems = run_phases_in(MOVING, Start::Substep, PHASES, Some(phase));
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn with_a_moving_obstacle_extrapolate_matches() {
    check_moving("extrapolate");
}

#[test]
fn with_a_moving_obstacle_pressure_rhs_matches() {
    check_moving("pressure_rhs");
}

#[test]
fn with_a_moving_obstacle_advect_matches() {
    check_moving("advect");
}

/// The seeding relaxation's phases in `sim::substep::relax`'s order.
const RELAX: &[Phase] = &[
    (
        "relax_project",
        |p| p.relax_project(1e-3, 200),
        &[("positions", Bound::Shift)],
    ),
    (
        "relax_steps",
        |p| p.relax_steps(2),
        &[("positions", Bound::Ulps)],
    ),
];

/// The forces of a scene without the density projection (`forces(false)`:
/// no density right-hand side).
const FORCES_ALONE: &[Phase] = &[(
    "forces without the density projection",
    |p| p.forces(false),
    &[("faces", Bound::Ulps), ("faces_old", Bound::Ulps)],
)];

fn check_in(start: Start, phases: &[Phase], phase: &str) {
    let problems = run_phases(start, phases, Some(phase));
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn relax_project_matches() {
    check_in(Start::Relax, RELAX, "relax_project");
}

#[test]
fn relax_steps_match() {
    check_in(Start::Relax, RELAX, "relax_steps");
}

#[test]
fn forces_without_the_density_projection_match() {
    check_in(Start::Substep, FORCES_ALONE, FORCES_ALONE[0].0);
}

/// The phases `fn_start`'s body (in src/sim/substep.rs) calls on its passes
/// `p`, in order, but those in `skip` (set-up and reads, not phases).
fn called_phases(fn_start: &str, skip: &[&str]) -> Vec<String> {
    let src =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("src/sim/substep.rs"))
            .unwrap();
    let body = &src[src.find(fn_start).unwrap()..];
    let body = &body[..body.find("\n}\n").unwrap()];
    body.split("p.")
        .skip(1)
        .filter_map(|s| s.split('(').next())
        .filter(|m| !skip.contains(m))
        .map(str::to_owned)
        .collect()
}

/// Every phase of the list is one of the substep's, in its order: a phase
/// added to `sim::substep::substep` without a line here fails.
#[test]
fn the_list_follows_the_substep() {
    let skip = [
        "apply_solids",
        "write_particles",
        "begin",
        "end",
        "read_pressure",
        "read_cell_types",
        // Its own test: whitewater_matches.
        "whitewater",
    ];
    let listed: Vec<&str> = PHASES
        .iter()
        .map(|(n, ..)| n.split(' ').next().unwrap())
        .collect();
    let called = called_phases("pub(crate) fn substep", &skip);
    assert_eq!(called, listed, "phases of substep() vs this test's list");
}

/// The relaxation's list follows `sim::substep::relax`.
#[test]
fn the_relaxation_list_follows_relax() {
    let skip = [
        "relax_begin",
        "relax_end",
        "read_particles",
        "write_particles",
    ];
    let listed: Vec<&str> = RELAX.iter().map(|(n, ..)| *n).collect();
    let called = called_phases("pub(crate) fn relax<", &skip);
    assert_eq!(called, listed, "phases of relax() vs this test's list");
}

/// A block thrown at a wall fast enough to emit whitewater, on a grid
/// coarse enough for the test (whitewater on, thresholds as the defaults).
const SPLASH: &str = r#"{
  "domain": { "min": [0,0,0], "max": [1,0.25,0.5], "cell_size": 0.0625 },
  "fluid": [ { "box": { "min": [0,0,0], "max": [0.375,0.25,0.3125] }, "velocity": [3, 0, 1] } ],
  "obstacles": [ { "box": { "min": [0.7,0,0], "max": [0.8,0.25,0.2] } } ],
  "whitewater": { "enabled": true }
}"#;

/// The whitewater phase (advance, potentials, emission) on both engines
/// from the same liquid fields and the same diffuse particles: the
/// advanced particles slot by slot (positions and velocities within ULPS
/// or 1e-6 of the largest magnitude, kinds the same), the emitted ones
/// matched by their emission key (the GPU's slots are taken in any order),
/// at least 99% of the keys on both sides.
#[test]
fn whitewater_matches() {
    use flip::sim::contract::diffuse::{DEAD, FOAM};
    use flip::sim::whitewater::{Diffuse, WhitewaterParams};
    let gpu = shared_gpu::gpu();
    let scene = flip::scene::Scene::parse(SPLASH, Path::new("passes.json")).unwrap();
    let solids = flip::collision::build(&scene, Path::new(".")).unwrap();
    // A start with diffuse particles of every kind: 12 native substeps.
    let mut start = NativeWorld::new(&scene, &solids).unwrap();
    let dt = 1.0 / 240.0;
    for _ in 0..12 {
        start.step(dt).unwrap();
    }
    let diffuse = start.whitewater_frame().unwrap().unwrap();
    assert!(
        diffuse.len() > 50,
        "only {} diffuse particles",
        diffuse.len()
    );
    let snap = start.snapshot().unwrap();
    let mut g = FlipWorld::restore(gpu, &scene, &solids, &snap).unwrap();
    let mut n = NativeWorld::restore(&scene, &solids, &snap).unwrap();
    let mut params = n.params();
    params.dt = dt as f32;
    let count = params.dims[3];
    for p in [&mut g.passes as &mut dyn Passes, &mut n.passes] {
        p.begin(&params).unwrap();
    }
    // The liquid of a substep: the native phases up to the advection.
    n.passes.transfer().unwrap();
    n.passes.extrapolate().unwrap();
    let fields = n.passes.read_fields(count).unwrap();
    g.passes.write_fields(&fields).unwrap();
    n.passes.write_fields(&fields).unwrap();
    g.write_whitewater(&diffuse).unwrap();
    n.write_whitewater(&diffuse).unwrap();
    let w = WhitewaterParams {
        expected: 40.0,
        serial: 99,
        count: diffuse.len() as u32,
        capacity: 100_000,
        trapped_air: [0.05, 0.8],
        wave_crest: [0.05, 0.5],
        energy: [0.1, 5.0],
        lifetime: [1.0, 3.0],
        drag: 1.0,
        bubble_drag: 10.0,
        buoyancy: 0.25,
        pad: 0.0,
    };
    g.passes.whitewater(&w).unwrap();
    n.passes.whitewater(&w).unwrap();
    let (ea, eb) = (g.passes.end().unwrap(), n.passes.end().unwrap());
    let a = g.passes.read_whitewater(ea.diffuse).unwrap();
    let b = n.passes.read_whitewater(eb.diffuse).unwrap();
    let m = diffuse.len();
    let mut problems = Vec::new();
    let lanes_of = |d: &[Diffuse]| -> Vec<f32> {
        d.iter()
            .flat_map(|p| p.pos[..3].iter().chain(&p.vel))
            .copied()
            .collect()
    };
    problems.extend(compare_f32(
        "advanced",
        &lanes_of(&a[..m]),
        &lanes_of(&b[..m]),
        Bound::Ulps,
    ));
    let kinds = |d: &[Diffuse]| d.iter().map(|p| p.tag).collect::<Vec<_>>();
    problems.extend(compare_exact(
        "advanced tags",
        &kinds(&a[..m]),
        &kinds(&b[..m]),
    ));
    let mut ka: Vec<Diffuse> = a[m..].to_vec();
    ka.sort_by_key(Diffuse::key);
    let kb = &b[m..];
    let shared: Vec<(Diffuse, Diffuse)> = ka
        .iter()
        .filter_map(|x| {
            kb.binary_search_by_key(&x.key(), Diffuse::key)
                .ok()
                .map(|i| (*x, kb[i]))
        })
        .collect();
    println!(
        "advanced {m} (dead {}), emitted wgsl {} native {} ({} keys shared)",
        b[..m].iter().filter(|p| p.kind() == DEAD).count(),
        ka.len(),
        kb.len(),
        shared.len()
    );
    assert!(kb.len() > 20, "the native side emitted only {}", kb.len());
    if (shared.len() as f64) < 0.99 * ka.len().max(kb.len()) as f64 {
        problems.push(format!(
            "emitted: {} shared keys of wgsl {} / native {}",
            shared.len(),
            ka.len(),
            kb.len()
        ));
    }
    let (sa, sb): (Vec<Diffuse>, Vec<Diffuse>) = shared.into_iter().unzip();
    problems.extend(compare_f32(
        "emitted",
        &lanes_of(&sa),
        &lanes_of(&sb),
        Bound::Ulps,
    ));
    problems.extend(compare_exact("emitted tags", &kinds(&sa), &kinds(&sb)));
    assert!(sb.iter().all(|p| p.kind() == FOAM));
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}
