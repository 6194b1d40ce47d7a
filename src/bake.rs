//! The bake loop: scene -> solids -> GPU world -> frames on disk. Each frame
//! is written (atomically) as soon as it is simulated, so an interrupted or
//! failed bake leaves every finished frame valid and listed.

use crate::cache::manifest::{Bounds, FrameEntry};
use crate::cache::{checkpoint, kill_hook, CacheWriter, PointFrame};
use crate::collision::{self, SolidField};
use crate::error::{Error, GpuError, Result};
use crate::flood::{self, FloodAccumulator, GaugeRecorder};
use crate::gpu::GpuContext;
use crate::mesh::{self, MeshContext};
use crate::metrics;
use crate::scene::Scene;
use crate::sim::{timestep, FlipWorld, StepStats};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

#[derive(Debug, Clone, Default)]
pub struct BakeOptions {
    pub out: PathBuf,
    /// Overrides `output.frames`.
    pub frames: Option<u32>,
    pub force: bool,
    /// Time every GPU pass (timestamp queries) for the summary.
    pub profile: bool,
    /// Continue after this checkpoint (`flip bake --resume`, see `cache::checkpoint::plan`).
    pub resume: Option<std::sync::Arc<checkpoint::Checkpoint>>,
}

/// What happened in one frame, for progress display and `--stats`.
#[derive(Debug, Clone)]
pub struct FrameReport {
    pub entry: FrameEntry,
    pub wall_seconds: f64,
    pub pressure_iterations_total: u64,
}

#[derive(Debug, Clone, Default)]
pub struct BakeSummary {
    pub frames: u32,
    pub particles: u32,
    pub substeps: u64,
    pub particle_steps: u64,
    pub wall_seconds: f64,
    pub adapter: String,
    pub grid: [u32; 3],
    /// Pass name -> (total seconds, count), when profiling.
    pub passes: Vec<(String, f64, u64)>,
    /// Dispatches, submits, GPU waits and bytes read back over the bake.
    pub gpu: crate::gpu::counters::Counts,
}

/// Manifest entry of a frame from its particles.
pub fn frame_entry(
    frame: u32,
    time: f64,
    points: &PointFrame,
    solids: &SolidField,
    physics: &crate::scene::Physics,
) -> FrameEntry {
    let grid = &solids.grid;
    let ppc = physics.particles_per_cell;
    let mass = metrics::particle_mass(grid.cell_size, ppc, physics.density);
    let energy = metrics::energy(&points.positions, &points.velocities, mass, physics.gravity);
    let mut bbox = Bounds {
        min: [f64::INFINITY; 3],
        max: [f64::NEG_INFINITY; 3],
    };
    let mut max_speed = 0.0f64;
    for (p, v) in points.positions.iter().zip(&points.velocities) {
        for (a, &x) in p.iter().enumerate() {
            bbox.min[a] = bbox.min[a].min(x as f64);
            bbox.max[a] = bbox.max[a].max(x as f64);
        }
        max_speed = max_speed.max(((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) as f64).sqrt());
    }
    if points.is_empty() {
        bbox = Bounds::default();
    }
    FrameEntry {
        frame,
        time,
        points: String::new(),
        count: points.len() as u64,
        bbox,
        max_speed,
        substeps: 0,
        pressure_iterations: 0,
        pressure_residual: 0.0,
        fluid_volume: metrics::level_set_volume(&points.positions, grid, ppc, Some(&solids.solid)),
        kinetic_energy: energy.kinetic,
        potential_energy: energy.potential,
        mesh: None,
        triangles: None,
        extra: Default::default(),
    }
}

/// Finds the first non-finite value, naming the particle.
fn check_finite(points: &PointFrame) -> Option<String> {
    for (i, (p, v)) in points.positions.iter().zip(&points.velocities).enumerate() {
        if p.iter().chain(v.iter()).any(|x| !x.is_finite()) {
            return Some(format!(
                "particle {i} has a non-finite position or velocity"
            ));
        }
    }
    None
}

/// Simulates from frame `frame - 1` to `frame` in CFL substeps chosen from
/// the current speed before each one, feeding the flood record; returns
/// (substeps, pressure iterations, last step's figures). A CFL explosion, a
/// NaN or a fixed-point overflow stops it with the frame named.
fn advance_frame(
    world: &mut FlipWorld<'_>,
    scene: &Scene,
    frame: u32,
    frame_dt: f64,
    g_norm: f64,
    flood_acc: &mut Option<(FloodAccumulator, GaugeRecorder)>,
) -> Result<(u32, u64, Option<StepStats>)> {
    let cell = scene.domain.cell_size;
    let cfl = scene.physics.cfl;
    let end = (frame - 1) as f64 * frame_dt;
    // The frame's substeps at today's speed; far too many is a blow-up
    // before any is taken (the substep is still re-chosen before each one).
    let planned =
        ((end - world.time) / timestep::max_dt(world.max_speed, cell, g_norm, cfl)).ceil();
    if !(planned <= scene.physics.max_substeps as f64) {
        return Err(GpuError::BlowUp {
            frame,
            time: world.time,
            cause: format!(
                "CFL explosion: max speed {:.3e} m/s would need {planned} substeps (physics.max_substeps = {})",
                world.max_speed, scene.physics.max_substeps
            ),
        }
        .into());
    }
    let (mut n, mut iterations, mut last) = (0u64, 0u64, None);
    while end - world.time > 1e-9 * frame_dt {
        if n >= scene.physics.max_substeps as u64 {
            return Err(GpuError::BlowUp {
                frame,
                time: world.time,
                cause: format!(
                    "CFL explosion: max speed {:.3e} m/s, {n} substeps and the frame not done (physics.max_substeps = {})",
                    world.max_speed, scene.physics.max_substeps
                ),
            }
            .into());
        }
        let dt = timestep::next_dt(end - world.time, world.max_speed, cell, g_norm, cfl);
        if dt <= 0.0 {
            return Err(GpuError::BlowUp {
                frame,
                time: world.time,
                cause: format!("non-finite max speed {}", world.max_speed),
            }
            .into());
        }
        let st = world.step(dt)?;
        n += 1;
        if st.overflow != 0 {
            let what = if st.overflow == 1 {
                "a P2G fixed-point sum left the i32 range (too many fast particles on one face)"
            } else {
                "a particle is faster than 1000 m/s, the most the P2G fixed point takes"
            };
            return Err(GpuError::BlowUp {
                frame,
                time: world.time,
                cause: what.into(),
            }
            .into());
        }
        iterations += st.pressure.iterations as u64;
        if !st.max_speed.is_finite() {
            return Err(GpuError::BlowUp {
                frame,
                time: world.time,
                cause: "NaN or infinite particle velocity".into(),
            }
            .into());
        }
        last = Some(st);
        if let (Some((acc, gauges)), Some(c)) = (flood_acc.as_mut(), world.columns.as_ref()) {
            acc.add_sample(c.time, c.dt, &c.depth, &c.speed);
            gauges.add_sample(c.time, &c.depth, &c.speed);
        }
    }
    Ok((n as u32, iterations, last))
}

/// Everything a bake needs, prepared before the first frame.
pub struct Prepared {
    pub scene: Scene,
    pub scene_dir: PathBuf,
    pub solids: SolidField,
}

pub fn prepare(scene_path: &Path) -> Result<Prepared> {
    let scene = Scene::load(scene_path)?;
    let scene_dir = scene_path.parent().map(Path::to_owned).unwrap_or_default();
    let solids = collision::build(&scene, &scene_dir)?;
    Ok(Prepared {
        scene,
        scene_dir,
        solids,
    })
}

/// Bakes a prepared scene. `on_frame` sees each written frame; `stop` is
/// polled between frames (Ctrl-C) and ends the bake with `Error::Interrupted`.
pub fn bake(
    gpu: &GpuContext,
    prep: &Prepared,
    opts: &BakeOptions,
    stop: &AtomicBool,
    mut on_frame: impl FnMut(&FrameReport),
) -> Result<BakeSummary> {
    let mut scene = prep.scene.clone();
    if let Some(n) = opts.frames {
        if n == 0 {
            return Err(crate::error::SceneError::Invalid {
                path: opts.out.clone(),
                field: "--frames".into(),
                message: "must be at least 1".into(),
            }
            .into());
        }
        scene.output.frames = n;
    }
    let grid = prep.solids.grid;
    let ppc = scene.physics.particles_per_cell;
    let started = Instant::now();
    let counts0 = crate::gpu::counters::now();
    crate::budget::check(&scene, &gpu.limits)?;
    let (mut world, mut writer, first) = match &opts.resume {
        Some(c) => (
            FlipWorld::restore(gpu, &scene, &prep.solids, &c.snapshot)?,
            checkpoint::reopen(&opts.out, &scene, c)?,
            c.frame + 1,
        ),
        None => (
            FlipWorld::new(gpu, &scene, &prep.solids)?,
            CacheWriter::create(&opts.out, &scene, opts.force)?,
            1,
        ),
    };
    if opts.profile {
        world.enable_profiling();
    }
    let mut summary = BakeSummary {
        particles: world.particle_count(),
        adapter: gpu.describe(),
        grid: grid.dims,
        ..Default::default()
    };

    let scene_dir =
        std::fs::canonicalize(&prep.scene_dir).unwrap_or_else(|_| prep.scene_dir.clone());
    writer.set_extra(
        flood::from_cache::SCENE_DIR_KEY,
        serde_json::Value::String(scene_dir.to_string_lossy().into_owned()),
    )?;
    let mut flood_acc = None;
    if scene.flood.enabled {
        world.enable_flood_columns();
        let mut acc = FloodAccumulator::new(
            grid,
            flood::ground_from_solid(&prep.solids),
            scene.flood.threshold,
        );
        let mut gauges = GaugeRecorder::new(&scene.output.gauges, &grid);
        if let Some(c) = &opts.resume {
            // A resumed bake continues the flood record of the checkpoint.
            let saved = c
                .extra
                .iter()
                .find(|(k, _)| k == "flood")
                .map(|(_, v)| v.as_slice());
            if saved
                .and_then(|b| flood::state::decode(b, &mut acc, &mut gauges))
                .is_none()
            {
                return Err(crate::error::CacheError::format(
                    opts.out.join("checkpoints"),
                    "the checkpoint holds no flood record for this scene; bake again without --resume",
                )
                .into());
            }
        }
        flood_acc = Some((acc, gauges));
    }
    let mesh_ctx = MeshContext {
        grid,
        solid: Some(&prep.solids),
        particle_radius: scene.particle_radius(),
    };

    let frame_dt = 1.0 / scene.output.fps;
    let g = scene.physics.gravity;
    let g_norm = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
    for frame in first..=scene.output.frames {
        let t0 = Instant::now();
        let (substeps, iterations_total, last) = if frame > 1 {
            let done = advance_frame(&mut world, &scene, frame, frame_dt, g_norm, &mut flood_acc)?;
            // Hit the frame time exactly, whatever rounding the substeps left.
            world.time = (frame - 1) as f64 * frame_dt;
            done
        } else {
            (0, 0, None)
        };
        let points = world.read_particles()?;
        if let Some(cause) = check_finite(&points) {
            return Err(GpuError::BlowUp {
                frame,
                time: world.time,
                cause,
            }
            .into());
        }
        let mut entry = frame_entry(frame, world.time, &points, &prep.solids, &scene.physics);
        entry.substeps = substeps;
        if let Some(st) = last {
            entry.pressure_iterations = st.pressure.iterations;
            entry.pressure_residual = st.pressure.residual;
        }
        writer.write_frame(entry.clone(), &points)?;
        if scene.output.mesh {
            let surface = mesh::mesh_points(&points, &scene.mesh, &mesh_ctx);
            let (rel, triangles) = mesh::remesh::write_mesh_file(writer.dir(), frame, &surface)?;
            writer.set_mesh(frame, rel, triangles)?;
        }
        if frame == scene.output.frames {
            if let Some((acc, gauges)) = flood_acc.as_mut() {
                // The last frame's state closes the record (no interval after it).
                let (depth, speed) = flood::columns_from_points(&points, &grid, ppc);
                acc.add_sample(world.time, 0.0, &depth, &speed);
                gauges.add_sample(world.time, &depth, &speed);
            }
        }
        summary.frames = frame;
        summary.substeps += substeps as u64;
        summary.particle_steps += substeps as u64 * world.particle_count() as u64;
        if checkpoint::due(&scene.output, frame) {
            let extra = match &flood_acc {
                Some((acc, gauges)) => {
                    vec![("flood".to_owned(), flood::state::encode(acc, gauges))]
                }
                None => Vec::new(),
            };
            checkpoint::save_with(&opts.out, &scene, frame, world.snapshot()?, extra)?;
        }
        kill_hook::at("after", frame);
        on_frame(&FrameReport {
            entry,
            wall_seconds: t0.elapsed().as_secs_f64(),
            pressure_iterations_total: iterations_total,
        });
        if stop.load(Ordering::SeqCst) && frame < scene.output.frames {
            summary.wall_seconds = started.elapsed().as_secs_f64();
            summary.gpu = crate::gpu::counters::now() - counts0;
            return Err(Error::Interrupted);
        }
    }
    if let Some((acc, gauges)) = &flood_acc {
        // Written last: write_products rewrites cache.json with the flood entry.
        flood::write_products(writer.dir(), acc, gauges)?;
    }
    if let Some(p) = &world.profiler {
        summary.passes = p
            .totals
            .iter()
            .map(|(k, (ns, n))| (k.to_string(), ns * 1e-9, *n))
            .collect();
    }
    summary.wall_seconds = started.elapsed().as_secs_f64();
    summary.gpu = crate::gpu::counters::now() - counts0;
    Ok(summary)
}
