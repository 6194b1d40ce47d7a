//! `flip inspect`: what a cache holds, frame by frame, and whether every file
//! keeps the contract of docs/cache-format.md.

pub mod plot;
pub mod report;
pub mod stats;
pub mod validate;

use crate::cache::{Cache, FrameEntry};
use crate::error::{CacheError, Result};
use crate::grid::Grid;
use rayon::prelude::*;
use report::{FrameRow, Report, Summary};
use stats::Obstacles;
use std::path::Path;
use validate::Problem;

pub use report::table;

/// Total bytes of the files under `dir`.
fn disk_size(dir: &Path) -> u64 {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return 0;
    };
    rd.flatten()
        .map(|e| match e.file_type() {
            Ok(t) if t.is_dir() => disk_size(&e.path()),
            Ok(t) if t.is_file() => e.metadata().map(|m| m.len()).unwrap_or(0),
            _ => 0,
        })
        .sum()
}

/// The cache's obstacles from each time they change (t = 0, then each
/// `remove_at`), rebuilt from its scene so that the volume is measured as
/// the bake measured it; empty when the scene or its files cannot be read
/// (the volume is then measured without obstacles).
fn obstacles(cache: &Cache) -> Vec<(f64, Option<Obstacles>)> {
    let Ok(scene) = cache.scene() else {
        return Vec::new();
    };
    let mut times = vec![0.0];
    times.extend(crate::collision::removal_times(&scene));
    let mut out = Vec::new();
    for t in times {
        let Ok(f) = cache.solids_at(&scene, None, t) else {
            return Vec::new();
        };
        let cut = f.density_scale.iter().any(|&k| k != 1.0);
        let o = (f.solid_count() > 0 || cut).then(|| Obstacles {
            closed: f.closed(),
            scale: f.density_scale,
        });
        out.push((t, o));
    }
    out
}

/// The obstacles standing at time `t` (None: none, or unknown).
fn standing(at: &[(f64, Option<Obstacles>)], t: f64) -> Option<&Obstacles> {
    at.iter()
        .rev()
        .find(|(from, _)| *from <= t)
        .and_then(|(_, o)| o.as_ref())
}

/// How a frame's points are measured: as particles (the FLIP engine), or as
/// the wet cells of a shallow-water grid on its bed.
#[derive(Clone, Copy)]
enum Measure<'a> {
    Particles(Option<&'a Obstacles>),
    Cells(&'a [f32], f64),
}

impl Measure<'_> {
    fn of(&self, f: &crate::frame::PointFrame, grid: &Grid, ppc: u32) -> stats::Measured {
        match *self {
            Measure::Particles(o) => stats::measure(f, grid, ppc, o),
            Measure::Cells(bed, dx) => stats::measure_cells(f, bed, dx),
        }
    }
}

fn row(
    dir: &Path,
    e: &FrameEntry,
    grid: &Grid,
    ppc: u32,
    how: Measure,
) -> (FrameRow, Vec<Problem>) {
    let (frame, mut problems) = validate::read_frame(dir, e);
    let measured = frame.map(|f| {
        problems.extend(validate::check_points(&f, e, grid));
        let m = how.of(&f, grid, ppc);
        if problems.is_empty() {
            problems.extend(validate::check_summary(&m, e));
        }
        m
    });
    problems.extend(validate::check_mesh(dir, e));
    problems.extend(validate::check_whitewater(dir, e));
    let row = FrameRow {
        frame: e.frame,
        time: e.time,
        points: e.points.clone(),
        count: e.count,
        bytes: std::fs::metadata(dir.join(&e.points)).ok().map(|m| m.len()),
        substeps: e.substeps,
        pressure_iterations: e.pressure_iterations,
        pressure_residual: e.pressure_residual,
        fluid_volume_m3: e.fluid_volume,
        mechanical_energy_j: (e.kinetic_energy != 0.0 || e.potential_energy != 0.0)
            .then_some(e.kinetic_energy + e.potential_energy),
        measured,
    };
    (row, problems)
}

/// Inspects the cache in `dir`: every listed frame, or only `only`.
pub fn inspect(dir: &Path, only: Option<u32>) -> Result<Report> {
    let cache = Cache::open(dir)?;
    let m = &cache.manifest;
    let grid = cache.grid;
    let ppc = cache.particles_per_cell();
    let entries: Vec<&FrameEntry> = match only {
        Some(n) => vec![m.frame(n).ok_or_else(|| {
            CacheError::format(
                cache.manifest_path(),
                format!("frame {n} is not in the cache"),
            )
        })?],
        None => m.frames.iter().collect(),
    };
    // A shallow-water cache's points are cells on its bed (rebuilt from the
    // bundled scene; without it, measured as particles would be wrong, so
    // its volume is then left unmeasured).
    let shallow = crate::shallow::from_cache::is_shallow(&cache);
    // A coupled cache's points are particles and cells: no one measure
    // holds for both, so its volume is left unmeasured (its frames carry
    // the bake's own bookkeeping).
    let coupled = crate::shallow::from_cache::is_coupled(&cache);
    let raster = if shallow {
        cache
            .scene()
            .ok()
            .and_then(|s| crate::shallow::from_cache::raster(&cache, &s, None).ok())
    } else {
        None
    };
    let solids = if shallow || coupled {
        Vec::new()
    } else {
        obstacles(&cache)
    };
    let how = |t: f64| match &raster {
        Some(r) => Some(Measure::Cells(
            crate::shallow::from_cache::bed_at(r, t),
            r.dx,
        )),
        None if shallow || coupled => None,
        None => Some(Measure::Particles(standing(&solids, t))),
    };
    let mut problems = validate::check_manifest(m);
    problems.extend(validate::check_listed_files(dir, m));
    let results: Vec<(FrameRow, Vec<Problem>)> = entries
        .par_iter()
        .map(|e| match how(e.time) {
            Some(h) => row(dir, e, &grid, ppc, h),
            None => {
                let (mut r, p) = row(dir, e, &grid, ppc, Measure::Particles(None));
                r.measured = None;
                (r, p)
            }
        })
        .collect();
    let mut frames = Vec::with_capacity(results.len());
    for (r, p) in results {
        frames.push(r);
        problems.extend(p);
    }
    if only.is_some() {
        problems.retain(|p| p.frame.is_none() || p.frame == only);
    }
    // Drift is against frame 1, measured again when it is not among the rows.
    let reference = match frames.iter().find(|f| f.frame == 1) {
        Some(f) => f.measured.as_ref().map(|x| x.volume_m3),
        None => m
            .frame(1)
            .and_then(|e| validate::read_frame(dir, e).0)
            .and_then(|f| how(0.0).map(|h| h.of(&f, &grid, ppc).volume_m3)),
    };
    let drift = |v: f64| reference.filter(|r| *r > 0.0).map(|r| 100.0 * (v - r) / r);
    let drifts: Vec<f64> = frames
        .iter()
        .filter_map(|f| f.measured.as_ref())
        .filter_map(|x| drift(x.volume_m3))
        .collect();
    let summary = Summary {
        frames: m.frames.len(),
        frame_end: m.frame_end,
        complete: m.complete,
        size_bytes: disk_size(dir),
        volume_drift_percent: frames
            .last()
            .and_then(|f| f.measured.as_ref())
            .and_then(|x| drift(x.volume_m3)),
        max_volume_drift_percent: drifts.iter().map(|d| d.abs()).reduce(f64::max),
        problems: problems.len(),
    };
    Ok(Report {
        cache: dir.display().to_string(),
        fps: m.fps,
        cell_size: m.cell_size,
        grid: m.grid,
        particles_per_cell: ppc,
        particle_mass_kg: crate::metrics::particle_mass(m.cell_size, ppc, stats::WATER_DENSITY),
        frames,
        summary,
        problems,
    })
}
