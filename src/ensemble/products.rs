//! The reduced maps on disk, `maps/` of the ensemble folder: each as ESRI
//! ASCII (`.asc`) with the members' `.prj` beside it, as GeoTIFF (`.tif`)
//! and as a PNG map with its colour bar, title and scale bar, the dry
//! ground in grey from the first member's `ground.asc`. Every file is
//! written atomically, with the writers the bake's own flood maps use.

use super::reduce::{Frame, Reduced};
use crate::cache::atomic::write_atomic;
use crate::collision::dem::crs::{epsg_of_wkt, Crs};
use crate::error::{CacheError, EnsembleError};
use crate::flood::asc::save_asc;
use crate::flood::maps::{render_view, MapView};
use crate::flood::raster::NODATA;
use crate::grid::Grid;
use std::collections::BTreeMap;
use std::path::Path;

/// Folder of the maps, under the ensemble's.
pub const MAPS_DIR: &str = "maps";

/// What the maps are drawn over and labelled with.
pub struct Context<'a> {
    pub frame: &'a Frame,
    pub members: usize,
    /// The members' coordinate reference system (their `.prj`), if any.
    pub wkt: Option<&'a str>,
    /// Ground elevation per column (south row first), for the dry cells.
    pub ground: Option<&'a [f32]>,
}

/// Writes every map of `reduced` under `root/maps/` and returns
/// stem -> relative path of its `.asc`.
pub fn write_maps(
    root: &Path,
    reduced: &Reduced,
    stems: &[String],
    ctx: &Context,
) -> Result<BTreeMap<String, String>, EnsembleError> {
    let dir = root.join(MAPS_DIR);
    std::fs::create_dir_all(&dir).map_err(|e| CacheError::io(&dir, e))?;
    let f = ctx.frame;
    let grid = Grid {
        origin: [0.0; 3],
        cell_size: f.cell_size,
        dims: [f.ncols as u32, f.nrows as u32, 1],
    };
    let crs = ctx.wkt.map(|w| Crs {
        wkt: Some(w.to_string()),
        epsg: epsg_of_wkt(w),
        source: "the members' .prj".into(),
    });
    let flat = vec![0.0f32; f.ncols * f.nrows];
    let ground = ctx.ground.unwrap_or(&flat);
    let n = ctx.members;
    let mut views: Vec<(String, &Vec<f32>, &str, bool)> = Vec::new();
    for (d, m) in &reduced.exceedance {
        views.push((format!("P(max depth > {d} m)"), m, "probability", false));
    }
    for (q, m) in &reduced.depth_quantiles {
        views.push((
            format!("Max depth, {} % quantile (m)", q * 100.0),
            m,
            "m",
            false,
        ));
    }
    for (q, m) in &reduced.arrival_quantiles {
        views.push((
            format!("Arrival time, {} % quantile (s)", q * 100.0),
            m,
            "s",
            true,
        ));
    }
    let mut files = BTreeMap::new();
    for (stem, (title, values, unit, from_min)) in stems.iter().zip(&views) {
        let asc = dir.join(format!("{stem}.asc"));
        save_asc(&asc, &grid, f.lower_left, values)?;
        let tif = asc.with_extension("tif");
        crate::flood::geotiff::save(&tif, &grid, f.lower_left, values, crs.as_ref())?;
        if let Some(w) = ctx.wkt {
            write_atomic(&asc.with_extension("prj"), format!("{w}\n").as_bytes())?;
        }
        let shown: Vec<bool> = values
            .iter()
            .map(|v| *v != NODATA && (*from_min || *v > 0.0))
            .collect();
        let (lo, hi) = values
            .iter()
            .zip(&shown)
            .filter(|(_, s)| **s)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (v, _)| {
                (a.min(*v as f64), b.max(*v as f64))
            });
        let range = if *unit == "probability" {
            (0.0, 1.0)
        } else if !lo.is_finite() {
            (0.0, 1.0)
        } else {
            let lo = if *from_min { lo } else { 0.0 };
            (lo, if hi > lo { hi } else { lo + 1.0 })
        };
        let canvas = render_view(&MapView {
            dims: [f.ncols as u32, f.nrows as u32],
            cell_size: f.cell_size,
            values,
            shown: &shown,
            ground,
            range,
            title: title.clone(),
            subtitle: format!("ensemble of {n} members"),
            unit: if *unit == "probability" { "P" } else { unit },
        });
        canvas.save_png(&asc.with_extension("png"))?;
        files.insert(stem.clone(), format!("{MAPS_DIR}/{stem}.asc"));
    }
    Ok(files)
}
