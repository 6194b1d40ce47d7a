//! Writes the flood products into a cache's `flood/` folder and lists them in
//! `cache.json`, every file atomically, the manifest last, so a reader that
//! finds `flood` in the manifest finds every file it names.

use super::asc::save_asc;
use super::gauges::{save_csv, GaugeRecorder};
use super::maps::save_map;
use super::raster::{FloodAccumulator, Layer};
use crate::cache::atomic::write_atomic;
use crate::cache::Cache;
use crate::error::{CacheError, Result};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// Key of the products in `cache.json`.
pub use crate::cache::manifest::FLOOD_KEY as MANIFEST_KEY;

/// `flood/flood.json`: the headline figures and the files written.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct FloodSummary {
    pub units: BTreeMap<String, String>,
    pub threshold_m: f64,
    /// Columns whose maximum depth exceeded the threshold, times cell_size^2.
    pub flooded_area_m2: f64,
    pub flooded_columns: u64,
    pub max_depth_m: f64,
    /// Over wet samples.
    pub max_speed_m_s: f64,
    pub max_hazard_m2_s: f64,
    /// Latest first-wet time over the flooded columns (null if none flooded).
    pub last_arrival_s: Option<f64>,
    pub samples: u64,
    /// First sample time and end of the last sample's interval.
    pub time_span_s: Option<[f64; 2]>,
    pub ncols: u32,
    pub nrows: u32,
    pub xllcorner: f64,
    pub yllcorner: f64,
    pub cellsize: f64,
    /// Product name -> path relative to the cache folder (as in the manifest).
    pub files: BTreeMap<String, String>,
    pub gauges: Vec<GaugeSummary>,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct GaugeSummary {
    pub name: String,
    pub x: f64,
    pub y: f64,
    pub file: String,
    pub max_depth_m: f64,
}

/// Computes the summary of `acc` and `gauges` without writing anything.
pub fn summarize(acc: &FloodAccumulator, gauges: &GaugeRecorder) -> FloodSummary {
    let g = acc.grid();
    let n = acc.max_depth().len();
    let flooded: Vec<usize> = (0..n).filter(|&c| acc.is_flooded(c)).collect();
    let fmax = |v: Vec<f32>| {
        v.into_iter()
            .filter(|x| x.is_finite())
            .fold(0f64, |a, b| a.max(b as f64))
    };
    let mut files = BTreeMap::new();
    files.insert("summary".to_string(), "flood/flood.json".to_string());
    for l in Layer::ALL {
        files.insert(l.name().to_string(), format!("flood/{}.asc", l.name()));
        files.insert(
            format!("{}_png", l.name()),
            format!("flood/{}.png", l.name()),
        );
    }
    let units = [
        ("length", "m"),
        ("time", "s"),
        ("speed", "m/s"),
        ("hazard", "m2/s"),
        ("area", "m2"),
    ]
    .iter()
    .map(|(k, v)| (k.to_string(), v.to_string()))
    .collect();
    FloodSummary {
        units,
        threshold_m: acc.threshold(),
        flooded_area_m2: flooded.len() as f64 * g.cell_size * g.cell_size,
        flooded_columns: flooded.len() as u64,
        max_depth_m: fmax(acc.layer(Layer::MaxDepth)),
        max_speed_m_s: fmax(acc.layer(Layer::MaxSpeed)),
        max_hazard_m2_s: fmax(acc.layer(Layer::MaxHazard)),
        last_arrival_s: flooded
            .iter()
            .filter_map(|&c| acc.arrival(c))
            .reduce(f64::max),
        samples: acc.samples(),
        time_span_s: acc.span().map(|(a, b)| [a, b]),
        ncols: g.dims[0],
        nrows: g.dims[1],
        xllcorner: g.origin[0],
        yllcorner: g.origin[1],
        cellsize: g.cell_size,
        files,
        gauges: gauges
            .series()
            .iter()
            .map(|s| GaugeSummary {
                name: s.gauge.name.clone(),
                x: s.gauge.x,
                y: s.gauge.y,
                file: format!("flood/gauges/{}.csv", s.gauge.name),
                max_depth_m: s.max_depth() as f64,
            })
            .collect(),
    }
}

/// The `flood` entry of `cache.json`: the summary's file list plus gauges.
pub fn manifest_entry(summary: &FloodSummary) -> serde_json::Value {
    let mut m = serde_json::Map::new();
    for (k, v) in &summary.files {
        m.insert(k.clone(), v.clone().into());
    }
    let gauges: serde_json::Map<String, serde_json::Value> = summary
        .gauges
        .iter()
        .map(|g| (g.name.clone(), g.file.clone().into()))
        .collect();
    m.insert("gauges".into(), gauges.into());
    m.into()
}

/// Writes `flood/` in `cache_dir` and lists it in the manifest, keeping every
/// other manifest field. Gauge CSVs of an earlier run are removed first so
/// the folder holds only what the manifest lists.
pub fn write_products(
    cache_dir: &Path,
    acc: &FloodAccumulator,
    gauges: &GaugeRecorder,
) -> Result<FloodSummary> {
    let dir = cache_dir.join("flood");
    std::fs::create_dir_all(&dir).map_err(|e| CacheError::io(&dir, e))?;
    let summary = summarize(acc, gauges);
    for l in Layer::ALL {
        save_asc(
            &dir.join(format!("{}.asc", l.name())),
            acc.grid(),
            &acc.layer(l),
        )?;
        save_map(&dir.join(format!("{}.png", l.name())), acc, l)?;
    }
    let gdir = dir.join("gauges");
    if gdir.is_dir() {
        std::fs::remove_dir_all(&gdir).map_err(|e| CacheError::io(&gdir, e))?;
    }
    if !gauges.is_empty() {
        std::fs::create_dir_all(&gdir).map_err(|e| CacheError::io(&gdir, e))?;
        for s in gauges.series() {
            save_csv(&gdir.join(format!("{}.csv", s.gauge.name)), s)?;
        }
    }
    let path = dir.join("flood.json");
    let text = serde_json::to_vec_pretty(&summary)
        .map_err(|e| CacheError::format(&path, e.to_string()))?;
    write_atomic(&path, &text)?;
    list_in_manifest(cache_dir, manifest_entry(&summary))?;
    Ok(summary)
}

/// Rewrites `cache.json` with `entry` under [`MANIFEST_KEY`]. The manifest is
/// read as our type, whose `extra` map carries fields this version does not
/// know, so nothing else changes.
fn list_in_manifest(cache_dir: &Path, entry: serde_json::Value) -> Result<(), CacheError> {
    let mut m = Cache::open(cache_dir)?.manifest;
    m.extra.insert(MANIFEST_KEY.into(), entry);
    m.write(cache_dir)
}
