//! GeoTIFF DEMs: pixels through the `tiff` crate (one band of any integer or
//! float type, strips or tiles, uncompressed, LZW or Deflate), the
//! georeference from the GeoTIFF tags read here: `ModelPixelScale` +
//! `ModelTiepoint` (or a `ModelTransformation` without rotation),
//! `GTRasterTypeGeoKey` (pixel is area, the default, or point), the EPSG
//! code from `ProjectedCSTypeGeoKey` / `GeographicTypeGeoKey`, and NODATA
//! from GDAL's `GDAL_NODATA` tag.

use super::{Crs, Dem};
use crate::error::DemError;
use std::path::Path;
use tiff::decoder::{Decoder, DecodingResult, Limits};
use tiff::tags::Tag;

const GT_RASTER_TYPE: u16 = 1025;
const GEOGRAPHIC_TYPE: u16 = 2048;
const PROJECTED_CS_TYPE: u16 = 3072;
const PIXEL_IS_POINT: u16 = 2;

/// Reads a single-band GeoTIFF as a DEM.
pub fn read(path: &Path) -> Result<Dem, DemError> {
    let file = std::fs::File::open(path).map_err(|source| DemError::Read {
        path: path.to_owned(),
        source,
    })?;
    let bad = |field: &str, m: String| DemError::invalid(path, field, m);
    let tiff_err = |field: &str| {
        let field = field.to_owned();
        move |e: tiff::TiffError| DemError::invalid(path, field.clone(), e.to_string())
    };
    // The tiff crate's default limits (256 MiB of decoded pixels, 64 M f32
    // samples) keep a corrupt header from asking for all the memory there is.
    let mut dec = Decoder::new(std::io::BufReader::new(file))
        .map_err(tiff_err("TIFF header"))?
        .with_limits(Limits::default());
    let (w, h) = dec.dimensions().map_err(tiff_err("ImageWidth"))?;
    let (nx, ny) = (w as usize, h as usize);
    let samples = dec
        .find_tag_unsigned::<u32>(Tag::SamplesPerPixel)
        .map_err(tiff_err("SamplesPerPixel"))?
        .unwrap_or(1);
    if samples != 1 {
        return Err(bad(
            "SamplesPerPixel",
            format!("{samples} bands; a DEM has one (elevation)"),
        ));
    }
    let f64s = |tag: Tag, name: &str, dec: &mut Decoder<_>| -> Result<Option<Vec<f64>>, DemError> {
        match dec.find_tag(tag).map_err(tiff_err(name))? {
            Some(v) => v.into_f64_vec().map(Some).map_err(tiff_err(name)),
            None => Ok(None),
        }
    };
    let scale = f64s(Tag::ModelPixelScaleTag, "ModelPixelScale", &mut dec)?;
    let tie = f64s(Tag::ModelTiepointTag, "ModelTiepoint", &mut dec)?;
    let transform = f64s(Tag::ModelTransformationTag, "ModelTransformation", &mut dec)?;
    let keys = match dec
        .find_tag(Tag::GeoKeyDirectoryTag)
        .map_err(tiff_err("GeoKeyDirectory"))?
    {
        Some(v) => v.into_u16_vec().map_err(tiff_err("GeoKeyDirectory"))?,
        None => Vec::new(),
    };
    let nodata = match dec
        .find_tag(Tag::GdalNodata)
        .map_err(tiff_err("GDAL_NODATA"))?
    {
        Some(v) => {
            let s = v.into_string().map_err(tiff_err("GDAL_NODATA"))?;
            let s = s.trim_matches(char::from(0)).trim();
            Some(
                s.parse::<f64>()
                    .map_err(|_| bad("GDAL_NODATA", format!("'{s}' is not a number")))?,
            )
        }
        None => None,
    };
    let geokey = |id: u16| -> Option<u16> {
        // Header (version, revision, minor, count), then 4 shorts per key:
        // id, location (0: the value is inline), count, value.
        let count = *keys.get(3)? as usize;
        (0..count).find_map(|k| {
            let e = keys.get(4 + 4 * k..8 + 4 * k)?;
            (e[0] == id && e[1] == 0).then_some(e[3])
        })
    };
    // (pixel scale x, y; world x, y of the raster's upper-left corner).
    let (sx, sy, ulx, uly) = match (scale, tie, transform) {
        (Some(s), Some(t), _) if s.len() >= 2 && t.len() >= 6 => {
            (s[0], s[1], t[3] - t[0] * s[0], t[4] + t[1] * s[1])
        }
        (_, _, Some(m)) if m.len() == 16 => {
            if m[1] != 0.0 || m[4] != 0.0 {
                return Err(bad(
                    "ModelTransformation",
                    "a rotated raster is not supported; warp it north-up first (gdalwarp)".into(),
                ));
            }
            (m[0], -m[5], m[3], m[7])
        }
        _ => {
            return Err(bad(
                "ModelPixelScale",
                "no georeference: the file needs ModelPixelScale and ModelTiepoint (or ModelTransformation) tags".into(),
            ))
        }
    };
    if !(sx.is_finite()
        && sy.is_finite()
        && sx > 0.0
        && sy > 0.0
        && ulx.is_finite()
        && uly.is_finite())
    {
        return Err(bad(
            "ModelPixelScale",
            format!("pixel size ({sx}, {sy}) and origin ({ulx}, {uly}) must be finite with positive sizes"),
        ));
    }
    // Pixel is point: the tie point is a pixel centre, not its corner.
    let point = geokey(GT_RASTER_TYPE) == Some(PIXEL_IS_POINT);
    let (ulx, uly) = if point {
        (ulx - 0.5 * sx, uly + 0.5 * sy)
    } else {
        (ulx, uly)
    };
    let values: Vec<f64> = match dec.read_image().map_err(tiff_err("image data"))? {
        DecodingResult::U8(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::U16(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::U32(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::U64(v) => v.into_iter().map(|x| x as f64).collect(),
        DecodingResult::I8(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::I16(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::I32(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::I64(v) => v.into_iter().map(|x| x as f64).collect(),
        DecodingResult::F16(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::F32(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::F64(v) => v,
    };
    if values.len() != nx * ny {
        return Err(bad(
            "image data",
            format!("{} pixels for {nx} x {ny}", values.len()),
        ));
    }
    let mut z = vec![0.0; nx * ny];
    for r in 0..ny {
        for i in 0..nx {
            let v = values[r * nx + i];
            let missing = nodata.is_some_and(|n| n == v || (n.is_nan() && v.is_nan()));
            if !missing && !v.is_finite() {
                return Err(bad(
                    &format!("pixel (row {r}, column {i})"),
                    format!("is {v}; mark missing cells with a GDAL_NODATA value"),
                ));
            }
            z[(ny - 1 - r) * nx + i] = if missing { f64::NAN } else { v };
        }
    }
    let crs = geokey(PROJECTED_CS_TYPE)
        .or(geokey(GEOGRAPHIC_TYPE))
        .filter(|&c| c != 0 && c != 32767)
        .map(|c| Crs::from_epsg(c as u32))
        .map(Some)
        .unwrap_or(Crs::from_prj_beside(path)?);
    Ok(Dem {
        ncols: nx,
        nrows: ny,
        x0: ulx + 0.5 * sx,
        y0: uly - (ny as f64 - 0.5) * sy,
        dx: sx,
        dy: sy,
        z,
        crs,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use tiff::encoder::{colortype::Gray32Float, TiffEncoder};

    /// A 3 x 2 f32 GeoTIFF; `tags` writes the georeference.
    fn write(
        path: &Path,
        pixels: &[f32],
        tags: impl FnOnce(
            &mut tiff::encoder::DirectoryEncoder<
                '_,
                std::io::Cursor<&mut Vec<u8>>,
                tiff::encoder::TiffKindStandard,
            >,
        ),
    ) {
        let mut bytes = Vec::new();
        {
            let mut enc = TiffEncoder::new(std::io::Cursor::new(&mut bytes)).unwrap();
            let mut img = enc.new_image::<Gray32Float>(3, 2).unwrap();
            tags(img.encoder());
            img.write_data(pixels).unwrap();
        }
        std::fs::write(path, bytes).unwrap();
    }

    const PIXELS: [f32; 6] = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];

    #[test]
    fn area_point_and_transformation_georeferences_agree() {
        let t = tempfile::tempdir().unwrap();
        let (a, p, m) = (
            t.path().join("a.tif"),
            t.path().join("p.tif"),
            t.path().join("m.tif"),
        );
        // Upper-left corner (100, 50), 2 m pixels: area by tie point...
        write(&a, &PIXELS, |d| {
            d.write_tag(Tag::ModelPixelScaleTag, &[2.0, 2.0, 0.0][..])
                .unwrap();
            d.write_tag(
                Tag::ModelTiepointTag,
                &[0.0, 0.0, 0.0, 100.0, 50.0, 0.0][..],
            )
            .unwrap();
        });
        // ... as pixel-is-point (the tie point is the first pixel's centre) ...
        write(&p, &PIXELS, |d| {
            d.write_tag(Tag::ModelPixelScaleTag, &[2.0, 2.0, 0.0][..])
                .unwrap();
            d.write_tag(
                Tag::ModelTiepointTag,
                &[0.0, 0.0, 0.0, 101.0, 49.0, 0.0][..],
            )
            .unwrap();
            let keys: [u16; 8] = [1, 1, 0, 1, GT_RASTER_TYPE, 0, 1, PIXEL_IS_POINT];
            d.write_tag(Tag::GeoKeyDirectoryTag, &keys[..]).unwrap();
        });
        // ... and as a model transformation.
        write(&m, &PIXELS, |d| {
            let mt = [
                2.0, 0.0, 0.0, 100.0, 0.0, -2.0, 0.0, 50.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0,
            ];
            d.write_tag(Tag::ModelTransformationTag, &mt[..]).unwrap();
        });
        let (a, p, m) = (read(&a).unwrap(), read(&p).unwrap(), read(&m).unwrap());
        assert_eq!((a.x0, a.y0, a.dx, a.dy), (101.0, 47.0, 2.0, 2.0));
        assert_eq!(a, p);
        assert_eq!(a, m);
        // South row first: the file's second row.
        assert_eq!(a.z, vec![4.0, 5.0, 6.0, 1.0, 2.0, 3.0]);
        assert_eq!(a.crs, None);
    }

    #[test]
    fn a_nan_pixel_without_nodata_and_a_missing_georeference_are_refused() {
        let t = tempfile::tempdir().unwrap();
        let f = t.path().join("n.tif");
        let mut px = PIXELS;
        px[4] = f32::NAN;
        write(&f, &px, |d| {
            d.write_tag(Tag::ModelPixelScaleTag, &[2.0, 2.0, 0.0][..])
                .unwrap();
            d.write_tag(
                Tag::ModelTiepointTag,
                &[0.0, 0.0, 0.0, 100.0, 50.0, 0.0][..],
            )
            .unwrap();
        });
        let e = read(&f).unwrap_err().to_string();
        assert!(e.contains("n.tif") && e.contains("row 1, column 1"), "{e}");
        write(&f, &PIXELS, |_| {});
        let e = read(&f).unwrap_err().to_string();
        assert!(
            e.contains("n.tif: ModelPixelScale") && e.contains("no georeference"),
            "{e}"
        );
    }
}
