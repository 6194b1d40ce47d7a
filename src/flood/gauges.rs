//! Virtual gauges: the depth and speed of one column over time, fed by the
//! same samples as the rasters, written as one CSV per gauge.

use crate::cache::atomic::write_atomic_with;
use crate::error::CacheError;
use crate::grid::Grid;
use crate::scene::Gauge;
use std::io::Write;
use std::path::Path;

#[derive(Debug, Clone, PartialEq)]
pub struct GaugeSeries {
    pub gauge: Gauge,
    /// Column index (i + nx * j) of the cell under the gauge.
    pub column: usize,
    /// (t, depth, speed) per sample, in the order fed.
    pub samples: Vec<(f64, f32, f32)>,
}

impl GaugeSeries {
    pub fn max_depth(&self) -> f32 {
        self.samples.iter().map(|s| s.1).fold(0.0, f32::max)
    }
}

#[derive(Debug, Clone, Default, PartialEq)]
pub struct GaugeRecorder {
    series: Vec<GaugeSeries>,
}

impl GaugeRecorder {
    /// Each gauge reads the column whose cell holds its (x, y), clamped into
    /// the grid (the scene validation keeps gauges inside the domain).
    pub fn new(gauges: &[Gauge], grid: &Grid) -> GaugeRecorder {
        let series = gauges
            .iter()
            .map(|g| {
                let [i, j, _] = grid.cell_of([g.x, g.y, grid.origin[2]]);
                GaugeSeries {
                    gauge: g.clone(),
                    column: i as usize + grid.dims[0] as usize * j as usize,
                    samples: Vec::new(),
                }
            })
            .collect();
        GaugeRecorder { series }
    }

    /// Records every gauge's column from per-column arrays (missing = 0).
    pub fn add_sample(&mut self, t: f64, depth: &[f32], speed: &[f32]) {
        for s in &mut self.series {
            let d = depth.get(s.column).copied().unwrap_or(0.0);
            let v = speed.get(s.column).copied().unwrap_or(0.0);
            s.samples.push((t, d, v));
        }
    }

    /// Replaces every gauge's samples (checkpoint restore, flood::state).
    pub fn restore_samples(&mut self, samples: Vec<Vec<(f64, f32, f32)>>) {
        for (s, v) in self.series.iter_mut().zip(samples) {
            s.samples = v;
        }
    }

    pub fn series(&self) -> &[GaugeSeries] {
        &self.series
    }

    pub fn is_empty(&self) -> bool {
        self.series.is_empty()
    }
}

/// CSV of one gauge: a header naming units, then `t,depth,speed` per sample.
pub fn write_csv(w: &mut impl Write, s: &GaugeSeries) -> std::io::Result<()> {
    writeln!(w, "t_s,depth_m,speed_m_s")?;
    for (t, d, v) in &s.samples {
        writeln!(w, "{t},{d},{v}")?;
    }
    Ok(())
}

pub fn save_csv(path: &Path, s: &GaugeSeries) -> Result<(), CacheError> {
    write_atomic_with(path, |w| write_csv(w, s))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_its_own_column() {
        let g = Grid {
            origin: [0.0; 3],
            cell_size: 1.0,
            dims: [3, 2, 1],
        };
        let gauges = [
            Gauge {
                name: "a".into(),
                x: 2.5,
                y: 1.5,
            },
            Gauge {
                name: "b".into(),
                x: 0.2,
                y: 0.2,
            },
        ];
        let mut r = GaugeRecorder::new(&gauges, &g);
        r.add_sample(
            0.5,
            &[1.0, 0.0, 0.0, 0.0, 0.0, 6.0],
            &[0.1, 0.0, 0.0, 0.0, 0.0, 0.6],
        );
        assert_eq!(r.series()[0].samples, vec![(0.5, 6.0, 0.6)]);
        assert_eq!(r.series()[1].samples, vec![(0.5, 1.0, 0.1)]);
        let mut b = Vec::new();
        write_csv(&mut b, &r.series()[0]).unwrap();
        assert_eq!(
            String::from_utf8(b).unwrap(),
            "t_s,depth_m,speed_m_s\n0.5,6,0.6\n"
        );
    }
}
