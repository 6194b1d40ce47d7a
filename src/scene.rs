//! The JSON scene: what the user asks for. Parsing rejects unknown fields and
//! reports the JSON path of a bad value; `validate` then checks the physics
//! (positive sizes, fluid inside the domain...) and names the offending field.
//! Each section of the file is a module of this folder (`domain`,
//! `fluid`, `obstacle`, `physics`, `pressure`, `output`, `flood`,
//! `hydraulics`, `mesh`) with its struct and its `validate`.

use serde::{Deserialize, Serialize};

use std::path::{Path, PathBuf};

pub mod breach;
pub mod coupling;
mod domain;
mod flood;
mod fluid;
pub mod hydraulics;
mod mesh;
mod obstacle;
mod output;
mod physics;
mod pressure;
pub mod shallow;
mod shapes;
mod substeps;
mod whitewater;
pub use breach::{Breach, BreachSize};
pub use coupling::Coupling;
pub use domain::Domain;
pub use flood::{DischargeLine, Flood, Gauge, LandUse};
pub use fluid::FluidBlock;
pub use hydraulics::{Boundaries, Boundary, Source};
pub use mesh::MeshSettings;
pub use obstacle::{MotionKey, Obstacle};
pub use output::Output;
pub use physics::{FreeSurface, Physics};
pub use pressure::{Pressure, SolveBackend, Solver};
pub use shallow::{Level, Model, ShallowWater};
pub use shapes::polygon_contains;
pub(crate) use shapes::{is_one, is_zero, one};
pub use shapes::{Aabb, Clip, Fill, Region};
pub use whitewater::Whitewater;

/// A scene file that cannot be read, parsed or accepted.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("cannot read scene file {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Malformed JSON or a value of the wrong type; `field` is the JSON path.
    #[error("{path}: {field}: {message}")]
    Parse {
        path: PathBuf,
        field: String,
        message: String,
    },
    /// Well-formed JSON that describes an impossible scene.
    #[error("{path}: {field}: {message}")]
    Invalid {
        path: PathBuf,
        field: String,
        message: String,
    },
}

pub type Vec3 = [f64; 3];

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    #[serde(default = "default_version")]
    pub version: u32,
    /// The engine: the 3D FLIP one (default) or the 2D shallow-water one
    /// (absent from the written scene when FLIP, so older scenes hash as before).
    #[serde(default, skip_serializing_if = "Model::is_flip")]
    pub model: Model,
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
    /// World position (f64 metres) of this scene's coordinate origin: zero
    /// for a scene as read from a file, the world domain minimum for the
    /// grid-local scene [`Scene::to_local`] makes. Not part of the file.
    #[serde(skip)]
    pub world_offset: Vec3,
    /// What each face of the domain is: a wall (default) or open (docs/flood.md).
    #[serde(default)]
    pub boundaries: Boundaries,
    /// Inflows with a discharge hydrograph (docs/flood.md).
    #[serde(default)]
    pub sources: Vec<Source>,
    /// Regions that remove the liquid entering them (absent from the
    /// written scene when empty, so older scenes hash as before).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sinks: Vec<Sink>,
    /// The shallow-water engine's settings (`model: shallow_water`).
    #[serde(default, skip_serializing_if = "ShallowWater::is_default")]
    pub shallow_water: ShallowWater,
    /// The FLIP box of a coupled scene (`model: coupled`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coupling: Option<Coupling>,
    /// Spray, foam and bubbles generated from the flow (off by default;
    /// absent from the written scene when default, so older scenes hash as
    /// before).
    #[serde(default, skip_serializing_if = "Whitewater::is_default")]
    pub whitewater: Whitewater,
}

fn default_version() -> u32 {
    1
}

/// A sink (`sinks`): liquid particles that enter its cells are removed,
/// every substep, and counted in `volume_sunk` (docs/cache-format.md).
pub type Sink = Region;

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
    /// Each section checks itself; the first problem found is returned, named
    /// by its field.
    pub fn validate(&self, path: &Path) -> Result<(), SceneError> {
        let bad = Invalid(path);
        if self.version != 1 {
            return Err(bad.at(
                "version",
                format!(
                    "unsupported version {} (this program reads 1)",
                    self.version
                ),
            ));
        }
        self.domain.validate(&bad)?;
        shallow::validate(self, &bad)?;
        coupling::validate(self, &bad)?;
        if self.fluid.is_empty() && self.model.is_flip() {
            return Err(bad.at("fluid", "at least one fluid block is needed".into()));
        }
        for (i, f) in self.fluid.iter().enumerate() {
            f.validate(&format!("fluid[{i}]"), &self.domain, &bad)?;
        }
        for (i, o) in self.obstacles.iter().enumerate() {
            o.validate(&format!("obstacles[{i}]"), &bad)?;
        }
        // A moving obstacle's substeps rebuild the solids from the static
        // ones, which a removal would change under it.
        if self.obstacles.iter().any(Obstacle::moves) {
            if let Some(i) = self.obstacles.iter().position(|o| o.remove_at.is_some()) {
                return Err(bad.at(
                    &format!("obstacles[{i}].remove_at"),
                    "a scene with moving obstacles removes none at a time: give the gate a motion that lifts it out instead".into(),
                ));
            }
        }
        for (i, k) in self.sinks.iter().enumerate() {
            k.validate(&format!("sinks[{i}]"), &self.domain, &bad)?;
        }
        self.physics.validate(&bad)?;
        self.pressure.validate(&bad)?;
        self.output.validate(&self.domain, &bad)?;
        self.flood.validate(&self.domain, &bad)?;
        hydraulics::validate(self, &bad)?;
        if let Err((field, message)) = self.mesh.check() {
            return Err(bad.at(&format!("mesh.{field}"), message));
        }
        self.whitewater.validate(&bad)?;
        if self.whitewater.enabled && !self.model.is_flip() {
            return Err(bad.at(
                "whitewater.enabled",
                "whitewater is generated by the 3D FLIP engine only: this scene's model is not \"flip\"".into(),
            ));
        }
        Ok(())
    }

    /// Display radius of a particle: half the initial spacing.
    pub fn particle_radius(&self) -> f64 {
        0.5 * self.domain.cell_size / (self.physics.particles_per_cell as f64).cbrt()
    }

    /// The scene in grid-local coordinates: every position moved by minus
    /// the domain minimum (in f64, so UTM-sized coordinates lose nothing
    /// before the GPU's f32), with `world_offset` recording what was taken
    /// off. Idempotent: the local scene's domain starts at 0. DEMs subtract
    /// `world_offset` from their georeference when loaded.
    pub fn to_local(&self) -> Scene {
        let o = self.domain.min;
        let mut s = self.clone();
        if o == [0.0; 3] {
            return s;
        }
        let shift = |v: &mut Vec3| (0..3).for_each(|a| v[a] -= o[a]);
        s.world_offset = [0, 1, 2].map(|a| self.world_offset[a] + o[a]);
        shift(&mut s.domain.min);
        shift(&mut s.domain.max);
        let place = |b: &mut Option<Aabb>, stl: &Option<PathBuf>, translate: &mut Vec3| {
            if let Some(b) = b {
                shift(&mut b.min);
                shift(&mut b.max);
            }
            if stl.is_some() {
                shift(translate);
            }
        };
        for f in &mut s.fluid {
            place(&mut f.aabb, &f.stl, &mut f.translate);
            if let Some(l) = &mut f.level {
                *l -= o[2];
            }
            for v in f.polygon.iter_mut().flatten() {
                v[0] -= o[0];
                v[1] -= o[1];
            }
        }
        for ob in &mut s.obstacles {
            if let Some(br) = &mut ob.breach {
                br.centre[0] -= o[0];
                br.centre[1] -= o[1];
                br.bottom -= o[2];
            }
            if let Some(b) = &mut ob.aabb {
                shift(&mut b.min);
                shift(&mut b.max);
            }
            if ob.stl.is_some() {
                shift(&mut ob.translate);
            }
            if let Some(c) = &mut ob.clip {
                for (a, off) in o.iter().take(2).enumerate() {
                    c.min[a] -= off;
                    c.max[a] -= off;
                }
            }
        }
        for src in &mut s.sources {
            place(&mut src.aabb, &src.stl, &mut src.translate);
        }
        for k in &mut s.sinks {
            place(&mut k.aabb, &k.stl, &mut k.translate);
        }
        for g in &mut s.output.gauges {
            g.x -= o[0];
            g.y -= o[1];
        }
        if let Some(c) = &mut s.coupling {
            shift(&mut c.aabb.min);
            shift(&mut c.aabb.max);
        }
        for l in &mut s.flood.lines {
            for v in &mut l.points {
                v[0] -= o[0];
                v[1] -= o[1];
            }
        }
        for l in &mut s.shallow_water.levels {
            for v in &mut l.polygon {
                v[0] -= o[0];
                v[1] -= o[1];
            }
            l.level -= o[2];
        }
        s
    }
}

impl Scene {
    /// Applies `f` to every file path the scene names: the obstacles' STL
    /// meshes, DEMs and roughness rasters, then the fluids', sources' and
    /// sinks' STL meshes (the cache's bundle maps them all).
    pub fn map_files(&mut self, mut f: impl FnMut(&mut PathBuf)) {
        for o in &mut self.obstacles {
            for p in [
                &mut o.stl,
                &mut o.dem,
                &mut o.manning_n_raster,
                &mut o.motion_file,
            ]
            .into_iter()
            .flatten()
            {
                f(p);
            }
        }
        let meshes = self.fluid.iter_mut().map(|b| &mut b.stl);
        let meshes = meshes.chain(self.sources.iter_mut().map(|s| &mut s.stl));
        for p in meshes
            .chain(self.sinks.iter_mut().map(|k| &mut k.stl))
            .flatten()
        {
            f(p);
        }
    }

    /// Every file path the scene names, in [`Scene::map_files`]'s order.
    pub fn named_files(&self) -> Vec<PathBuf> {
        let mut out = Vec::new();
        self.clone().map_files(|p| out.push(p.clone()));
        out
    }
}

/// Builds the `SceneError::Invalid` of a field of the scene file `.0`.
pub(crate) struct Invalid<'a>(&'a Path);

impl Invalid<'_> {
    pub(crate) fn at(&self, field: &str, message: String) -> SceneError {
        SceneError::Invalid {
            path: self.0.to_owned(),
            field: field.to_owned(),
            message,
        }
    }

    /// A count that must be at least 1.
    pub(crate) fn count(&self, field: &str, n: u32) -> Result<(), SceneError> {
        if n == 0 {
            return Err(self.at(field, "must be at least 1".into()));
        }
        Ok(())
    }
}

pub(crate) fn finite(v: &Vec3) -> bool {
    v.iter().all(|x| x.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<Scene, SceneError> {
        let p = Path::new("s.json");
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
    fn to_local_moves_everything_by_the_domain_minimum() {
        let far = r#"{"domain":{"min":[500000,4000000,100],"max":[500002,4000001,101],"cell_size":0.0625},
            "fluid":[{"box":{"min":[500000,4000000,100],"max":[500000.5,4000001,100.5]}}],
            "obstacles":[{"box":{"min":[500001,4000000,100],"max":[500001.5,4000000.5,100.25]}},
                         {"stl":"a.stl","translate":[500001,4000000.25,100]},
                         {"dem":"v.asc","clip":{"min":[500000.5,4000000],"max":[500001,4000001]}}],
            "sources":[{"box":{"min":[500001,4000000,100.5],"max":[500001.5,4000000.5,101]},"hydrograph":[[0,1],[1,1]]}],
            "output":{"gauges":[{"name":"g","x":500001.75,"y":4000000.5}]}}"#;
        let s = parse(far).unwrap();
        let l = s.to_local();
        assert_eq!(l.world_offset, [500000.0, 4000000.0, 100.0]);
        assert_eq!(l.domain.min, [0.0; 3]);
        assert_eq!(l.domain.max, [2.0, 1.0, 1.0]);
        assert_eq!(l.fluid[0].aabb.unwrap().max, [0.5, 1.0, 0.5]);
        assert_eq!(l.obstacles[0].aabb.unwrap().min, [1.0, 0.0, 0.0]);
        assert_eq!(l.obstacles[1].translate, [1.0, 0.25, 0.0]);
        assert_eq!(l.obstacles[2].clip.unwrap().min, [0.5, 0.0]);
        assert_eq!((l.output.gauges[0].x, l.output.gauges[0].y), (1.75, 0.5));
        assert_eq!(l.sources[0].aabb.unwrap().min, [1.0, 0.0, 0.5]);
        // Idempotent, and validation still accepts it.
        assert_eq!(l.to_local(), l);
        l.validate(Path::new("s.json")).unwrap();
    }

    #[test]
    fn mesh_entries_move_with_the_domain_and_box_ones_serialize_as_before() {
        let far = r#"{"domain":{"min":[100,200,10],"max":[102,201,11],"cell_size":0.0625},
            "fluid":[{"stl":"water.stl","translate":[101,200.5,10.5],"velocity":[1,0,0]}],
            "sources":[{"stl":"in.stl","translate":[100,200,10],"hydrograph":[[0,1],[1,1]]}],
            "sinks":[{"box":{"min":[101.5,200,10],"max":[102,201,11]}},{"stl":"out.stl","translate":[102,201,11]}]}"#;
        let l = parse(far).unwrap().to_local();
        assert_eq!(l.fluid[0].translate, [1.0, 0.5, 0.5]);
        assert_eq!(l.sources[0].translate, [0.0; 3]);
        assert_eq!(l.sinks[0].aabb.unwrap().min, [1.5, 0.0, 0.0]);
        assert_eq!(l.sinks[1].translate, [2.0, 1.0, 1.0]);
        let names: Vec<String> = l
            .named_files()
            .iter()
            .map(|p| p.display().to_string())
            .collect();
        assert_eq!(names, ["water.stl", "in.stl", "out.stl"]);
        // A scene of boxes writes no new key: its checkpoints' scene hash
        // is what it was before meshes and sinks existed.
        let v = serde_json::to_value(parse(OK).unwrap()).unwrap();
        let keys: Vec<&String> = v["fluid"][0].as_object().unwrap().keys().collect();
        assert_eq!(keys, ["box", "velocity"]);
        assert!(v.get("sinks").is_none());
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
        let line = |l: &str| parse(&with(&format!(r#""flood":{{"lines":[{l}]}}"#)));
        let s = line(r#"{"name":"weir","points":[[1,0],[1,0.5]]}"#).unwrap();
        assert_eq!(s.flood.lines[0].points.len(), 2);
        for (bad, field) in [
            (
                r#"{"name":"a/b","points":[[1,0],[1,0.5]]}"#,
                "flood.lines[0].name",
            ),
            (r#"{"name":"a","points":[[1,0]]}"#, "flood.lines[0].points"),
            (
                r#"{"name":"a","points":[[1,0],[9,0.5]]}"#,
                "flood.lines[0].points[1]",
            ),
        ] {
            let e = line(bad).unwrap_err().to_string();
            assert!(e.contains(field), "{e}");
        }
        let e =
            line(r#"{"name":"a","points":[[1,0],[1,0.5]]},{"name":"a","points":[[1,0],[1,0.5]]}"#)
                .unwrap_err()
                .to_string();
        assert!(
            e.contains("flood.lines[1].name") && e.contains("earlier"),
            "{e}"
        );
    }

    /// The scene file of tests/bad_inputs.rs's table: valid, every section set.
    const GOOD: &str = r#"{"domain":{"min":[0,0,0],"max":[1,0.5,0.5],"cell_size":0.0625},
  "fluid":[{"box":{"min":[0,0,0],"max":[0.375,0.5,0.3125]}}],
  "pressure":{"tolerance":1e-4,"max_iterations":200},
  "output":{"fps":30,"frames":5,"checkpoint_every":3}}"#;

    /// GOOD with one substring replaced.
    fn with(from: &str, to: &str) -> String {
        assert!(GOOD.contains(from), "test table: '{from}' is not in GOOD");
        GOOD.replacen(from, to, 1)
    }

    /// GOOD with `extra` members added at the top level.
    fn plus(extra: &str) -> String {
        GOOD.replacen('{', &format!("{{{extra},"), 1)
    }

    #[test]
    fn every_bad_scene_is_refused_naming_its_field() {
        parse(GOOD).unwrap();
        let cases: Vec<(&str, String, &str)> = vec![
            ("empty file", String::new(), "EOF"),
            ("unknown field", plus(r#""fluidd":[]"#), "fluidd"),
            (
                "cell size not dividing the domain",
                with("0.0625", "0.07"),
                "whole number of cells",
            ),
            (
                "cell size of the wrong type",
                with("0.0625", "\"fine\""),
                "domain.cell_size",
            ),
            (
                "cell size out of f64 range",
                with("0.0625", "1e400"),
                "domain.cell_size",
            ),
            (
                "domain inverted",
                with(r#""max":[1,0.5,0.5]"#, r#""max":[-1,0.5,0.5]"#),
                "domain.max",
            ),
            (
                "domain of two numbers",
                with(r#""max":[1,0.5,0.5]"#, r#""max":[1,0.5]"#),
                "domain.max",
            ),
            ("too many cells", with("0.0625", "0.0009765625"), "512^3"),
            (
                "fluid outside the domain",
                with("[0.375,0.5,0.3125]", "[3,0.5,0.3125]"),
                "fluid[0].box",
            ),
            (
                "no fluid",
                with(
                    r#"[{"box":{"min":[0,0,0],"max":[0.375,0.5,0.3125]}}]"#,
                    "[]",
                ),
                "at least one fluid block",
            ),
            (
                "obstacle with box and stl",
                plus(r#""obstacles":[{"box":{"min":[0,0,0],"max":[1,1,1]},"stl":"a.stl"}]"#),
                "exactly one",
            ),
            (
                "obstacle with stl and dem",
                plus(r#""obstacles":[{"stl":"a.stl","dem":"v.asc"}]"#),
                "exactly one",
            ),
            (
                "dem with a translate",
                plus(r#""obstacles":[{"dem":"v.asc","translate":[1,0,0]}]"#),
                "placed by its georeference",
            ),
            (
                "dem with z_scale zero",
                plus(r#""obstacles":[{"dem":"v.asc","z_scale":0}]"#),
                "obstacles[0].z_scale",
            ),
            (
                "dem clip inverted",
                plus(r#""obstacles":[{"dem":"v.asc","clip":{"min":[5,0],"max":[1,1]}}]"#),
                "obstacles[0].clip",
            ),
            (
                "dem as a shell",
                plus(r#""obstacles":[{"dem":"v.asc","fill":"shell"}]"#),
                "obstacles[0].fill",
            ),
            (
                "stl obstacle with zero scale",
                plus(r#""obstacles":[{"stl":"a.stl","scale":0}]"#),
                "obstacles[0].scale",
            ),
            (
                "particles per cell not a cube",
                plus(r#""physics":{"particles_per_cell":5}"#),
                "physics.particles_per_cell",
            ),
            (
                "flip ratio above 1",
                plus(r#""physics":{"flip_ratio":2}"#),
                "physics.flip_ratio",
            ),
            ("cfl zero", plus(r#""physics":{"cfl":0}"#), "physics.cfl"),
            (
                "max substeps zero",
                plus(r#""physics":{"max_substeps":0}"#),
                "physics.max_substeps",
            ),
            (
                "negative substeps",
                plus(r#""physics":{"max_substeps":-3}"#),
                "physics.max_substeps",
            ),
            (
                "unknown solver",
                with(
                    r#""tolerance":1e-4"#,
                    r#""solver":"magic","tolerance":1e-4"#,
                ),
                "pressure.solver",
            ),
            ("tolerance zero", with("1e-4", "0"), "pressure.tolerance"),
            (
                "cpu backend with jacobi",
                with(
                    r#""tolerance":1e-4"#,
                    r#""tolerance":1e-4,"backend":"cpu","solver":"jacobi""#,
                ),
                "pressure.backend",
            ),
            ("fps zero", with(r#""fps":30"#, r#""fps":0"#), "output.fps"),
            (
                "zero frames",
                with(r#""frames":5"#, r#""frames":0"#),
                "output.frames",
            ),
            (
                "no checkpoints kept",
                with(
                    r#""checkpoint_every":3"#,
                    r#""checkpoint_every":3,"checkpoints_kept":0"#,
                ),
                "output.checkpoints_kept",
            ),
            (
                "gauge name with a slash",
                with(
                    r#""fps":30"#,
                    r#""gauges":[{"name":"a/b","x":0.5,"y":0.2}],"fps":30"#,
                ),
                "output.gauges[0].name",
            ),
            ("malformed JSON", with("\"fluid\":", "\"fluid\" "), "line"),
            ("missing domain", with("\"domain\"", "\"domian\""), "domian"),
            (
                "frames of the wrong type",
                with("\"frames\":5", "\"frames\":\"two\""),
                "output.frames",
            ),
            ("zero cell size", with("0.0625", "0"), "domain.cell_size"),
            (
                "fluid block inverted",
                with("[0.375,0.5,0.3125]", "[-0.375,0.5,0.3125]"),
                "fluid[0].box.max",
            ),
            (
                "fluid velocity of the wrong type",
                with(
                    "\"max\":[0.375,0.5,0.3125]}",
                    "\"max\":[0.375,0.5,0.3125]},\"velocity\":[1]",
                ),
                "fluid[0].velocity",
            ),
            (
                "obstacle box inverted",
                plus(r#""obstacles":[{"box":{"min":[0,0,0],"max":[0,1,1]}}]"#),
                "obstacles[0].box.max",
            ),
            (
                "density correction above 10",
                plus(r#""physics":{"density_correction":11}"#),
                "physics.density_correction",
            ),
            (
                "no pressure iterations",
                with("\"max_iterations\":200", "\"max_iterations\":0"),
                "pressure.max_iterations",
            ),
            (
                "gauge outside the plan",
                with(
                    r#""fps":30"#,
                    r#""gauges":[{"name":"a","x":5,"y":0.2}],"fps":30"#,
                ),
                "output.gauges[0]",
            ),
            (
                "two gauges of one name",
                with(
                    r#""fps":30"#,
                    r#""gauges":[{"name":"a","x":0.5,"y":0.2},{"name":"a","x":0.6,"y":0.2}],"fps":30"#,
                ),
                "earlier gauge",
            ),
            (
                "flood threshold zero",
                plus(r#""flood":{"threshold":0}"#),
                "flood.threshold",
            ),
            (
                "jitter above 0.9",
                plus(r#""physics":{"jitter":1}"#),
                "physics.jitter",
            ),
            (
                "liquid density zero",
                plus(r#""physics":{"density":0}"#),
                "physics.density",
            ),
            (
                "unknown free surface",
                plus(r#""physics":{"free_surface":"foam"}"#),
                "physics.free_surface",
            ),
            (
                "mesh resolution zero",
                plus(r#""mesh":{"resolution":0}"#),
                "mesh.resolution",
            ),
            (
                "unknown boundary kind",
                plus(r#""boundaries":{"x_max":"porous"}"#),
                "boundaries.x_max",
            ),
            (
                "hydrograph times going back",
                plus(
                    r#""sources":[{"box":{"min":[0.5,0,0],"max":[0.75,0.25,0.25]},"hydrograph":[[0,1],[2,1],[1,1]]}]"#,
                ),
                "sources[0].hydrograph[2]",
            ),
            (
                "negative discharge",
                plus(
                    r#""sources":[{"box":{"min":[0.5,0,0],"max":[0.75,0.25,0.25]},"hydrograph":[[0,1],[1,-1]]}]"#,
                ),
                "sources[0].hydrograph[1]",
            ),
            (
                "source outside the domain",
                plus(
                    r#""sources":[{"box":{"min":[0.5,0,0],"max":[1.5,0.25,0.25]},"hydrograph":[[0,1],[1,1]]}]"#,
                ),
                "sources[0].box",
            ),
            (
                "negative Manning n",
                plus(r#""physics":{"manning_n":-0.02}"#),
                "physics.manning_n",
            ),
            (
                "fluid with a box and an stl",
                with(
                    r#"[{"box":{"min":[0,0,0],"max":[0.375,0.5,0.3125]}}]"#,
                    r#"[{"box":{"min":[0,0,0],"max":[0.375,0.5,0.3125]}},{"box":{"min":[0,0,0],"max":[0.1,0.1,0.1]},"stl":"a.stl"}]"#,
                ),
                "fluid[1]: give exactly one",
            ),
            (
                "fluid with neither box nor stl",
                with(
                    r#"[{"box":{"min":[0,0,0],"max":[0.375,0.5,0.3125]}}]"#,
                    r#"[{"velocity":[1,0,0]}]"#,
                ),
                "fluid[0]: give exactly one",
            ),
            (
                "mesh fluid with zero scale",
                with(
                    r#"[{"box":{"min":[0,0,0],"max":[0.375,0.5,0.3125]}}]"#,
                    r#"[{"stl":"w.stl","scale":0}]"#,
                ),
                "fluid[0].scale",
            ),
            (
                "box fluid with a translate",
                with(
                    r#"[{"box":{"min":[0,0,0],"max":[0.375,0.5,0.3125]}}]"#,
                    r#"[{"box":{"min":[0,0,0],"max":[0.375,0.5,0.3125]},"translate":[1,0,0]}]"#,
                ),
                "fluid[0]: scale, rotate_deg and translate place",
            ),
            (
                "mesh fluid with an infinite rotation",
                with(
                    r#"[{"box":{"min":[0,0,0],"max":[0.375,0.5,0.3125]}}]"#,
                    r#"[{"stl":"w.stl","rotate_deg":[0,1e400,0]}]"#,
                ),
                "fluid[0]",
            ),
            (
                "source with a box and an stl",
                plus(
                    r#""sources":[{"box":{"min":[0.5,0,0],"max":[0.75,0.25,0.25]},"stl":"in.stl","hydrograph":[[0,1],[1,1]]}]"#,
                ),
                "sources[0]: give exactly one",
            ),
            (
                "sink outside the domain",
                plus(r#""sinks":[{"box":{"min":[0.5,0,0],"max":[1.5,0.25,0.25]}}]"#),
                "sinks[0].box",
            ),
            (
                "sink with neither box nor stl",
                plus(r#""sinks":[{"scale":2}]"#),
                "sinks[0]: give exactly one",
            ),
            (
                "sink with an unknown field",
                plus(r#""sinks":[{"stl":"out.stl","velocity":[1,0,0]}]"#),
                "velocity",
            ),
            (
                "whitewater with no room",
                plus(r#""whitewater":{"enabled":true,"max_particles":0}"#),
                "whitewater.max_particles",
            ),
            (
                "whitewater potential range inverted",
                plus(r#""whitewater":{"wave_crest":[0.5,0.1]}"#),
                "whitewater.wave_crest",
            ),
            (
                "whitewater lifetime of zero",
                plus(r#""whitewater":{"lifetime":[0,1]}"#),
                "whitewater.lifetime",
            ),
            (
                "whitewater with a negative drag",
                plus(r#""whitewater":{"drag":-1}"#),
                "whitewater.drag",
            ),
            (
                "whitewater with an unknown field",
                plus(r#""whitewater":{"foam":true}"#),
                "foam",
            ),
            (
                "whitewater on the shallow-water engine",
                plus(r#""model":"shallow_water","whitewater":{"enabled":true}"#),
                "whitewater",
            ),
        ];
        let path = Path::new("s.json");
        let mut failures = Vec::new();
        for (what, text, needle) in &cases {
            match parse(text) {
                Ok(_) => failures.push(format!("{what}: accepted")),
                Err(e) => {
                    let msg = e.to_string();
                    if !msg.to_lowercase().contains(&needle.to_lowercase()) {
                        failures.push(format!("{what}: does not name '{needle}': {msg}"));
                    }
                    if !msg.contains(&path.display().to_string()) {
                        failures.push(format!("{what}: does not name the file: {msg}"));
                    }
                }
            }
        }
        assert!(failures.is_empty(), "{}", failures.join("\n"));
    }
}
