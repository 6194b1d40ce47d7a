//! Terrain from a digital elevation model (DEM): a raster of ground
//! elevations read from an ESRI ASCII grid (`asc`) or a GeoTIFF (`geotiff`),
//! with its coordinate reference system (`crs`), turned into solid cells and
//! a signed distance field straight from the heightfield (`terrain`), never
//! through triangles in memory. docs/collision.md gives the rules.

pub mod asc;
pub mod crs;
pub mod geotiff;
pub mod roughness;
pub mod terrain;

pub use crs::Crs;

use crate::error::DemError;
use std::path::Path;

/// A georeferenced elevation raster, in world coordinates (f64 metres).
#[derive(Debug, Clone, PartialEq)]
pub struct Dem {
    pub ncols: usize,
    pub nrows: usize,
    /// World x, y of the centre of the south-west sample (column 0 of the
    /// south row).
    pub x0: f64,
    pub y0: f64,
    /// Sample spacing along x and y, metres (an ESRI grid has one `cellsize`).
    pub dx: f64,
    pub dy: f64,
    /// Elevations, x fastest, **south row first**; NaN marks NODATA until
    /// [`Dem::fill_nodata`] replaces it.
    pub z: Vec<f64>,
    /// The reference system, when the file or a sibling `.prj` gives one.
    pub crs: Option<Crs>,
}

impl Dem {
    /// Reads `path` by its extension: `.asc` (ESRI ASCII grid, with a
    /// sibling `.prj` if there is one) or `.tif` / `.tiff` (GeoTIFF); NODATA
    /// cells are filled (see [`Dem::fill_nodata`]). Returns the DEM and how
    /// many cells were filled.
    pub fn load(path: &Path) -> Result<(Dem, usize), DemError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let mut dem = match ext.as_deref() {
            Some("asc") => asc::read(path)?,
            Some("tif") | Some("tiff") => geotiff::read(path)?,
            _ => {
                return Err(DemError::invalid(
                    path,
                    "file name",
                    "a DEM must be an ESRI ASCII grid (.asc) or a GeoTIFF (.tif, .tiff)",
                ))
            }
        };
        let filled = dem.fill_nodata(path)?;
        Ok((dem, filled))
    }

    /// World extent of the raster's cells: (min x, min y, max x, max y),
    /// half a sample beyond the outer sample centres.
    pub fn extent(&self) -> [f64; 4] {
        [
            self.x0 - 0.5 * self.dx,
            self.y0 - 0.5 * self.dy,
            self.x0 + (self.ncols as f64 - 0.5) * self.dx,
            self.y0 + (self.nrows as f64 - 0.5) * self.dy,
        ]
    }

    /// The NODATA rule: a NODATA cell takes the mean of its valid
    /// 8-neighbours, in passes (each pass reads the previous one's values)
    /// until none is left, so holes are closed from their rims inwards and
    /// water cannot drain through a gap in the data. A raster with no valid
    /// cell at all is an error. Returns the number of cells filled.
    pub fn fill_nodata(&mut self, path: &Path) -> Result<usize, DemError> {
        let missing = self.z.iter().filter(|v| v.is_nan()).count();
        if missing == 0 {
            return Ok(0);
        }
        if missing == self.z.len() {
            return Err(DemError::invalid(
                path,
                "NODATA_value",
                "every cell is NODATA: there is no ground to build",
            ));
        }
        let (nx, ny) = (self.ncols as i64, self.nrows as i64);
        loop {
            let prev = self.z.clone();
            let mut left = 0;
            for j in 0..ny {
                for i in 0..nx {
                    let c = (i + nx * j) as usize;
                    if !prev[c].is_nan() {
                        continue;
                    }
                    let (mut sum, mut n) = (0.0, 0);
                    for dj in -1..=1 {
                        for di in -1..=1 {
                            let (a, b) = (i + di, j + dj);
                            if (di, dj) != (0, 0) && a >= 0 && b >= 0 && a < nx && b < ny {
                                let v = prev[(a + nx * b) as usize];
                                if !v.is_nan() {
                                    sum += v;
                                    n += 1;
                                }
                            }
                        }
                    }
                    if n > 0 {
                        self.z[c] = sum / n as f64;
                    } else {
                        left += 1;
                    }
                }
            }
            if left == 0 {
                return Ok(missing);
            }
        }
    }
}
