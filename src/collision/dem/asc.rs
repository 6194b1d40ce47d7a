//! ESRI ASCII grids (`.asc`) as DEMs: a header of `key value` lines (`ncols`,
//! `nrows`, `xllcorner` or `xllcenter`, `yllcorner` or `yllcenter`,
//! `cellsize`, optional `NODATA_value`, keys in any case and order), then
//! `nrows` x `ncols` numbers, north row first. A `.prj` beside the file
//! (`valley.prj` for `valley.asc`) gives its reference system.

use super::{Crs, Dem};
use crate::error::DemError;
use std::path::Path;

/// The file as written: values north row first, NODATA cells as given.
#[derive(Debug, Clone, PartialEq)]
pub struct AscFile {
    pub ncols: usize,
    pub nrows: usize,
    /// Lower-left corner of the lower-left cell (converted from `*llcenter`).
    pub xllcorner: f64,
    pub yllcorner: f64,
    pub cellsize: f64,
    pub nodata: Option<f64>,
    pub values: Vec<f64>,
}

/// A problem in the text: the header field or `line N` at fault, and what.
pub type ParseError = (String, String);

const KEYS: [&str; 8] = [
    "ncols",
    "nrows",
    "xllcorner",
    "xllcenter",
    "yllcorner",
    "yllcenter",
    "cellsize",
    "nodata_value",
];

/// Parses the text of an ESRI ASCII grid. Every number must be finite: a
/// `nan` or `inf` cell is refused (missing cells are marked with
/// `NODATA_value`), naming its line.
pub fn parse(text: &str) -> Result<AscFile, ParseError> {
    let mut header: Vec<(String, f64, usize)> = Vec::new();
    let mut values = Vec::new();
    let mut in_body = false;
    for (n, line) in text.lines().enumerate() {
        let line_no = n + 1;
        let mut tokens = line.split_ascii_whitespace().peekable();
        let Some(first) = tokens.peek().copied() else {
            continue;
        };
        let starts_alpha = first
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_alphabetic());
        let is_number_word = ["nan", "inf", "infinity"]
            .contains(&first.to_ascii_lowercase().trim_start_matches(['+', '-']));
        if !in_body && starts_alpha && !is_number_word {
            let key = first.to_ascii_lowercase();
            if !KEYS.contains(&key.as_str()) {
                return Err((
                    format!("line {line_no}"),
                    format!("unknown header key '{first}' (expected one of ncols, nrows, xllcorner|xllcenter, yllcorner|yllcenter, cellsize, NODATA_value)"),
                ));
            }
            tokens.next();
            let v = tokens
                .next()
                .ok_or((key.clone(), format!("line {line_no}: has no value")))?;
            let x: f64 = v.parse().map_err(|_| {
                (
                    key.clone(),
                    format!("line {line_no}: '{v}' is not a number"),
                )
            })?;
            if !x.is_finite() {
                return Err((key, format!("line {line_no}: must be finite, got {v}")));
            }
            if let Some(extra) = tokens.next() {
                return Err((
                    key,
                    format!("line {line_no}: unexpected '{extra}' after the value"),
                ));
            }
            if header.iter().any(|(k, _, _)| *k == key) {
                return Err((key, format!("line {line_no}: given twice")));
            }
            header.push((key, x, line_no));
            continue;
        }
        in_body = true;
        for t in tokens {
            let v: f64 = t
                .parse()
                .map_err(|_| (format!("line {line_no}"), format!("'{t}' is not a number")))?;
            if !v.is_finite() {
                return Err((
                    format!("line {line_no}"),
                    format!("cell value {t} is not finite; mark missing cells with NODATA_value"),
                ));
            }
            values.push(v);
        }
    }
    let get = |k: &str| {
        header
            .iter()
            .find(|(key, _, _)| key == k)
            .map(|h| (h.1, h.2))
    };
    let need = |k: &str| get(k).ok_or((k.to_string(), "missing from the header".to_string()));
    let count = |k: &str| -> Result<usize, ParseError> {
        let (v, line) = need(k)?;
        if v < 1.0 || v.fract() != 0.0 || v > 1e8 {
            return Err((
                k.into(),
                format!("line {line}: must be a whole number of cells >= 1, got {v}"),
            ));
        }
        Ok(v as usize)
    };
    let ncols = count("ncols")?;
    let nrows = count("nrows")?;
    let (cellsize, cs_line) = need("cellsize")?;
    if cellsize <= 0.0 {
        return Err((
            "cellsize".into(),
            format!("line {cs_line}: must be positive, got {cellsize}"),
        ));
    }
    let corner = |c: &str, m: &str| -> Result<f64, ParseError> {
        match (get(c), get(m)) {
            (Some((v, _)), None) => Ok(v),
            (None, Some((v, _))) => Ok(v - 0.5 * cellsize),
            (Some(_), Some(_)) => Err((c.into(), format!("give {c} or {m}, not both"))),
            (None, None) => Err((c.into(), format!("missing from the header (or {m})"))),
        }
    };
    let xllcorner = corner("xllcorner", "xllcenter")?;
    let yllcorner = corner("yllcorner", "yllcenter")?;
    if values.len() != ncols * nrows {
        return Err((
            "ncols, nrows".into(),
            format!(
                "the header promises {ncols} x {nrows} = {} values but the body holds {}",
                ncols * nrows,
                values.len()
            ),
        ));
    }
    Ok(AscFile {
        ncols,
        nrows,
        xllcorner,
        yllcorner,
        cellsize,
        nodata: get("nodata_value").map(|h| h.0),
        values,
    })
}

/// Reads an `.asc` DEM and the `.prj` beside it, if any.
pub fn read(path: &Path) -> Result<Dem, DemError> {
    let text = std::fs::read_to_string(path).map_err(|source| DemError::Read {
        path: path.to_owned(),
        source,
    })?;
    let f = parse(&text).map_err(|(field, m)| DemError::invalid(path, field, m))?;
    let (nx, ny) = (f.ncols, f.nrows);
    let mut z = vec![0.0; nx * ny];
    for r in 0..ny {
        for i in 0..nx {
            let v = f.values[r * nx + i];
            z[(ny - 1 - r) * nx + i] = if f.nodata == Some(v) { f64::NAN } else { v };
        }
    }
    Ok(Dem {
        ncols: nx,
        nrows: ny,
        x0: f.xllcorner + 0.5 * f.cellsize,
        y0: f.yllcorner + 0.5 * f.cellsize,
        dx: f.cellsize,
        dy: f.cellsize,
        z,
        crs: Crs::from_prj_beside(path)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const OK: &str = "ncols 3\nnrows 2\nxllcenter 10\nYLLCORNER 20\ncellsize 2\nNODATA_value -9999\n1 2 3\n4 -9999 6\n";

    #[test]
    fn header_keys_in_any_case_and_centres_become_corners() {
        let f = parse(OK).unwrap();
        assert_eq!(
            (f.ncols, f.nrows, f.xllcorner, f.yllcorner),
            (3, 2, 9.0, 20.0)
        );
        assert_eq!(f.nodata, Some(-9999.0));
        assert_eq!(f.values[4], -9999.0);
    }

    #[test]
    fn bad_text_names_the_field_or_line() {
        let cases = [
            (OK.replace("ncols 3\n", ""), "ncols"),
            (OK.replace("cellsize 2", "cellsize -2"), "cellsize"),
            (OK.replace("ncols 3", "ncols 2.5"), "ncols"),
            (OK.replace("4 -9999 6", "4 nan 6"), "line 8"),
            (OK.replace("4 -9999 6", "4 x 6"), "line 8"),
            (OK.replace("4 -9999 6", "4 6"), "ncols, nrows"),
            (OK.replace("xllcenter", "xllcentre"), "line 3"),
            (
                OK.replace("YLLCORNER 20", "yllcorner 20\nyllcenter 21"),
                "yllcorner",
            ),
        ];
        for (text, want) in cases {
            let (field, message) = parse(&text).unwrap_err();
            assert!(field.contains(want), "{want}: got {field}: {message}");
        }
    }
}
