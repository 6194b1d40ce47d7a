//! The bake loop: scene -> solids -> GPU world -> frames on disk. Each frame
//! is written (atomically) as soon as it is simulated, so an interrupted or
//! failed bake leaves every finished frame valid and listed.

use crate::cache::manifest::{Bounds, FrameEntry};
use crate::cache::{checkpoint, kill_hook, CacheWriter, PointFrame};
use crate::collision::{self, SolidField};
use crate::error::{Error, GpuError, Result};
use crate::gpu::GpuContext;
use crate::grid::Grid;
use crate::scene::Scene;
use crate::sim::{timestep, FlipWorld};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

#[derive(Debug, Clone, Default)]
pub struct BakeOptions {
    pub out: PathBuf,
    /// Overrides `output.frames`.
    pub frames: Option<u32>,
    pub force: bool,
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
}

/// Volume of liquid: sum over cells of min(1, particles / particles_per_cell)
/// times the cell volume (so over-compressed cells show as lost volume and
/// stray droplets do not inflate it).
pub fn fluid_volume(points: &PointFrame, grid: &Grid, ppc: u32) -> f64 {
    let mut counts = vec![0u32; grid.cell_count()];
    for p in &points.positions {
        let c = grid.cell_of([p[0] as f64, p[1] as f64, p[2] as f64]);
        counts[grid.index(c[0], c[1], c[2])] += 1;
    }
    let full: f64 = counts.iter().map(|&n| (n as f64 / ppc as f64).min(1.0)).sum();
    full * grid.cell_size.powi(3)
}

/// Manifest entry of a frame from its particles.
pub fn frame_entry(frame: u32, time: f64, points: &PointFrame, grid: &Grid, ppc: u32) -> FrameEntry {
    let mut bbox = Bounds { min: [f64::INFINITY; 3], max: [f64::NEG_INFINITY; 3] };
    let mut max_speed = 0.0f64;
    for (p, v) in points.positions.iter().zip(&points.velocities) {
        for a in 0..3 {
            bbox.min[a] = bbox.min[a].min(p[a] as f64);
            bbox.max[a] = bbox.max[a].max(p[a] as f64);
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
        fluid_volume: fluid_volume(points, grid, ppc),
        mesh: None,
        triangles: None,
        extra: Default::default(),
    }
}

/// Finds the first non-finite value, naming the particle.
fn check_finite(points: &PointFrame) -> Option<String> {
    for (i, (p, v)) in points.positions.iter().zip(&points.velocities).enumerate() {
        if p.iter().chain(v.iter()).any(|x| !x.is_finite()) {
            return Some(format!("particle {i} has a non-finite position or velocity"));
        }
    }
    None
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
    Ok(Prepared { scene, scene_dir, solids })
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
    crate::budget::check(&scene, &gpu.limits)?;
    let (mut world, mut writer, first) = match &opts.resume {
        Some(c) => (FlipWorld::restore(gpu, &scene, &prep.solids, &c.snapshot)?, checkpoint::reopen(&opts.out, &scene, c)?, c.frame + 1),
        None => (FlipWorld::new(gpu, &scene, &prep.solids)?, CacheWriter::create(&opts.out, &scene, opts.force)?, 1),
    };
    let mut summary = BakeSummary {
        particles: world.particle_count(),
        adapter: gpu.describe(),
        grid: grid.dims,
        ..Default::default()
    };

    let frame_dt = 1.0 / scene.output.fps;
    let g = scene.physics.gravity;
    let g_norm = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
    for frame in first..=scene.output.frames {
        let t0 = Instant::now();
        let mut substeps = 0u32;
        let mut iterations_total = 0u64;
        let mut last = None;
        if frame > 1 {
            let n = timestep::substeps(frame_dt, world.max_speed, grid.cell_size, g_norm, scene.physics.cfl);
            if n > scene.physics.max_substeps as u64 {
                return Err(GpuError::BlowUp {
                    frame,
                    time: world.time,
                    cause: format!(
                        "CFL explosion: max speed {:.3e} m/s would need {n} substeps (physics.max_substeps = {})",
                        world.max_speed, scene.physics.max_substeps
                    ),
                }
                .into());
            }
            let dt = frame_dt / n as f64;
            for _ in 0..n {
                let st = world.step(dt)?;
                substeps += 1;
                iterations_total += st.pressure.iterations as u64;
                if !st.max_speed.is_finite() {
                    return Err(GpuError::BlowUp { frame, time: world.time, cause: "NaN or infinite particle velocity".into() }.into());
                }
                last = Some(st);
            }
            // Hit the frame time exactly, whatever rounding the substeps left.
            world.time = (frame - 1) as f64 * frame_dt;
        }
        let points = world.read_particles()?;
        if let Some(cause) = check_finite(&points) {
            return Err(GpuError::BlowUp { frame, time: world.time, cause }.into());
        }
        let mut entry = frame_entry(frame, world.time, &points, &grid, ppc);
        entry.substeps = substeps;
        if let Some(st) = last {
            entry.pressure_iterations = st.pressure.iterations;
            entry.pressure_residual = st.pressure.residual;
        }
        writer.write_frame(entry.clone(), &points)?;
        summary.frames = frame;
        summary.substeps += substeps as u64;
        summary.particle_steps += substeps as u64 * world.particle_count() as u64;
        if checkpoint::due(&scene.output, frame) {
            checkpoint::save(&opts.out, &scene, frame, world.snapshot()?)?;
        }
        kill_hook::at("after", frame);
        on_frame(&FrameReport { entry, wall_seconds: t0.elapsed().as_secs_f64(), pressure_iterations_total: iterations_total });
        if stop.load(Ordering::SeqCst) && frame < scene.output.frames {
            summary.wall_seconds = started.elapsed().as_secs_f64();
            return Err(Error::Interrupted);
        }
    }
    summary.wall_seconds = started.elapsed().as_secs_f64();
    Ok(summary)
}
