//! Flood products after the fact, from a finished (or interrupted) cache at
//! frame resolution: every listed frame is one sample standing for 1/fps.

use super::columns::{columns_from_points, ground_from_solid};
use super::gauges::GaugeRecorder;
use super::products::{write_products, FloodSummary};
use super::raster::FloodAccumulator;
use crate::cache::Cache;
use crate::error::{CacheError, Result};
use crate::grid::Grid;
use crate::scene::Scene;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// Manifest field a bake may set to the folder of its scene file, so STL
/// paths (relative to the scene) still resolve when the cache is read later.
pub const SCENE_DIR_KEY: &str = "scene_dir";

/// Frames read at once: enough to keep every core busy, few enough that
/// memory stays at a handful of frames.
const BATCH: usize = 8;

/// Where the scene's relative STL paths are resolved: `explicit` if given,
/// else the manifest's `scene_dir`, else the folder holding the cache.
pub fn scene_dir(cache: &Cache, explicit: Option<&Path>) -> PathBuf {
    if let Some(d) = explicit {
        return d.to_owned();
    }
    if let Some(d) = cache
        .manifest
        .extra
        .get(SCENE_DIR_KEY)
        .and_then(|v| v.as_str())
    {
        return PathBuf::from(d);
    }
    let abs = std::fs::canonicalize(&cache.dir).unwrap_or_else(|_| cache.dir.clone());
    abs.parent().map(Path::to_owned).unwrap_or(abs)
}

/// The grid the manifest describes (what the frames were simulated on).
pub fn manifest_grid(cache: &Cache) -> Grid {
    let m = &cache.manifest;
    Grid {
        origin: m.domain.min,
        cell_size: m.cell_size,
        dims: m.grid,
    }
}

/// Computes and writes the flood products of the cache in `dir`.
/// `threshold` overrides the scene's `flood.threshold`.
pub fn floodmap(
    dir: &Path,
    threshold: Option<f64>,
    explicit_scene_dir: Option<&Path>,
) -> Result<FloodSummary> {
    let cache = Cache::open(dir)?;
    let manifest_path = dir.join("cache.json");
    let scene: Scene = serde_json::from_value(cache.manifest.scene.clone())
        .map_err(|e| CacheError::format(&manifest_path, format!("scene: {e}")))?;
    // A hand-edited manifest must not size the grids below.
    scene.validate(&manifest_path)?;
    let grid = manifest_grid(&cache);
    let field = crate::collision::build(&scene, &scene_dir(&cache, explicit_scene_dir))?;
    if field.grid.dims != grid.dims {
        return Err(CacheError::format(
            &manifest_path,
            format!(
                "the scene's grid {:?} differs from the manifest's {:?}",
                field.grid.dims, grid.dims
            ),
        )
        .into());
    }
    let threshold = threshold.unwrap_or(scene.flood.threshold);
    let ppc = scene.physics.particles_per_cell;
    let dt = 1.0 / cache.manifest.fps;
    let mut acc = FloodAccumulator::new(grid, ground_from_solid(&field), threshold);
    let mut gauges = GaugeRecorder::new(&scene.output.gauges, &grid);
    let frames: Vec<(u32, f64)> = cache
        .manifest
        .frames
        .iter()
        .map(|f| (f.frame, f.time))
        .collect();
    for batch in frames.chunks(BATCH) {
        let columns: Vec<_> = batch
            .par_iter()
            .map(|&(n, _)| cache.points(n).map(|p| columns_from_points(&p, &grid, ppc)))
            .collect::<Result<_, CacheError>>()?;
        for (&(_, t), (depth, speed)) in batch.iter().zip(&columns) {
            acc.add_sample(t, dt, depth, speed);
            gauges.add_sample(t, depth, speed);
        }
    }
    write_products(dir, &acc, &gauges)
}
