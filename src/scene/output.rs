//! `output`: frames, fps, CFL, checkpoints and the meshed surface's switch.

use super::*;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Output {
    pub fps: f64,
    /// Frames written, frame 1 (t = 0) included.
    pub frames: u32,
    pub points: bool,
    pub mesh: bool,
    /// Points where a depth and speed time series is recorded (docs/flood.md).
    pub gauges: Vec<Gauge>,
    /// Frames between checkpoints of the full simulation state, so that
    /// `flip bake --resume` can continue an interrupted bake (0: none).
    pub checkpoint_every: u32,
    /// How many of the newest checkpoints are kept (older ones are deleted).
    pub checkpoints_kept: u32,
    /// Whether the particle files carry the render attributes (speed,
    /// vorticity, age, source; docs/cache-format.md).
    pub point_attributes: bool,
}

impl Default for Output {
    fn default() -> Self {
        Output {
            fps: 30.0,
            frames: 60,
            points: true,
            mesh: false,
            gauges: Vec::new(),
            checkpoint_every: 10,
            checkpoints_kept: 2,
            point_attributes: true,
        }
    }
}

impl Output {
    pub(super) fn validate(&self, d: &Domain, bad: &Invalid) -> Result<(), SceneError> {
        let o = self;
        if !(o.fps.is_finite() && o.fps > 0.0 && o.fps <= 10_000.0) {
            return Err(bad.at(
                "output.fps",
                format!("must be in (0, 10000], got {}", o.fps),
            ));
        }
        bad.count("output.frames", o.frames)?;
        if o.checkpoints_kept == 0 {
            return Err(bad.at(
                "output.checkpoints_kept",
                "must be at least 1 (use output.checkpoint_every = 0 for no checkpoints)".into(),
            ));
        }
        for (i, g) in o.gauges.iter().enumerate() {
            let field = format!("output.gauges[{i}]");
            if !file_name_ok(&g.name) {
                return Err(bad.at(
                    &format!("{field}.name"),
                    format!(
                        "'{}' must be letters, digits, '-', '_' or '.' (it names a file)",
                        g.name
                    ),
                ));
            }
            if o.gauges[..i].iter().any(|h| h.name == g.name) {
                return Err(bad.at(
                    &format!("{field}.name"),
                    format!("'{}' is used by an earlier gauge", g.name),
                ));
            }
            if !(g.x >= d.min[0] && g.x <= d.max[0] && g.y >= d.min[1] && g.y <= d.max[1]) {
                return Err(bad.at(
                    &field,
                    format!("({}, {}) is outside the domain's plan", g.x, g.y),
                ));
            }
        }
        Ok(())
    }
}

/// Whether `name` can name a product's file: letters, digits, `-`, `_`, `.`,
/// not empty, not starting with a dot.
pub(super) fn file_name_ok(name: &str) -> bool {
    !name.is_empty()
        && !name.starts_with('.')
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
}
