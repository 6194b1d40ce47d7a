//! Colour-mapped PNG views of the rasters, for people rather than GIS: north
//! up, a colour bar with its unit, a scale bar in metres, and dry ground in
//! grey shades of its elevation so the map can be read against the terrain.

use super::raster::{FloodAccumulator, Layer, NODATA};
use crate::error::CacheError;
use crate::plot::canvas::{Anchor, Canvas, Rgb, TextSize, BLACK, WHITE};
use crate::plot::colormap::{ground_grey, viridis};
use crate::plot::ticks::{label, nice_ticks};
use std::path::Path;

const TOP: u32 = 40;
const LEFT: u32 = 16;
const LEGEND: u32 = 110;
const BOTTOM: u32 = 44;
const MIN_MAP_H: u32 = 160;

/// Colour range of the layer's coloured cells: from 0 for magnitudes, from
/// the smallest value for times of arrival and elevations.
fn range(layer: Layer, values: &[f32], shown: &[bool]) -> (f64, f64) {
    let vals = values
        .iter()
        .zip(shown)
        .filter(|(_, s)| **s)
        .map(|(v, _)| *v as f64);
    let (lo, hi) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let lo = match layer {
        Layer::ArrivalTime | Layer::Ground | Layer::MaxWse | Layer::PeakTime => lo,
        _ => 0.0,
    };
    if hi > lo {
        (lo, hi)
    } else {
        (lo, lo + 1.0)
    }
}

/// A raster to draw: values, which cells are coloured (the rest show the
/// ground in grey), the colour range and the words around it.
pub struct MapView<'a> {
    /// Columns along x and y.
    pub dims: [u32; 2],
    pub cell_size: f64,
    /// One per column, x fastest, south row first.
    pub values: &'a [f32],
    pub shown: &'a [bool],
    pub ground: &'a [f32],
    pub range: (f64, f64),
    pub title: String,
    pub subtitle: String,
    pub unit: &'a str,
}

/// Renders one layer. Cells that never flooded show the ground instead.
pub fn render(acc: &FloodAccumulator, layer: Layer) -> Canvas {
    let g = *acc.grid();
    let values = acc.layer(layer);
    let shown: Vec<bool> = (0..values.len())
        .map(|c| match layer {
            Layer::Ground => true,
            _ => acc.is_flooded(c) && values[c] != NODATA,
        })
        .collect();
    let subtitle = match acc.span() {
        Some((t0, t1)) => format!(
            "threshold {} m, t = {} .. {} s",
            label(acc.threshold()),
            label(t0),
            label(t1)
        ),
        None => format!("threshold {} m, no samples", label(acc.threshold())),
    };
    render_view(&MapView {
        dims: [g.dims[0], g.dims[1]],
        cell_size: g.cell_size,
        range: range(layer, &values, &shown),
        values: &values,
        shown: &shown,
        ground: acc.ground(),
        title: format!("{} ({})", layer.title(), layer.unit()),
        subtitle,
        unit: layer.unit(),
    })
}

/// Draws a [`MapView`]: north up, a colour bar, a scale bar.
pub fn render_view(v: &MapView) -> Canvas {
    let [nx, ny] = v.dims;
    let (lo, hi) = v.range;
    let (values, shown, ground) = (v.values, v.shown, v.ground);
    let (glo, ghi) = ground
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let gspan = if ghi > glo { (ghi - glo) as f64 } else { 1.0 };

    let px = (480 / nx.max(ny).max(1)).clamp(1, 16);
    let (map_w, map_h) = (nx * px, ny * px);
    let width = LEFT + map_w.max(120) + LEGEND;
    let body_h = map_h.max(MIN_MAP_H);
    let height = TOP + body_h + BOTTOM;
    let mut c = Canvas::new(width, height, WHITE);

    c.text(
        &v.title,
        LEFT as i32,
        12,
        Anchor::Left,
        TextSize::Title,
        BLACK,
    );
    c.text(
        &v.subtitle,
        LEFT as i32,
        29,
        Anchor::Left,
        TextSize::Small,
        BLACK,
    );

    for j in 0..ny {
        for i in 0..nx {
            let col = (i + nx * j) as usize;
            let colour: Rgb = if shown[col] {
                viridis((values[col] as f64 - lo) / (hi - lo))
            } else {
                ground_grey((ground.get(col).copied().unwrap_or(glo) - glo) as f64 / gspan)
            };
            // Row j = 0 is the south edge: drawn at the bottom.
            c.fill_rect(
                (LEFT + i * px) as i32,
                (TOP + (ny - 1 - j) * px) as i32,
                px,
                px,
                colour,
            );
        }
    }
    c.stroke_rect(LEFT as i32 - 1, TOP as i32 - 1, map_w + 2, map_h + 2, BLACK);
    draw_north(&mut c, (LEFT + map_w) as i32 - 12, TOP as i32 + 24);
    draw_colour_bar(
        &mut c,
        (LEFT + map_w.max(120) + 14) as i32,
        TOP as i32,
        body_h,
        lo,
        hi,
        v.unit,
    );
    draw_scale_bar(
        &mut c,
        LEFT as i32,
        (TOP + map_h + 18) as i32,
        map_w,
        v.cell_size / px as f64,
    );
    c
}

fn draw_north(c: &mut Canvas, x: i32, y: i32) {
    c.fill_rect(x - 6, y - 20, 13, 32, WHITE);
    c.line((x, y + 10), (x, y - 6), BLACK, 1);
    c.line((x - 4, y - 2), (x, y - 6), BLACK, 1);
    c.line((x + 4, y - 2), (x, y - 6), BLACK, 1);
    c.text("N", x, y - 13, Anchor::Center, TextSize::Small, BLACK);
}

fn draw_colour_bar(c: &mut Canvas, x: i32, y: i32, h: u32, lo: f64, hi: f64, unit: &str) {
    let bar_w = 16u32;
    for r in 0..h {
        let t = 1.0 - r as f64 / (h.max(2) - 1) as f64;
        c.fill_rect(x, y + r as i32, bar_w, 1, viridis(t));
    }
    c.stroke_rect(x - 1, y - 1, bar_w + 2, h + 2, BLACK);
    for v in nice_ticks(lo, hi, 5) {
        let ty = y + ((1.0 - (v - lo) / (hi - lo)) * (h - 1) as f64).round() as i32;
        c.line((x + bar_w as i32, ty), (x + bar_w as i32 + 4, ty), BLACK, 1);
        c.text(
            &label(v),
            x + bar_w as i32 + 7,
            ty,
            Anchor::Left,
            TextSize::Small,
            BLACK,
        );
    }
    c.text(
        unit,
        x + bar_w as i32 / 2,
        y + h as i32 + 12,
        Anchor::Center,
        TextSize::Small,
        BLACK,
    );
}

/// A bar of a round length near a quarter of the map width.
fn draw_scale_bar(c: &mut Canvas, x: i32, y: i32, map_w: u32, metres_per_px: f64) {
    let want = 0.25 * map_w as f64 * metres_per_px;
    if want.is_nan() || want <= 0.0 {
        return;
    }
    let mag = 10f64.powf(want.log10().floor());
    let len = [5.0, 2.0, 1.0]
        .iter()
        .map(|m| m * mag)
        .find(|l| *l <= want)
        .unwrap_or(mag);
    let px = (len / metres_per_px).round().max(1.0) as i32;
    c.fill_rect(x, y, px as u32, 4, BLACK);
    c.line((x, y - 3), (x, y + 6), BLACK, 1);
    c.line((x + px, y - 3), (x + px, y + 6), BLACK, 1);
    c.text(
        &format!("{} m", label(len)),
        x + px + 6,
        y + 2,
        Anchor::Left,
        TextSize::Small,
        BLACK,
    );
}

pub fn save_map(path: &Path, acc: &FloodAccumulator, layer: Layer) -> Result<(), CacheError> {
    render(acc, layer).save_png(path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Grid;

    #[test]
    fn wet_cells_are_coloured_dry_cells_grey_and_north_is_up() {
        let g = Grid {
            origin: [0.0; 3],
            cell_size: 1.0,
            dims: [4, 4, 2],
        };
        let mut acc = FloodAccumulator::new(g, vec![0.0; 16], 0.01);
        let mut depth = vec![0.0f32; 16];
        depth[4 * 3] = 1.0; // column (0, 3): the north-west corner
        acc.add_sample(0.0, 1.0, &depth, &[0.0; 16]);
        let c = render(&acc, Layer::MaxDepth);
        let px = 16; // 480 / 4 clamped to 16 pixels per cell
        let nw = c.get(LEFT + px / 2, TOP + px / 2);
        let sw = c.get(LEFT + px / 2, TOP + 3 * px + px / 2);
        assert_eq!(nw, viridis(1.0));
        assert_eq!(sw[0], sw[1]);
        assert_eq!(sw[1], sw[2]);
    }
}
