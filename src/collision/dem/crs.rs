//! The coordinate reference system of a DEM, carried unchanged to every
//! raster the flood products write (a sibling `.prj`) and into the manifest.
//!
//! From an `.asc`: the text of the `.prj` beside it, verbatim (its EPSG code
//! too when the WKT ends in `AUTHORITY["EPSG","N"]`). From a GeoTIFF: the
//! EPSG code of its GeoKeys; for WGS 84 geographic (4326) and WGS 84 / UTM
//! zones (32601-32660, 32701-32760) a WKT is written out here, for any other
//! code only the number is carried (no `.prj`: this program holds no EPSG
//! database, and a wrong WKT would be worse than none).

use crate::error::DemError;
use serde::{Deserialize, Serialize};
use std::path::Path;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Crs {
    /// Well-known text, as a `.prj` holds it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wkt: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub epsg: Option<u32>,
    /// Where it came from (`valley.prj`, `GeoTIFF GeoKeys`).
    pub source: String,
}

impl Crs {
    /// The `.prj` beside `dem` (same stem), if there is one; an empty one is
    /// taken as none.
    pub fn from_prj_beside(dem: &Path) -> Result<Option<Crs>, DemError> {
        let prj = dem.with_extension("prj");
        if !prj.is_file() {
            return Ok(None);
        }
        let text = std::fs::read_to_string(&prj).map_err(|source| DemError::Read {
            path: prj.clone(),
            source,
        })?;
        let wkt = text.trim();
        if wkt.is_empty() {
            return Ok(None);
        }
        let name = prj
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        Ok(Some(Crs {
            wkt: Some(wkt.to_owned()),
            epsg: epsg_of_wkt(wkt),
            source: name,
        }))
    }

    /// A CRS from an EPSG code (GeoTIFF GeoKeys), with a WKT where known.
    pub fn from_epsg(code: u32) -> Crs {
        Crs {
            wkt: wkt_of_epsg(code),
            epsg: Some(code),
            source: "GeoTIFF GeoKeys".into(),
        }
    }
}

/// The code of the WKT's outermost `AUTHORITY["EPSG","N"]` (the last one).
pub fn epsg_of_wkt(wkt: &str) -> Option<u32> {
    let key = "AUTHORITY[\"EPSG\",\"";
    let at = wkt.rfind(key)? + key.len();
    let rest = &wkt[at..];
    rest[..rest.find('"')?].parse().ok()
}

const WGS84: &str = r#"GEOGCS["WGS 84",DATUM["WGS_1984",SPHEROID["WGS 84",6378137,298.257223563,AUTHORITY["EPSG","7030"]],AUTHORITY["EPSG","6326"]],PRIMEM["Greenwich",0,AUTHORITY["EPSG","8901"]],UNIT["degree",0.0174532925199433,AUTHORITY["EPSG","9122"]],AUTHORITY["EPSG","4326"]]"#;

/// WKT (OGC WKT 1, as GDAL writes a `.prj`) of WGS 84 and its UTM zones.
pub fn wkt_of_epsg(code: u32) -> Option<String> {
    if code == 4326 {
        return Some(WGS84.to_owned());
    }
    let (zone, south) = match code {
        32601..=32660 => (code - 32600, false),
        32701..=32760 => (code - 32700, true),
        _ => return None,
    };
    let meridian = 6 * zone as i32 - 183;
    let (hemi, northing) = if south { ("S", 10_000_000) } else { ("N", 0) };
    Some(format!(
        r#"PROJCS["WGS 84 / UTM zone {zone}{hemi}",{WGS84},PROJECTION["Transverse_Mercator"],PARAMETER["latitude_of_origin",0],PARAMETER["central_meridian",{meridian}],PARAMETER["scale_factor",0.9996],PARAMETER["false_easting",500000],PARAMETER["false_northing",{northing}],UNIT["metre",1,AUTHORITY["EPSG","9001"]],AXIS["Easting",EAST],AXIS["Northing",NORTH],AUTHORITY["EPSG","{code}"]]"#
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utm_wkt_names_its_zone_and_code() {
        let w = wkt_of_epsg(32632).unwrap();
        assert!(w.starts_with("PROJCS[\"WGS 84 / UTM zone 32N\""), "{w}");
        assert!(w.contains("\"central_meridian\",9]"), "{w}");
        assert_eq!(epsg_of_wkt(&w), Some(32632));
        assert!(wkt_of_epsg(32733).unwrap().contains("10000000"));
        assert_eq!(wkt_of_epsg(2056), None);
    }
}
