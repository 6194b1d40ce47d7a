//! The coupled bake: the FLIP engine in `coupling.box`, the shallow-water
//! engine over the rest of the valley, in lockstep. Each exchange interval
//! the FLIP box runs first; the particles it removed at its open faces in
//! that interval enter the 2D cells beyond the faces over the same
//! interval (`exchange`); then the 2D grid runs it. One cache: per frame
//! the FLIP particles and the 2D cells' points in one point cloud (the
//! valley's local coordinates), and with `output.mesh` the FLIP surface
//! and the 2D height field in one mesh; the flood products on the 2D grid
//! over the whole valley, the FLIP box's columns sampled into its cells.

use super::exchange::{Exchange, Interface};
use crate::bake::{BakeOptions, BakeSummary, FrameReport};
use crate::cache::manifest::Bounds;
use crate::error::{Error, Result, SceneError, SimError};
use crate::frame::{Columns, MeshFrame, PointFrame};
use crate::mesh::MeshContext;
use crate::scene::{coupling, Scene};
use crate::shallow::params::{CLOSED, INTERFACE};
use crate::shallow::raster::{inside, Raster};
use crate::shallow::world::budget;
use crate::shallow::ShallowWorld;
use crate::sim::Device;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Added to a 2D cell's index to make its point's id: FLIP particle ids
/// (slots) stay below it, so ids are unique and stable across frames, and
/// both stay positive as the int32 the add-on reads them into.
pub const SHALLOW_ID_BASE: u32 = 1 << 30;

/// A coupled bake's plan: the FLIP box's (a FLIP bake plan of its own
/// scene) and the valley's 2D grid with the box's cells closed.
pub struct Prepared {
    pub scene: Scene,
    pub scene_path: PathBuf,
    pub scene_dir: PathBuf,
    pub flip: crate::bake::Prepared,
    pub shallow_scene: Scene,
    pub raster: Raster,
    pub iface: Interface,
    /// Per 2D cell under the box, (cell, FLIP column) whose depth and
    /// velocity stand for it in the flood products.
    pub box_cells: Vec<(usize, usize)>,
}

/// A scene error of the FLIP box's own scene, named as part of `coupling`.
fn in_box(e: Error, path: &Path) -> Error {
    match e {
        Error::Scene(SceneError::Invalid { field, message, .. }) => SceneError::Invalid {
            path: path.to_owned(),
            field: format!("coupling.box (the FLIP scene inside it): {field}"),
            message,
        }
        .into(),
        other => other,
    }
}

impl Prepared {
    /// Validates `scene` (read from `scene_path`), plans its FLIP box and
    /// builds its 2D grid.
    pub fn new(scene: Scene, scene_path: &Path) -> Result<Prepared> {
        scene.validate(scene_path)?;
        let bad = |field: &str, message: String| -> Error {
            SceneError::Invalid {
                path: scene_path.to_owned(),
                field: field.into(),
                message,
            }
            .into()
        };
        let scene_dir = scene_path.parent().map(Path::to_owned).unwrap_or_default();
        let flip_scene = coupling::flip_scene(&scene);
        if flip_scene.fluid.is_empty() {
            return Err(bad(
                "coupling.box",
                "holds no fluid block: the FLIP box is where the water is released (the reservoir at the dam)".into(),
            ));
        }
        let flip = crate::bake::Prepared::new(flip_scene, scene_path)
            .map_err(|e| in_box(e, scene_path))?;
        let shallow_scene = coupling::shallow_scene(&scene);
        let mut raster = Raster::build(&shallow_scene, &scene_dir, scene_path)?;
        let local = scene.to_local();
        let b = local
            .coupling
            .as_ref()
            .map(|c| c.aabb)
            .ok_or_else(|| bad("coupling", "missing".into()))?;
        let hf = flip.scene().domain.cell_size;
        let fdims = flip.scene().domain.grid();
        let under = |x: f64, y: f64| x > b.min[0] && x < b.max[0] && y > b.min[1] && y < b.max[1];
        let mut box_cells = Vec::new();
        for k in 0..raster.cells() {
            let (x, y) = raster.centre(k);
            if !under(x, y) {
                continue;
            }
            for (i, l) in local.shallow_water.levels.iter().enumerate() {
                if l.level > raster.bed[k] as f64 && inside(&l.polygon, x, y) {
                    return Err(bad(
                        &format!("shallow_water.levels[{i}]"),
                        "reaches into coupling.box: the FLIP box is filled by fluid blocks (give the reservoir there as a fluid box or a fluid level block, {\"level\", \"polygon\"})".into(),
                    ));
                }
            }
            raster.kind[k] |= CLOSED | INTERFACE;
            let ci = (((x - b.min[0]) / hf).floor() as u32).min(fdims[0] - 1);
            let cj = (((y - b.min[1]) / hf).floor() as u32).min(fdims[1] - 1);
            box_cells.push((k, (ci + cj * fdims[0]) as usize));
        }
        let iface = Interface {
            nx: raster.nx,
            ny: raster.ny,
            dx: raster.dx,
            shift: b.min,
            kind: raster.kind.clone(),
        };
        Ok(Prepared {
            scene,
            scene_path: scene_path.to_owned(),
            scene_dir,
            flip,
            shallow_scene,
            raster,
            iface,
            box_cells,
        })
    }
}

/// What the coupled model's bookkeeping adds up to, m^3.
#[derive(Debug, Clone, Copy, Default)]
struct Volumes {
    flip: f64,
    shallow: f64,
    /// In from the sources (both engines), out through the valley's open
    /// faces (both), handed over at the box's faces so far.
    input: f64,
    output: f64,
    exchanged: f64,
    stranded: f64,
}

/// One frame's points and surface from both engines, in the valley's
/// local coordinates.
fn compose(flip_points: &PointFrame, shift: [f64; 3], shallow_points: PointFrame) -> PointFrame {
    let s = shift.map(|v| v as f32);
    let mut out = PointFrame {
        positions: flip_points
            .positions
            .iter()
            .map(|p| [p[0] + s[0], p[1] + s[1], p[2] + s[2]])
            .collect(),
        velocities: flip_points.velocities.clone(),
        ids: flip_points.ids.clone(),
    };
    out.positions.extend(shallow_points.positions);
    out.velocities.extend(shallow_points.velocities);
    out.ids
        .extend(shallow_points.ids.iter().map(|&k| SHALLOW_ID_BASE + k));
    out
}

/// The FLIP columns `f` into the 2D cells under the box (`box_cells`:
/// cell, FLIP column), for the flood products.
fn into_box_cells(c: &mut Columns, f: &Columns, box_cells: &[(usize, usize)]) {
    for &(k, col) in box_cells {
        c.depth[k] = f.depth[col];
        c.speed[k] = f.speed[col];
        c.u[k] = f.u[col];
        c.v[k] = f.v[col];
    }
}

fn join_meshes(mut a: MeshFrame, shift: [f64; 3], b: MeshFrame) -> MeshFrame {
    let s = shift.map(|v| v as f32);
    for p in &mut a.positions {
        *p = [p[0] + s[0], p[1] + s[1], p[2] + s[2]];
    }
    let base = a.positions.len() as u32;
    a.positions.extend(b.positions);
    a.normals.extend(b.normals);
    a.velocities.extend(b.velocities);
    a.triangles
        .extend(b.triangles.iter().map(|t| t.map(|v| v + base)));
    a
}

/// Bakes a prepared coupled scene into `opts.out`. `on_frame` sees each
/// written frame; `stop` is polled between frames.
pub fn bake(
    device: Device<'_>,
    prep: &Prepared,
    opts: &BakeOptions,
    stop: &AtomicBool,
    mut on_frame: impl FnMut(&FrameReport),
) -> Result<BakeSummary> {
    let started = Instant::now();
    let scene = &prep.scene;
    let Some(coupling) = &scene.coupling else {
        return Err(SceneError::Invalid {
            path: prep.scene_path.clone(),
            field: "coupling".into(),
            message: "missing".into(),
        }
        .into());
    };
    let (_lock, mut writer) = crate::shallow::bake::open_cache(
        opts,
        scene,
        &prep.scene_path,
        &prep.scene_dir,
        &prep.raster,
        "coupled",
        "the coupled model writes no checkpoints: bake it again from the start",
    )?;
    let r = &prep.raster;
    let fscene = prep.flip.scene();
    writer.set_extra(
        "coupling",
        serde_json::json!({
            "box": coupling.aabb,
            "cell_size": coupling.cell_size,
            "flip_grid": fscene.domain.grid(),
            "shallow_id_base": SHALLOW_ID_BASE,
        }),
    )?;

    let mut flip = prep.flip.engine(device)?;
    let flood_on = scene.flood.enabled;
    if flood_on {
        flip.enable_flood_columns();
    }
    let mut sw = ShallowWorld::new(device, &prep.shallow_scene, prep.raster.clone())?;
    let h_dry = sw.dry_depth();
    let vp = fscene.particle_volume();
    let mut exchange = Exchange::new(r.cells(), vp);
    let mut flood = flood_on.then(|| crate::shallow::bake::flood_record(&prep.shallow_scene, r));
    let mesh_ctx = MeshContext {
        grid: prep.flip.solids().grid,
        solid: Some(prep.flip.solids()),
        particle_radius: fscene.particle_radius(),
    };
    let frame_dt = 1.0 / scene.output.fps;
    let xdt = coupling.exchange_dt(frame_dt);
    let per_frame = (frame_dt / xdt).round() as u32;
    let g = fscene.physics.gravity;
    let g_norm = fscene.physics.gravity_norm();
    let rho = scene.physics.density;
    let start = {
        let (s, _) = sw.read()?;
        budget(&s, &sw.raster.bed, r.dx, rho, g_norm).0
            + flip.read_particles_tallied()?.1.seeded as f64 * vp
    };
    let mut summary = BakeSummary {
        adapter: format!("{}; {}", device.describe(fscene), sw.describe()),
        grid: fscene.domain.grid(),
        ..Default::default()
    };
    let mut flip_columns: Option<Columns> = None;
    // The last exchange's particle lanes: at a frame's end they are the
    // frame's (read once, not twice).
    let mut lanes = None;
    for frame in 1..=scene.output.frames {
        let t0 = Instant::now();
        let (sw0, mut substeps) = (sw.steps(), 0u32);
        if frame > 1 {
            let base = (frame - 2) as f64 * frame_dt;
            for k in 1..=per_frame {
                let t_start = flip.time();
                let end = if k == per_frame {
                    (frame - 1) as f64 * frame_dt
                } else {
                    base + k as f64 * xdt
                };
                let (n, _, _) =
                    crate::bake::advance_to(&mut flip, fscene, frame, end, xdt, g_norm, &mut None)?;
                substeps += n;
                flip.set_time(end);
                let (pos, vel) = flip.read_lanes()?;
                exchange.collect(&prep.iface, &pos, &vel);
                lanes = Some((pos, vel));
                if flood_on {
                    flip_columns = flip.columns().map(|c| c.columns.clone());
                }
                let (inflow, changed) = exchange.rates(&prep.iface, end - t_start);
                if changed {
                    sw.set_inflow(inflow)?;
                }
                let fc = flip_columns.as_ref();
                let mut merge = |c: &mut Columns| {
                    if let Some(f) = fc {
                        into_box_cells(c, f, &prep.box_cells);
                    }
                };
                crate::shallow::bake::advance_to(
                    &mut sw,
                    frame,
                    end,
                    xdt,
                    flood.as_mut(),
                    &mut merge,
                )?;
            }
        }
        let (pos, vel) = match lanes.take() {
            Some(l) => l,
            None => flip.read_lanes()?,
        };
        if pos.len() as u64 >= SHALLOW_ID_BASE as u64 {
            return Err(SimError::TooLarge {
                what: "the coupled model's FLIP particle ids, which stay below the 2D cells' ids"
                    .into(),
                needed: format!("{} particle slots", pos.len()),
                limit: format!("{SHALLOW_ID_BASE}"),
            }
            .into());
        }
        let (flip_points, tally) = flip.split(&pos, &vel);
        let (state, outflow) = sw.read()?;
        if state
            .iter()
            .any(|s| !(s[0].is_finite() && s[1].is_finite() && s[2].is_finite()))
        {
            return Err(SimError::BlowUp {
                frame,
                time: sw.time(),
                cause: "a non-finite depth or discharge in the shallow-water grid".into(),
            }
            .into());
        }
        let sw_points = crate::shallow::bake::points(&state, &sw.raster, h_dry);
        let (v_sw, ke_sw, pe_sw) = budget(&state, &sw.raster.bed, r.dx, rho, g_norm);
        let shift = prep.iface.shift;
        let pts = compose(&flip_points, shift, sw_points);
        if frame == scene.output.frames {
            if let Some(rec) = flood.as_mut() {
                let mut c = crate::shallow::bake::columns(&state, h_dry);
                let f = crate::flood::columns_from_points(
                    &flip_points,
                    &prep.flip.solids().grid,
                    fscene.physics.particles_per_cell,
                );
                into_box_cells(&mut c, &f, &prep.box_cells);
                rec.add(sw.time(), 0.0, &c);
            }
        }
        let flip_entry = crate::bake::frame_entry(
            frame,
            flip.time(),
            &flip_points,
            prep.flip.solids(),
            &fscene.physics,
        );
        let mass = crate::metrics::particle_mass(
            fscene.domain.cell_size,
            fscene.physics.particles_per_cell,
            fscene.physics.density,
        );
        let shifted = &pts.positions[..flip_points.len()];
        let e = crate::metrics::energy(shifted, &flip_points.velocities, mass, g);
        let v = Volumes {
            flip: tally.alive() as f64 * vp,
            shallow: v_sw,
            input: tally.emitted as f64 * vp + sw.volume_in(),
            output: outflow.iter().map(|&o| o as f64).sum::<f64>() + exchange.left,
            exchanged: exchange.handed,
            stranded: exchange.stranded,
        };
        let mut entry = crate::shallow::bake::entry(frame, sw.time(), &pts, v_sw, ke_sw, pe_sw);
        entry.bbox = Bounds::of(&pts.positions);
        entry.max_speed = entry.max_speed.max(flip_entry.max_speed);
        entry.fluid_volume = flip_entry.fluid_volume + v_sw;
        entry.spray_volume = flip_entry.spray_volume;
        entry.kinetic_energy = ke_sw + e.kinetic;
        entry.potential_energy = pe_sw + e.potential;
        entry.substeps = substeps;
        let domain = v.flip + v.shallow;
        for (k, x) in [
            ("volume_domain", domain),
            ("volume_in", v.input),
            ("volume_out", v.output),
            // What the bookkeeping leaves unexplained: the f32 rounding of
            // the 2D grid and of the exchange's rates, and any water that
            // landed in a closed 2D cell.
            ("volume_error", domain - start - v.input + v.output),
            ("volume_flip", v.flip),
            ("volume_shallow", v.shallow),
            ("volume_exchanged", v.exchanged),
            ("volume_stranded", v.stranded),
            ("shallow_steps", (sw.steps() - sw0) as f64),
        ] {
            entry.extra.insert(k.into(), serde_json::json!(x));
        }
        writer.write_frame(entry.clone(), &pts)?;
        if scene.output.mesh {
            let fm = crate::mesh::mesh_points(&flip_points, &fscene.mesh, &mesh_ctx);
            let sm = crate::shallow::bake::surface(&state, &sw.raster, h_dry);
            let mesh = join_meshes(fm, shift, sm);
            let (rel, tris) = crate::mesh::output::write_mesh_file(writer.dir(), frame, &mesh)?;
            writer.set_mesh(frame, rel, tris)?;
        }
        summary.frames = frame;
        summary.particles = summary.particles.max(flip_points.len() as u32);
        summary.substeps += substeps as u64;
        summary.particle_steps += substeps as u64 * flip.particle_count() as u64;
        on_frame(&FrameReport {
            entry,
            wall_seconds: t0.elapsed().as_secs_f64(),
            pressure_iterations_total: 0,
        });
        if stop.load(Ordering::SeqCst) && frame < scene.output.frames {
            return Err(Error::Interrupted);
        }
    }
    if let Some(rec) = &flood {
        rec.write(&mut writer)?;
    }
    summary.wall_seconds = started.elapsed().as_secs_f64();
    Ok(summary)
}
