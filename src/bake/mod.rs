//! The bake loop: scene -> solids -> GPU world -> frames on disk. Each frame
//! is written (atomically) as soon as it is simulated, on the products
//! thread (`products`) while the next one simulates, so an interrupted or
//! failed bake leaves every finished frame valid and listed.

mod products;

use crate::cache::manifest::{Bounds, FrameEntry};
use crate::cache::{checkpoint, CacheWriter};
use crate::collision::motion::Motion;
use crate::collision::{self, SolidField};
use crate::error::{Error, Result, SceneError, SimError};
use crate::fault;
use crate::flood::FloodRecord;
use crate::frame::PointFrame;
use crate::mesh::MeshContext;
use crate::metrics;
use crate::scene::Scene;
use crate::sim::{timestep, Device, Engine, StepStats};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

#[derive(Debug, Clone, Default)]
pub struct BakeOptions {
    pub out: PathBuf,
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
    /// Host stage (start-up, read-back, the products thread's figures and
    /// writes, checkpoints) -> (wall seconds, count), always.
    pub host: Vec<(String, f64, u64)>,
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
    frame_entry_with(frame, time, points, solids, &solids.closed(), physics)
}

/// [`frame_entry`] with the field's closed cells computed once by the caller.
fn frame_entry_with(
    frame: u32,
    time: f64,
    points: &PointFrame,
    solids: &SolidField,
    closed: &[u8],
    physics: &crate::scene::Physics,
) -> FrameEntry {
    let grid = &solids.grid;
    let ppc = physics.particles_per_cell;
    let mass = metrics::particle_mass(grid.cell_size, ppc, physics.density);
    let energy = metrics::energy(&points.positions, &points.velocities, mass, physics.gravity);
    let bbox = Bounds::of(&points.positions);
    let max_speed = points
        .velocities
        .iter()
        .map(|v| ((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) as f64).sqrt())
        .fold(0.0f64, f64::max);
    let volume = metrics::liquid_volume(
        &points.positions,
        grid,
        ppc,
        Some(closed),
        Some(&solids.density_scale),
    );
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
        fluid_volume: volume.total(),
        spray_volume: volume.spray,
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
    world: &mut Engine<'_>,
    scene: &Scene,
    frame: u32,
    frame_dt: f64,
    g_norm: f64,
    flood: &mut Option<FloodRecord>,
) -> Result<(u32, u64, Option<StepStats>)> {
    let end = (frame - 1) as f64 * frame_dt;
    advance_to(world, scene, frame, end, frame_dt, g_norm, flood)
}

/// [`advance_frame`] to any time `end` on the way to `frame` (the coupled
/// model's exchanges fall between frames); `span` is the interval's
/// length, which sets the tolerance of landing on `end`.
pub(crate) fn advance_to(
    world: &mut Engine<'_>,
    scene: &Scene,
    frame: u32,
    end: f64,
    span: f64,
    g_norm: f64,
    flood: &mut Option<FloodRecord>,
) -> Result<(u32, u64, Option<StepStats>)> {
    let cell = scene.domain.cell_size;
    let cfl = scene.physics.cfl;
    let frame_dt = span;
    // The frame's substeps at today's speed; more than the cap stops the
    // bake before any is taken (the substep is still re-chosen before each
    // one).
    let cap = timestep::substep_cap(scene);
    let planned =
        ((end - world.time()) / timestep::max_dt(world.max_speed(), cell, g_norm, cfl)).ceil();
    // (A NaN speed plans NaN substeps: a blow-up too.)
    if planned.is_nan() || planned > cap.cap as f64 {
        return Err(SimError::BlowUp {
            frame,
            time: world.time(),
            cause: over_cap(
                world.max_speed(),
                &format!("would need {planned} substeps"),
                cap,
            ),
        }
        .into());
    }
    let (mut n, mut iterations, mut last) = (0u64, 0u64, None);
    while end - world.time() > 1e-9 * frame_dt {
        if n >= cap.cap as u64 {
            return Err(SimError::BlowUp {
                frame,
                time: world.time(),
                cause: over_cap(
                    world.max_speed(),
                    &format!("took {n} substeps and the frame is not done"),
                    cap,
                ),
            }
            .into());
        }
        let dt = timestep::next_dt(end - world.time(), world.max_speed(), cell, g_norm, cfl);
        if dt <= 0.0 {
            return Err(SimError::BlowUp {
                frame,
                time: world.time(),
                cause: format!("non-finite max speed {}", world.max_speed()),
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
            return Err(SimError::BlowUp {
                frame,
                time: world.time(),
                cause: what.into(),
            }
            .into());
        }
        iterations += st.pressure.iterations as u64;
        if !st.max_speed.is_finite() {
            return Err(SimError::BlowUp {
                frame,
                time: world.time(),
                cause: "NaN or infinite particle velocity".into(),
            }
            .into());
        }
        last = Some(st);
        if let (Some(record), Some(c)) = (flood.as_mut(), world.columns()) {
            record.add(c.time, c.dt, &c.columns);
        }
    }
    Ok((n as u32, iterations, last))
}

/// The scene checks that need the solid cells (an open face blocked
/// entirely once every removable obstacle is gone, a source inside solids,
/// a fluid block, source or sink that would put or take no particle:
/// [`check_seeding`]), naming `path` and the field. `solids` is the t = 0
/// field of the scene, `last` the one after its last removal (None: no
/// obstacle is removed).
pub fn check_hydraulics(
    scene: &Scene,
    solids: &SolidField,
    last: Option<&SolidField>,
    path: &Path,
) -> Result<()> {
    // Closed cells (no open face, cut cells): what the GPU sees as solid.
    let closed = solids.closed();
    let closed_last = last.map_or_else(|| closed.clone(), |f| f.closed());
    crate::scene::hydraulics::check_against_solids(scene, solids.grid.dims, &closed, &closed_last)
        .and_then(|()| check_seeding(scene, solids))
        .map_err(|(field, message)| {
            SceneError::Invalid {
                path: path.to_owned(),
                field,
                message,
            }
            .into()
        })
}

/// A fluid block that seeds no particle, a source (box or mesh) with no
/// emission site outside solids, a sink that covers no cell: each would bake without a
/// word (an empty bake, a source that never emits, a sink that never
/// removes), so each is refused, named by its field. Returns the field and
/// the message.
pub fn check_seeding(scene: &Scene, solids: &SolidField) -> Result<(), (String, String)> {
    let local = scene.to_local();
    let seeds = crate::sim::seed::blocks_seeding_any(&local, solids);
    if let Some(i) = seeds.iter().position(|&any| !any) {
        return Err((
            format!("fluid[{i}]"),
            "seeds no particle: it lies wholly inside obstacles or outside the domain (or inside earlier fluid entries)".into(),
        ));
    }
    for (i, s) in local.sources.iter().enumerate() {
        // Boxes as meshes: on the sites it emits at, not the cells it touches.
        if crate::sim::sources::SourceSites::free_sites(&local, solids, i) == 0 {
            let what = if s.stl.is_some() { "mesh" } else { "box" };
            return Err((
                format!("sources[{i}]"),
                format!("emits no particle: every site of its {what} lies inside obstacles or outside the domain"),
            ));
        }
    }
    for (i, _) in local.sinks.iter().enumerate() {
        if solids.regions.sink_cells.get(i).copied().unwrap_or(0) == 0 {
            return Err((
                format!("sinks[{i}]"),
                "covers no cell: it lies outside the domain or holds no cell centre (a sink removes the particles in the cells whose centres it contains)".into(),
            ));
        }
    }
    Ok(())
}

/// Manifest fields of the volume bookkeeping (docs/flood.md), m^3: the
/// water in the domain (particles in it times `Scene::particle_volume`),
/// what the sources have emitted, what has left through open faces and
/// (a scene with sinks) what the sinks removed, all since t = 0;
/// `volume_in = volume_domain - volume_domain(0) + volume_out + volume_sunk`
/// holds to the particle. `fluid_volume` stays the liquid measure
/// (`metrics::liquid_volume`).
pub fn add_volumes(entry: &mut FrameEntry, tally: &crate::sim::Tally, scene: &Scene) {
    let vp = scene.particle_volume();
    for (k, v) in [
        ("volume_domain", tally.alive() as f64 * vp),
        ("volume_in", tally.emitted as f64 * vp),
        ("volume_out", tally.removed as f64 * vp),
    ] {
        entry.extra.insert(k.into(), serde_json::json!(v));
    }
    if !scene.sinks.is_empty() {
        let sunk = tally.sunk as f64 * vp;
        entry
            .extra
            .insert("volume_sunk".into(), serde_json::json!(sunk));
    }
}

/// A bake's plan, made once before the first frame: the scene with the
/// command line's overrides, where its files are, the solids at t = 0 and
/// the solid field from each removal time on (gates, breaches), every
/// check that needs the solids passed. Built only by [`Prepared::new`] (or
/// [`prepare`]), so a bake never re-checks or re-voxelises.
pub struct Prepared {
    scene: Scene,
    scene_path: PathBuf,
    scene_dir: PathBuf,
    solids: SolidField,
    /// (time, the solids from then on) of each `remove_at`, in time order.
    schedule: Vec<(f64, SolidField)>,
    /// The moving obstacles (bodies built once), placed every substep.
    motion: Option<Motion>,
}

impl Prepared {
    /// Plans a bake of `scene`, read from (or named as) `scene_path`, whose
    /// folder its STL and DEM paths are relative to: validates it, builds
    /// its solids and their schedule, and runs the checks that need them;
    /// errors name `scene_path` and the field.
    pub fn new(scene: Scene, scene_path: &Path) -> Result<Prepared> {
        scene.validate(scene_path)?;
        let scene_dir = scene_path.parent().map(Path::to_owned).unwrap_or_default();
        let solids = collision::build(&scene, &scene_dir)?;
        let schedule = collision::removal_times(&scene)
            .into_iter()
            .map(|t| Ok((t, collision::build_at(&scene, &scene_dir, t)?)))
            .collect::<Result<Vec<_>>>()?;
        let last = schedule.last().map(|(_, f)| f);
        check_hydraulics(&scene, &solids, last, scene_path)?;
        // The static obstacles' field the movers are placed into (a scene
        // with none moving voxelises nothing again).
        let motion = if scene.obstacles.iter().any(crate::scene::Obstacle::moves) {
            let base = collision::build_at(&scene, &scene_dir, 0.0)?;
            Motion::build(&scene, &scene_dir, base)?
        } else {
            None
        };
        Ok(Prepared {
            scene,
            scene_path: scene_path.to_owned(),
            scene_dir,
            solids,
            schedule,
            motion,
        })
    }

    /// Refuses, before any allocation, a world too large for `device`:
    /// the WGSL engine against the adapter's limits, the native one
    /// against this machine's memory.
    pub fn check_budget(&self, device: Device<'_>) -> Result<()> {
        let regions = Some(&self.solids.regions);
        match device {
            Device::Gpu(gpu) if !device.runs_native(&self.scene) => {
                crate::budget::check_with(&self.scene, &gpu.limits, regions)?;
            }
            _ => {
                let threads = rayon::current_num_threads();
                let available = crate::budget::available_memory();
                crate::budget::check_host(&self.scene, regions, available, threads)?;
            }
        }
        Ok(())
    }

    /// Hands `world` what changes its solids over time: the fields of the
    /// obstacles removed at a time (gates, breaches), swapped in by the
    /// world, and the moving obstacles.
    pub fn arm(&self, world: &mut Engine<'_>) {
        for (t, field) in &self.schedule {
            world.schedule_solids(*t, field);
        }
        if let Some(m) = &self.motion {
            world.set_motion(m.clone());
        }
    }

    /// A fresh world of this plan on `device` (budget checked, solids
    /// armed): what the coupled model runs in its FLIP box.
    pub fn engine<'a>(&self, device: Device<'a>) -> Result<Engine<'a>> {
        self.check_budget(device)?;
        let mut world = Engine::new(device, &self.scene, &self.solids)?;
        self.arm(&mut world);
        Ok(world)
    }

    /// The scene as the bake runs it (overrides applied).
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The folder the scene's paths are relative to.
    pub fn scene_dir(&self) -> &Path {
        &self.scene_dir
    }

    /// The solids at t = 0.
    pub fn solids(&self) -> &SolidField {
        &self.solids
    }

    /// `--frames`: the number of frames to write, instead of `output.frames`.
    pub fn set_frames(&mut self, frames: u32) -> Result<()> {
        self.override_with("--frames", |s| s.output.frames = frames)
    }

    /// `--backend`: where the substeps run (recorded in the manifest).
    pub fn set_backend(&mut self, backend: crate::scene::SolveBackend) -> Result<()> {
        self.override_with("--backend", |s| s.pressure.backend = backend)
    }

    /// Applies a command-line override and validates the result, an error
    /// naming the option.
    fn override_with(&mut self, option: &str, set: impl FnOnce(&mut Scene)) -> Result<()> {
        let mut scene = self.scene.clone();
        set(&mut scene);
        scene.validate(&self.scene_path).map_err(|e| match e {
            SceneError::Invalid { message, field, .. } => SceneError::Invalid {
                path: self.scene_path.clone(),
                field: option.into(),
                message: format!("{message} ({field})"),
            },
            other => other,
        })?;
        self.scene = scene;
        Ok(())
    }
}

/// Loads the scene at `scene_path` and plans its bake ([`Prepared::new`]).
pub fn prepare(scene_path: &Path) -> Result<Prepared> {
    Prepared::new(Scene::load(scene_path)?, scene_path)
}

/// Bakes a prepared scene. `on_frame` sees each written frame; `stop` is
/// polled between frames (Ctrl-C) and ends the bake with `Error::Interrupted`.
///
/// The pipeline, top to bottom: start (fresh, or from a checkpoint), then
/// per frame advance, write, mesh, checkpoint; then the flood products.
pub fn bake<'a>(
    device: impl Into<Device<'a>>,
    prep: &'a Prepared,
    opts: &BakeOptions,
    stop: &AtomicBool,
    mut on_frame: impl FnMut(&FrameReport),
) -> Result<BakeSummary> {
    let started = Instant::now();
    let counts0 = crate::gpu::counters::now();
    // Held until the bake returns, whatever it returns (docs/reliability.md).
    let _lock = crate::cache::lock::BakeLock::acquire(&opts.out)?;
    let (mut b, products) = Bake::start(device.into(), prep, opts)?;
    b.host.add("start-up", started);
    let (jobs, jobs_rx) = std::sync::mpsc::sync_channel(1);
    let (done_tx, done) = std::sync::mpsc::channel();
    let mut pipe = products::Pipe {
        jobs: Some(jobs),
        done,
        sent: b.first - 1,
        written: b.first - 1,
    };
    let (result, done) = std::thread::scope(|s| {
        let thread = s.spawn(move || products.run(jobs_rx, done_tx));
        let mut result = b.run_frames(stop, &mut pipe, &mut on_frame);
        // Every frame handed over is written before the bake returns, even
        // when the simulation stopped with an error (the frames before it
        // stay valid); the simulation's error comes first.
        pipe.jobs = None;
        let flushed = pipe.flush(&mut on_frame);
        if result.is_ok() {
            result = flushed;
        }
        let done = match thread.join() {
            Ok(done) => done,
            Err(panic) => std::panic::resume_unwind(panic),
        };
        (result, done)
    });
    result?;
    let (mut writer, products_times) = done;
    b.host.0.extend(products_times.0);
    b.finish(&mut writer, started, counts0)
}

/// The checkpoint section of the moving solids' work so far (f64, J).
const SOLID_WORK_SECTION: &str = "solid_work";

/// The moving solids' work a checkpoint carries (0 when it has none).
fn solid_work_of(c: &checkpoint::Checkpoint) -> f64 {
    c.extra
        .iter()
        .find(|(k, _)| k == SOLID_WORK_SECTION)
        .and_then(|(_, b)| b.as_slice().try_into().ok())
        .map_or(0.0, f64::from_le_bytes)
}

/// The moving obstacles at a frame: the solid field there (what the
/// frame's volume is measured against), their poses in scene coordinates
/// and the work done so far.
pub(super) struct MovingFrame {
    pub field: SolidField,
    pub poses: Vec<(usize, [[f64; 4]; 4])>,
    pub work: f64,
}

/// What one frame's advance did.
#[derive(Debug, Clone, Copy, Default)]
struct Advanced {
    substeps: u32,
    iterations_total: u64,
    last: Option<StepStats>,
}

/// A bake under way: the world on the GPU, the cache being written and the
/// state other stages keep between frames.
struct Bake<'a> {
    scene: Scene,
    /// The moving obstacles, for each frame's field and poses.
    motion: Option<&'a Motion>,
    out: PathBuf,
    world: Engine<'a>,
    flood: Option<FloodRecord>,
    /// First frame this run writes (1, or the one after the checkpoint).
    first: u32,
    summary: BakeSummary,
    /// Wall time of the host's stages between frames, for `--stats`.
    host: HostTimes,
}

/// Wall time per host stage (label -> seconds, count), reported after the
/// passes: at res 64 the work between frames was a tenth of a bake.
#[derive(Default)]
struct HostTimes(Vec<(&'static str, f64, u64)>);

impl HostTimes {
    fn add(&mut self, label: &'static str, since: Instant) {
        let secs = since.elapsed().as_secs_f64();
        match self.0.iter_mut().find(|e| e.0 == label) {
            Some(e) => {
                e.1 += secs;
                e.2 += 1;
            }
            None => self.0.push((label, secs, 1)),
        }
    }
}

impl<'a> Bake<'a> {
    /// A fresh bake, or one continuing after `opts.resume`'s checkpoint.
    /// The products thread's side (the cache writer) comes with it.
    fn start(
        device: Device<'a>,
        prep: &'a Prepared,
        opts: &BakeOptions,
    ) -> Result<(Bake<'a>, products::Products<'a>)> {
        let scene = prep.scene.clone();
        let solids = &prep.solids;
        prep.check_budget(device)?;
        let (mut world, mut writer, first) = match &opts.resume {
            Some(c) => (
                Engine::restore(device, &scene, solids, &c.snapshot)?,
                checkpoint::reopen(&opts.out, &scene, c)?,
                c.frame + 1,
            ),
            None => (
                Engine::new(device, &scene, solids)?,
                CacheWriter::create(&opts.out, &scene, opts.force)?,
                1,
            ),
        };
        if opts.profile {
            world.enable_profiling();
        }
        prep.arm(&mut world);
        if prep.motion.is_some() {
            if let Some(c) = &opts.resume {
                world.set_solid_work(solid_work_of(c));
            }
        }
        if scene.output.point_attributes {
            let names: Vec<String> = (0..scene.fluid.len())
                .map(|i| format!("fluid[{i}]"))
                .chain((0..scene.sources.len()).map(|i| format!("sources[{i}]")))
                .collect();
            writer.set_extra("point_sources", serde_json::json!(names))?;
        }
        if scene.whitewater.enabled {
            if let Some(c) = &opts.resume {
                let section = c
                    .extra
                    .iter()
                    .find(|(k, _)| k == crate::sim::whitewater::SECTION)
                    .ok_or_else(|| {
                        SimError::Snapshot(format!(
                            "checkpoint of frame {} has no whitewater section",
                            c.frame
                        ))
                    })?;
                world.restore_whitewater(&section.1)?;
            }
            let radius = scene.whitewater.display_radius(scene.particle_radius());
            writer.set_extra(
                "whitewater",
                serde_json::json!({
                    "radius": radius,
                    "max_particles": scene.whitewater.max_particles,
                }),
            )?;
        }
        writer.bundle_scene(&scene, &prep.scene_dir)?;
        writer.set_crs(solids.crs.as_ref())?;
        let flood = if scene.flood.enabled {
            world.enable_flood_columns();
            let mut r = match &opts.resume {
                // A resumed bake continues the flood record of the checkpoint.
                Some(c) => FloodRecord::resume(&scene, solids, c, &opts.out)?,
                None => FloodRecord::new(&scene, solids),
            };
            // The ground after each removal, as the world swaps it in.
            for (t, field) in &prep.schedule {
                r.schedule_ground(*t, crate::flood::ground_from_solid(field));
            }
            Some(r)
        } else {
            None
        };
        let summary = BakeSummary {
            particles: world.particle_count(),
            adapter: device.describe(&scene),
            grid: solids.grid.dims,
            ..Default::default()
        };
        let products = products::Products {
            mesh_ctx: MeshContext {
                grid: solids.grid,
                solid: Some(solids),
                particle_radius: scene.particle_radius(),
            },
            writer,
            scene: scene.clone(),
            solids,
        };
        let bake = Bake {
            motion: prep.motion.as_ref(),
            scene,
            out: opts.out.clone(),
            world,
            flood,
            first,
            summary,
            host: HostTimes::default(),
        };
        Ok((bake, products))
    }

    /// Simulates up to `frame` (nothing for frame 1, the initial state).
    fn advance(&mut self, frame: u32) -> Result<Advanced> {
        if frame == 1 {
            return Ok(Advanced::default());
        }
        let frame_dt = 1.0 / self.scene.output.fps;
        let g_norm = self.scene.physics.gravity_norm();
        let (substeps, iterations_total, last) = advance_frame(
            &mut self.world,
            &self.scene,
            frame,
            frame_dt,
            g_norm,
            &mut self.flood,
        )?;
        // Hit the frame time exactly, whatever rounding the substeps left.
        self.world.set_time((frame - 1) as f64 * frame_dt);
        Ok(Advanced {
            substeps,
            iterations_total,
            last,
        })
    }

    /// Simulates and hands over every frame (the products thread writes
    /// them, `report` sees each once written); checkpoints once their frame
    /// is written.
    fn run_frames(
        &mut self,
        stop: &AtomicBool,
        pipe: &mut products::Pipe,
        report: &mut impl FnMut(&FrameReport),
    ) -> Result<()> {
        let last = self.scene.output.frames;
        for frame in self.first..=last {
            let t0 = Instant::now();
            let step = self.advance(frame)?;
            let job = self.read_back(frame, step, t0)?;
            let points = job.points.clone();
            pipe.send(job, report)?;
            self.record_last_frame(frame, &points);
            if checkpoint::due(&self.scene.output, frame) {
                // A checkpoint's frame is on disk and listed before it.
                pipe.wait_for(frame, report)?;
                let t = Instant::now();
                self.checkpoint(frame)?;
                self.host.add("frame: checkpoint", t);
            }
            if fault::armed("after", frame) {
                pipe.wait_for(frame, report)?;
            }
            fault::at("after", frame);
            pipe.poll(report)?;
            if stop.load(Ordering::SeqCst) && frame < last {
                return Err(Error::Interrupted);
            }
        }
        Ok(())
    }

    /// Reads the particles back (checked finite) as the frame to write.
    fn read_back(&mut self, frame: u32, step: Advanced, t0: Instant) -> Result<products::Finished> {
        let t = Instant::now();
        let (pos, vel) = self.world.read_lanes()?;
        let (points, tally) = self.world.split(&pos, &vel);
        let attributes = match self.scene.output.point_attributes {
            true => Some(self.world.point_attributes(&pos, &vel)?),
            false => None,
        };
        if let Some(cause) = check_finite(&points) {
            return Err(SimError::BlowUp {
                frame,
                time: self.world.time(),
                cause,
            }
            .into());
        }
        self.host.add("frame: read back", t);
        let s = &mut self.summary;
        s.frames = frame;
        s.substeps += step.substeps as u64;
        s.particle_steps += step.substeps as u64 * self.world.particle_count() as u64;
        let moving = self.motion.map(|m| {
            let t = self.world.time();
            // Poses from grid-local to scene coordinates: x = R y + t in
            // local y = x - s is x = R x' + (t + s - R s) in the scene's.
            let s = self.scene.domain.min;
            let poses = m
                .poses(t)
                .into_iter()
                .map(|(i, p)| {
                    let rs = collision::motion::Pose { t: [0.0; 3], ..p }.apply(s);
                    let t = [0, 1, 2].map(|a| p.t[a] + s[a] - rs[a]);
                    (i, collision::motion::Pose { t, ..p }.matrix())
                })
                .collect();
            MovingFrame {
                field: m.at(t, 0.0).field,
                poses,
                work: self.world.solid_work(),
            }
        });
        let t = Instant::now();
        let whitewater = self
            .world
            .whitewater_frame()?
            .map(|d| crate::sim::whitewater::frame_of(&d));
        if whitewater.is_some() {
            self.host.add("frame: whitewater read back", t);
        }
        Ok(products::Finished {
            frame,
            moving,
            whitewater,
            attributes,
            time: self.world.time(),
            points: std::sync::Arc::new(points),
            tally,
            step,
            wall_seconds: t0.elapsed().as_secs_f64(),
        })
    }

    /// The last frame's state closes the flood record.
    fn record_last_frame(&mut self, frame: u32, points: &PointFrame) {
        if frame == self.scene.output.frames {
            if let Some(record) = self.flood.as_mut() {
                let ppc = self.scene.physics.particles_per_cell;
                record.close(self.world.time(), points, ppc);
            }
        }
    }

    /// Saves the full state after `frame`.
    fn checkpoint(&mut self, frame: u32) -> Result<()> {
        let mut extra: Vec<(String, Vec<u8>)> =
            self.flood.iter().map(FloodRecord::section).collect();
        if self.motion.is_some() {
            extra.push((
                SOLID_WORK_SECTION.into(),
                self.world.solid_work().to_le_bytes().to_vec(),
            ));
        }
        extra.extend(self.world.whitewater_section()?);
        checkpoint::save_with(&self.out, &self.scene, frame, self.world.snapshot()?, extra)?;
        Ok(())
    }

    /// Writes the flood products and returns the summary (wall time and GPU
    /// counters since `started` / `counts0`).
    fn finish(
        mut self,
        writer: &mut CacheWriter,
        started: Instant,
        counts0: crate::gpu::counters::Counts,
    ) -> Result<BakeSummary> {
        let t = Instant::now();
        if let Some(record) = &self.flood {
            // Written last, listed in the manifest by the cache's writer.
            record.write(writer)?;
        }
        self.host.add("flood products", t);
        if let Some(totals) = self.world.pass_totals() {
            self.summary.passes = totals
                .iter()
                .map(|(k, (ns, n))| (k.to_string(), ns * 1e-9, *n))
                .collect();
        }
        self.summary.host = self
            .host
            .0
            .iter()
            .map(|&(k, s, n)| (k.to_string(), s, n))
            .collect();
        if self.motion.is_some() {
            let (secs, n) = self.world.motion_time();
            self.summary
                .host
                .push(("substep: place the moving solids".into(), secs, n));
        }
        self.summary.wall_seconds = started.elapsed().as_secs_f64();
        self.summary.gpu = crate::gpu::counters::now() - counts0;
        Ok(self.summary)
    }
}

/// Why a frame stopped at the substep cap: the speed, the cap and where
/// the cap comes from. A speed beyond ten times the scene's plausible one
/// (or not finite) is called a CFL explosion; below it the flow may be
/// real, and the message says how to allow it.
fn over_cap(speed: f64, what: &str, cap: timestep::SubstepCap) -> String {
    let v = cap.plausible_speed;
    let source = match cap.derived {
        true => format!(
            "the cap derived from the scene's fastest plausible speed, {v:.3} m/s: twice the largest of the free fall over the domain's height and the sources', fluid blocks' and moving obstacles' speeds"
        ),
        false => "physics.max_substeps".to_string(),
    };
    let kind = match speed.is_finite() && speed <= 10.0 * v {
        true => "substep cap reached",
        false => "CFL explosion",
    };
    format!(
        "{kind}: max speed {speed:.3e} m/s {what}, over {} ({source}); set physics.max_substeps higher if the flow is meant to be this fast",
        cap.cap
    )
}
