//! ESRI ASCII grids (`.asc`), the raster format every GIS reads: a six-line
//! header then one text row per grid row, north (largest y) first.

use super::raster::NODATA;
use crate::cache::atomic::write_atomic_with;
use crate::error::CacheError;
use crate::grid::Grid;
use std::io::Write;
use std::path::Path;

/// A parsed `.asc` file; `values` are row-major, north row first.
#[derive(Debug, Clone, PartialEq)]
pub struct AscGrid {
    pub ncols: usize,
    pub nrows: usize,
    pub xllcorner: f64,
    pub yllcorner: f64,
    pub cellsize: f64,
    pub nodata: f64,
    pub values: Vec<f64>,
}

impl AscGrid {
    /// Value of column (i, j) in simulation order (j = 0 is the south row).
    pub fn at(&self, i: usize, j: usize) -> Option<f64> {
        if i >= self.ncols || j >= self.nrows {
            return None;
        }
        self.values
            .get((self.nrows - 1 - j) * self.ncols + i)
            .copied()
    }
}

/// Writes one value per column (x fastest, south row first, as the grid
/// stores them) in ESRI order; `lower_left` is the world position of the
/// grid's lower-left corner, written with every digit an f64 holds (Rust's
/// shortest round-trip form), so UTM coordinates survive exactly.
pub fn write_asc(
    w: &mut impl Write,
    grid: &Grid,
    lower_left: [f64; 2],
    values: &[f32],
) -> std::io::Result<()> {
    let (nx, ny) = (grid.dims[0] as usize, grid.dims[1] as usize);
    writeln!(w, "ncols {nx}")?;
    writeln!(w, "nrows {ny}")?;
    writeln!(w, "xllcorner {}", lower_left[0])?;
    writeln!(w, "yllcorner {}", lower_left[1])?;
    writeln!(w, "cellsize {}", grid.cell_size)?;
    writeln!(w, "NODATA_value {}", NODATA)?;
    let mut line = String::new();
    for j in (0..ny).rev() {
        line.clear();
        for i in 0..nx {
            let v = values.get(j * nx + i).copied().unwrap_or(NODATA);
            let v = if v.is_finite() { v } else { NODATA };
            if i > 0 {
                line.push(' ');
            }
            line.push_str(&v.to_string());
        }
        line.push('\n');
        w.write_all(line.as_bytes())?;
    }
    Ok(())
}

pub fn save_asc(
    path: &Path,
    grid: &Grid,
    lower_left: [f64; 2],
    values: &[f32],
) -> Result<(), CacheError> {
    write_atomic_with(path, |w| write_asc(w, grid, lower_left, values))
}

/// Parses an `.asc` file, checking that the header is complete and the body
/// holds exactly `ncols * nrows` numbers.
pub fn read_asc(path: &Path) -> Result<AscGrid, CacheError> {
    let text = std::fs::read_to_string(path).map_err(|e| CacheError::io(path, e))?;
    parse_asc(&text).map_err(|m| CacheError::format(path, m))
}

/// Parses an `.asc` file with the DEM reader's parser (one reading of the
/// format in the program), requiring the `NODATA_value` our rasters carry.
pub fn parse_asc(text: &str) -> Result<AscGrid, String> {
    let f =
        crate::collision::dem::asc::parse(text).map_err(|(field, m)| format!("{field}: {m}"))?;
    Ok(AscGrid {
        ncols: f.ncols,
        nrows: f.nrows,
        xllcorner: f.xllcorner,
        yllcorner: f.yllcorner,
        cellsize: f.cellsize,
        nodata: f.nodata.ok_or("NODATA_value: missing from the header")?,
        values: f.values,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn north_row_first_and_round_trip() {
        let g = Grid {
            origin: [1.0, 2.0, 0.0],
            cell_size: 0.5,
            dims: [2, 2, 1],
        };
        let mut b = Vec::new();
        write_asc(&mut b, &g, [1.0, 2.0], &[1.0, 2.0, 3.0, NODATA]).unwrap();
        let text = String::from_utf8(b).unwrap();
        assert!(text.starts_with("ncols 2\nnrows 2\nxllcorner 1\nyllcorner 2\ncellsize 0.5\nNODATA_value -9999\n3 -9999\n1 2\n"), "{text}");
        let a = parse_asc(&text).unwrap();
        assert_eq!(
            (a.at(0, 0), a.at(1, 1), a.at(2, 0)),
            (Some(1.0), Some(-9999.0), None)
        );
        assert!(parse_asc(&text.replace("1 2\n", "1\n")).is_err());
    }
}
