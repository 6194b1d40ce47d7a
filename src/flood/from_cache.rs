//! Flood products after the fact, from a finished (or interrupted) cache at
//! frame resolution: every listed frame is one sample standing for 1/fps.

use super::columns::{columns_from_points, ground_from_solid};
use super::gauges::GaugeRecorder;
use super::products::{write_products, FloodSummary};
use super::raster::FloodAccumulator;
use crate::cache::Cache;
use crate::error::{CacheError, Result};
use rayon::prelude::*;
use std::path::Path;

/// Frames read at once: enough to keep every core busy, few enough that
/// memory stays at a handful of frames.
const BATCH: usize = 8;

/// Computes and writes the flood products of the cache in `dir`.
/// `threshold` overrides the scene's `flood.threshold`.
pub fn floodmap(
    dir: &Path,
    threshold: Option<f64>,
    explicit_scene_dir: Option<&Path>,
) -> Result<FloodSummary> {
    let cache = Cache::open(dir)?;
    let scene = cache.scene()?;
    let grid = cache.grid;
    let field = cache.solids(&scene, explicit_scene_dir)?;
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
