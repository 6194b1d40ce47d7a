//! Manning's n from a raster on the DEM's own grid (`manning_n_raster`): a
//! land-cover roughness map, as flood engineers carry it beside their DEM.
//! Read like the DEM (ESRI ASCII or GeoTIFF, NODATA filled from the
//! neighbours), required to share the DEM's grid so that no resampling
//! rule has to be guessed, and sampled at the sample nearest each bed
//! cell's centre.

use super::Dem;
use crate::error::DemError;
use crate::grid::Grid;
use std::path::Path;

/// Largest n taken: above it a value is a unit or file mix-up (Manning's n
/// of the roughest floodplain vegetation is about 0.2 s/m^(1/3)).
const N_MAX: f64 = 1.0;

/// Per cell of `grid`, Manning's n of the raster at `path` for the cells
/// in `solid` (NaN elsewhere). `dem` is the terrain the raster must lie on;
/// `world_offset` moves grid-local cell centres back to world coordinates.
pub fn bed_n(
    path: &Path,
    dem: &Dem,
    grid: &Grid,
    world_offset: [f64; 3],
    solid: &[u8],
) -> Result<Vec<f32>, DemError> {
    let (n, _) = Dem::load(path)?;
    let same = |a: f64, b: f64, scale: f64| (a - b).abs() <= 1e-6 * scale.abs().max(1.0);
    let aligned = n.ncols == dem.ncols
        && n.nrows == dem.nrows
        && same(n.dx, dem.dx, dem.dx)
        && same(n.dy, dem.dy, dem.dy)
        && same(n.x0, dem.x0, dem.dx)
        && same(n.y0, dem.y0, dem.dy);
    if !aligned {
        let (a, b) = (n.extent(), dem.extent());
        return Err(DemError::invalid(
            path,
            "manning_n_raster",
            format!(
                "must lie on the DEM's grid: it has {} x {} samples of {} x {} m over [{}, {}]..[{}, {}], the DEM {} x {} of {} x {} m over [{}, {}]..[{}, {}]",
                n.ncols, n.nrows, n.dx, n.dy, a[0], a[1], a[2], a[3],
                dem.ncols, dem.nrows, dem.dx, dem.dy, b[0], b[1], b[2], b[3]
            ),
        ));
    }
    if let Some((k, v)) =
        n.z.iter()
            .enumerate()
            .find(|(_, v)| !(v.is_finite() && (0.0..N_MAX).contains(*v)))
    {
        let (col, row_from_south) = (k % n.ncols, k / n.ncols);
        return Err(DemError::invalid(
            path,
            "manning_n_raster",
            format!(
                "Manning's n must be in [0, {N_MAX}) s/m^(1/3); the sample at column {col}, row {} (from the top) is {v}",
                n.nrows - 1 - row_from_south
            ),
        ));
    }
    let mut out = vec![f32::NAN; grid.cell_count()];
    let d = grid.dims;
    let h = grid.cell_size;
    for k in 0..d[2] {
        for j in 0..d[1] {
            for i in 0..d[0] {
                let c = grid.index(i, j, k);
                if solid[c] == 0 {
                    continue;
                }
                let x = grid.origin[0] + (i as f64 + 0.5) * h + world_offset[0];
                let y = grid.origin[1] + (j as f64 + 0.5) * h + world_offset[1];
                let col = ((x - n.x0) / n.dx).round().clamp(0.0, (n.ncols - 1) as f64) as usize;
                let row = ((y - n.y0) / n.dy).round().clamp(0.0, (n.nrows - 1) as f64) as usize;
                out[c] = n.z[col + n.ncols * row] as f32;
            }
        }
    }
    Ok(out)
}
