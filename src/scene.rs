//! The JSON scene: what the user asks for. Parsing rejects unknown fields and
//! reports the JSON path of a bad value; `validate` then checks the physics
//! (positive sizes, fluid inside the domain...) and names the offending field.

use crate::error::SceneError;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

mod mesh;
pub use mesh::MeshSettings;

pub type Vec3 = [f64; 3];

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    #[serde(default = "default_version")]
    pub version: u32,
    pub domain: Domain,
    pub fluid: Vec<FluidBlock>,
    #[serde(default)]
    pub obstacles: Vec<Obstacle>,
    #[serde(default)]
    pub physics: Physics,
    #[serde(default)]
    pub pressure: Pressure,
    #[serde(default)]
    pub output: Output,
    #[serde(default)]
    pub flood: Flood,
    /// How the liquid surface is meshed (used when `output.mesh` is on, and
    /// as `flip mesh`'s defaults).
    #[serde(default)]
    pub mesh: MeshSettings,
}

fn default_version() -> u32 {
    1
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

impl Aabb {
    pub fn size(&self) -> Vec3 {
        [
            self.max[0] - self.min[0],
            self.max[1] - self.min[1],
            self.max[2] - self.min[2],
        ]
    }
    pub fn contains(&self, p: Vec3) -> bool {
        (0..3).all(|a| p[a] >= self.min[a] && p[a] <= self.max[a])
    }
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    pub min: Vec3,
    pub max: Vec3,
    pub cell_size: f64,
}

impl Domain {
    pub fn aabb(&self) -> Aabb {
        Aabb {
            min: self.min,
            max: self.max,
        }
    }
    /// Cell counts; the domain is rounded to whole cells (validated to be close).
    pub fn grid(&self) -> [u32; 3] {
        let s = self.aabb().size();
        [0, 1, 2].map(|a| (s[a] / self.cell_size).round().max(1.0) as u32)
    }
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FluidBlock {
    #[serde(rename = "box")]
    pub aabb: Aabb,
    /// Initial velocity of the block's particles, m/s.
    #[serde(default)]
    pub velocity: Vec3,
}

/// How an STL mesh becomes solid cells (see docs/scene-format.md).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum Fill {
    /// Closed mesh: everything inside is solid.
    #[default]
    Solid,
    /// Cells within a band of the surface are solid (thin or open meshes).
    Shell,
    /// Open terrain: everything beneath the surface is solid.
    Below,
}

/// An obstacle: either an axis-aligned `box` or an `stl` mesh.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    #[serde(rename = "box", default, skip_serializing_if = "Option::is_none")]
    pub aabb: Option<Aabb>,
    /// STL path, relative to the scene file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stl: Option<PathBuf>,
    #[serde(default)]
    pub fill: Fill,
    #[serde(default = "one")]
    pub scale: f64,
    #[serde(default)]
    pub rotate_deg: Vec3,
    #[serde(default)]
    pub translate: Vec3,
}

fn one() -> f64 {
    1.0
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Physics {
    pub gravity: Vec3,
    /// FLIP/PIC blend: 1 is pure FLIP (lively, noisy), 0 pure PIC (viscous).
    pub flip_ratio: f64,
    /// Particles seeded per cell: 1, 8, 27 or 64 (a cube, for a regular seeding).
    pub particles_per_cell: u32,
    /// Largest distance, in cells, a particle may travel in one substep.
    pub cfl: f64,
    /// Gain of the seed's density correction (0 disables it): target divergence
    /// = gain * max(0, rho/rho0 - 1) / dt. The seed's gain of 1 is too weak with
    /// a trilinear density, which spreads a packed cell's excess over its
    /// neighbours: dam-break volume drift measured 3.7% (1), 2.1% (4), 1.5% (8).
    pub density_correction: f64,
    /// Upper bound on substeps per frame; more is reported as a blow-up.
    pub max_substeps: u32,
}

impl Default for Physics {
    fn default() -> Self {
        Physics {
            gravity: [0.0, 0.0, -9.81],
            flip_ratio: 0.97,
            particles_per_cell: 8,
            cfl: 2.0,
            density_correction: 8.0,
            max_substeps: 64,
        }
    }
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum Solver {
    /// Conjugate gradients preconditioned by a multigrid V-cycle: iterations
    /// do not grow with the resolution (docs/pressure.md).
    #[default]
    Mgpcg,
    /// Plain conjugate gradients, a baseline.
    Cg,
    /// The seed's Jacobi iteration.
    Jacobi,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Pressure {
    pub solver: Solver,
    /// Stop when max|residual| / max|rhs| falls below this.
    pub tolerance: f64,
    pub max_iterations: u32,
}

impl Default for Pressure {
    fn default() -> Self {
        Pressure {
            solver: Solver::Mgpcg,
            tolerance: 1e-5,
            max_iterations: 2000,
        }
    }
}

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
        }
    }
}

/// A virtual stream gauge: the water column at plan position (x, y).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Gauge {
    /// Names the CSV file (`flood/gauges/NAME.csv`), so letters, digits, `-`, `_`, `.` only.
    pub name: String,
    pub x: f64,
    pub y: f64,
}

/// Flood products (maps of depth, arrival, speed; docs/flood.md).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Flood {
    /// Whether the bake accumulates and writes the flood products.
    pub enabled: bool,
    /// Depth, metres, above which a column counts as wet.
    pub threshold: f64,
}

impl Default for Flood {
    fn default() -> Self {
        Flood {
            enabled: false,
            threshold: 0.01,
        }
    }
}

impl Scene {
    /// Reads, parses and validates a scene file.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
            path: path.to_owned(),
            source,
        })?;
        let scene = Scene::parse(&text, path)?;
        scene.validate(path)?;
        Ok(scene)
    }

    /// Parses JSON text; `path` is only used to name the file in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Scene, SceneError> {
        let de = &mut serde_json::Deserializer::from_str(text);
        serde_path_to_error::deserialize(de).map_err(|e| {
            let field = e.path().to_string();
            let inner = e.into_inner();
            SceneError::Parse {
                path: path.to_owned(),
                field: if field == "." {
                    "(top level)".into()
                } else {
                    field
                },
                message: inner.to_string(),
            }
        })
    }

    /// Checks what the types cannot: positive sizes, boxes inside the domain.
    pub fn validate(&self, path: &Path) -> Result<(), SceneError> {
        let bad = |field: &str, message: String| SceneError::Invalid {
            path: path.to_owned(),
            field: field.to_owned(),
            message,
        };
        if self.version != 1 {
            return Err(bad(
                "version",
                format!(
                    "unsupported version {} (this program reads 1)",
                    self.version
                ),
            ));
        }
        let d = &self.domain;
        let finite = |v: &Vec3| v.iter().all(|x| x.is_finite());
        if !finite(&d.min) || !finite(&d.max) {
            return Err(bad("domain", "min and max must be finite numbers".into()));
        }
        if !(d.cell_size.is_finite() && d.cell_size > 0.0) {
            return Err(bad(
                "domain.cell_size",
                format!("must be a positive number, got {}", d.cell_size),
            ));
        }
        for a in 0..3 {
            if d.max[a] <= d.min[a] {
                return Err(bad(
                    "domain.max",
                    format!(
                        "max[{a}] = {} must be greater than min[{a}] = {}",
                        d.max[a], d.min[a]
                    ),
                ));
            }
            let n = (d.max[a] - d.min[a]) / d.cell_size;
            if n < 2.0 {
                return Err(bad(
                    "domain.cell_size",
                    format!("{} leaves fewer than 2 cells along axis {a}", d.cell_size),
                ));
            }
            if (n - n.round()).abs() > 1e-3 {
                return Err(bad(
                    "domain.cell_size",
                    format!(
                        "domain size along axis {a} ({}) is not a whole number of cells of {}",
                        d.max[a] - d.min[a],
                        d.cell_size
                    ),
                ));
            }
        }
        let cells: f64 = d.grid().iter().map(|&n| n as f64).product();
        if cells > 512.0 * 512.0 * 512.0 {
            return Err(bad(
                "domain.cell_size",
                format!("{cells:.0} cells is more than this program handles (512^3)"),
            ));
        }
        if self.fluid.is_empty() {
            return Err(bad("fluid", "at least one fluid block is needed".into()));
        }
        let dom = d.aabb();
        let eps = 1e-9 * d.cell_size.max(1.0);
        for (i, f) in self.fluid.iter().enumerate() {
            let b = &f.aabb;
            check_box(b, &format!("fluid[{i}].box"), &bad)?;
            for a in 0..3 {
                if b.min[a] < dom.min[a] - eps || b.max[a] > dom.max[a] + eps {
                    return Err(bad(
                        &format!("fluid[{i}].box"),
                        format!("extends outside the domain along axis {a} ([{}, {}] vs domain [{}, {}])", b.min[a], b.max[a], dom.min[a], dom.max[a]),
                    ));
                }
            }
            if !finite(&f.velocity) {
                return Err(bad(
                    &format!("fluid[{i}].velocity"),
                    "must be finite".into(),
                ));
            }
        }
        for (i, o) in self.obstacles.iter().enumerate() {
            let field = format!("obstacles[{i}]");
            match (&o.aabb, &o.stl) {
                (Some(b), None) => check_box(b, &format!("{field}.box"), &bad)?,
                (None, Some(_)) => {
                    if !(o.scale.is_finite() && o.scale > 0.0) {
                        return Err(bad(
                            &format!("{field}.scale"),
                            format!("must be positive, got {}", o.scale),
                        ));
                    }
                    if !finite(&o.rotate_deg) || !finite(&o.translate) {
                        return Err(bad(
                            &field,
                            "rotate_deg and translate must be finite".into(),
                        ));
                    }
                }
                _ => return Err(bad(&field, "give exactly one of \"box\" or \"stl\"".into())),
            }
        }
        let p = &self.physics;
        if !finite(&p.gravity) {
            return Err(bad("physics.gravity", "must be finite".into()));
        }
        if !(0.0..=1.0).contains(&p.flip_ratio) {
            return Err(bad(
                "physics.flip_ratio",
                format!("must be in [0, 1], got {}", p.flip_ratio),
            ));
        }
        if ![1, 8, 27, 64].contains(&p.particles_per_cell) {
            return Err(bad(
                "physics.particles_per_cell",
                format!("must be 1, 8, 27 or 64, got {}", p.particles_per_cell),
            ));
        }
        if !(p.cfl.is_finite() && p.cfl > 0.0 && p.cfl <= 10.0) {
            return Err(bad(
                "physics.cfl",
                format!("must be in (0, 10], got {}", p.cfl),
            ));
        }
        if !(p.density_correction.is_finite() && (0.0..=10.0).contains(&p.density_correction)) {
            return Err(bad(
                "physics.density_correction",
                format!("must be in [0, 10], got {}", p.density_correction),
            ));
        }
        if p.max_substeps == 0 {
            return Err(bad("physics.max_substeps", "must be at least 1".into()));
        }
        let pr = &self.pressure;
        if !(pr.tolerance.is_finite() && pr.tolerance > 0.0 && pr.tolerance < 1.0) {
            return Err(bad(
                "pressure.tolerance",
                format!("must be in (0, 1), got {}", pr.tolerance),
            ));
        }
        if pr.max_iterations == 0 {
            return Err(bad("pressure.max_iterations", "must be at least 1".into()));
        }
        let o = &self.output;
        if !(o.fps.is_finite() && o.fps > 0.0 && o.fps <= 10_000.0) {
            return Err(bad(
                "output.fps",
                format!("must be in (0, 10000], got {}", o.fps),
            ));
        }
        if o.frames == 0 {
            return Err(bad("output.frames", "must be at least 1".into()));
        }
        if o.checkpoints_kept == 0 {
            return Err(bad(
                "output.checkpoints_kept",
                "must be at least 1 (use output.checkpoint_every = 0 for no checkpoints)".into(),
            ));
        }
        for (i, g) in o.gauges.iter().enumerate() {
            let field = format!("output.gauges[{i}]");
            let name_ok = !g.name.is_empty()
                && !g.name.starts_with('.')
                && g.name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c));
            if !name_ok {
                return Err(bad(
                    &format!("{field}.name"),
                    format!(
                        "'{}' must be letters, digits, '-', '_' or '.' (it names a file)",
                        g.name
                    ),
                ));
            }
            if o.gauges[..i].iter().any(|h| h.name == g.name) {
                return Err(bad(
                    &format!("{field}.name"),
                    format!("'{}' is used by an earlier gauge", g.name),
                ));
            }
            if !(g.x >= d.min[0] && g.x <= d.max[0] && g.y >= d.min[1] && g.y <= d.max[1]) {
                return Err(bad(
                    &field,
                    format!("({}, {}) is outside the domain's plan", g.x, g.y),
                ));
            }
        }
        let t = self.flood.threshold;
        if !(t.is_finite() && t > 0.0) {
            return Err(bad(
                "flood.threshold",
                format!("must be a positive depth in metres, got {t}"),
            ));
        }
        if let Err((field, message)) = self.mesh.check() {
            return Err(bad(&format!("mesh.{field}"), message));
        }
        Ok(())
    }

    /// Display radius of a particle: half the initial spacing.
    pub fn particle_radius(&self) -> f64 {
        0.5 * self.domain.cell_size / (self.physics.particles_per_cell as f64).cbrt()
    }
}

fn check_box(
    b: &Aabb,
    field: &str,
    bad: &dyn Fn(&str, String) -> SceneError,
) -> Result<(), SceneError> {
    if !b.min.iter().chain(b.max.iter()).all(|x| x.is_finite()) {
        return Err(bad(field, "min and max must be finite".into()));
    }
    for a in 0..3 {
        if b.max[a] <= b.min[a] {
            return Err(bad(
                &format!("{field}.max"),
                format!(
                    "max[{a}] = {} must be greater than min[{a}] = {}",
                    b.max[a], b.min[a]
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<Scene, SceneError> {
        let p = Path::new("t.json");
        let sc = Scene::parse(s, p)?;
        sc.validate(p)?;
        Ok(sc)
    }

    const OK: &str = r#"{"domain":{"min":[0,0,0],"max":[2,1,1],"cell_size":0.0625},
        "fluid":[{"box":{"min":[0,0,0],"max":[0.5,1,0.5]}}]}"#;

    #[test]
    fn defaults_fill_in() {
        let s = parse(OK).unwrap();
        assert_eq!(s.physics.gravity, [0.0, 0.0, -9.81]);
        assert_eq!(s.output.frames, 60);
        assert_eq!(s.domain.grid(), [32, 16, 16]);
    }

    #[test]
    fn errors_name_the_field() {
        let e = parse(&OK.replace("0.0625", "-1")).unwrap_err().to_string();
        assert!(e.contains("domain.cell_size"), "{e}");
        let e = parse(&OK.replace("\"fluid\"", "\"fluidd\""))
            .unwrap_err()
            .to_string();
        assert!(e.contains("fluidd"), "{e}");
        let e = parse(&OK.replace("[0.5,1,0.5]", "[3,1,0.5]"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("fluid[0].box"), "{e}");
        let e = parse(&OK.replace("\"max\":[2,1,1]", "\"max\":[-2,1,1]"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("domain.max"), "{e}");
        let e = parse(r#"{"domain":{"min":[0,0,0],"max":[2,1,1],"cell_size":"x"},"fluid":[]}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("domain.cell_size"), "{e}");
    }

    #[test]
    fn gauges_and_flood_are_checked() {
        let with = |extra: &str| OK.replacen('{', &format!("{{{extra},"), 1);
        let s = parse(&with(
            r#""output":{"gauges":[{"name":"bridge","x":1.0,"y":0.5}]},"flood":{"enabled":true}"#,
        ))
        .unwrap();
        assert_eq!(s.output.gauges[0].name, "bridge");
        assert!(s.flood.enabled);
        assert_eq!(s.flood.threshold, 0.01);
        let e = parse(&with(
            r#""output":{"gauges":[{"name":"../x","x":1.0,"y":0.5}]}"#,
        ))
        .unwrap_err()
        .to_string();
        assert!(e.contains("output.gauges[0].name"), "{e}");
        let e = parse(&with(
            r#""output":{"gauges":[{"name":"a","x":5.0,"y":0.5}]}"#,
        ))
        .unwrap_err()
        .to_string();
        assert!(e.contains("output.gauges[0]"), "{e}");
        let e = parse(&with(r#""flood":{"threshold":0}"#))
            .unwrap_err()
            .to_string();
        assert!(e.contains("flood.threshold"), "{e}");
    }
}
