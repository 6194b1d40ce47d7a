//! Ensembles (`flip ensemble SPEC.json`, docs/ensembles.md): many bakes of
//! one scene over drawn parameters, reduced to probability and quantile
//! maps. This module plans (spec -> members' scenes on disk) and reduces
//! (members' flood rasters -> maps, `ensemble.json`); the bakes themselves
//! are scheduled by the `flip_ensemble` Python package (Ray or a local
//! pool), which the command line starts between the two.
//!
//! The ensemble folder:
//! - `ensemble.json`: written first (it marks the folder as an ensemble's)
//!   and rewritten at the end: spec, members, parameters, status, timings;
//! - `plan.json`: the members still to bake, for the scheduler;
//! - `members/NNNN/`: `scene.json`, the bake (`cache/`), `record.json`
//!   (done or failed, attempts, host, seconds), `attempt.json`, `bake.log`,
//!   and with `keep: flood` the member's `flood/` only;
//! - `maps/`: the reduced rasters (`.asc`, `.prj`, `.tif`, `.png`).

pub mod members;
pub mod products;
pub mod reduce;
pub mod sample;
pub mod spec;

use crate::cache::atomic::write_atomic;
use crate::error::CacheError;
pub use crate::error::EnsembleError;
use members::{Member, Record};
use serde_json::{json, Value};
use spec::Spec;
use std::path::{Path, PathBuf};

/// The record of the whole ensemble, in its folder.
pub const ENSEMBLE_FILE: &str = "ensemble.json";
/// The members still to bake, for the scheduler.
pub const PLAN_FILE: &str = "plan.json";
/// `format` of `ensemble.json`.
pub const FORMAT: &str = "flip-ensemble";

/// An ensemble folder with its members' scenes written.
pub struct Prepared {
    pub root: PathBuf,
    pub spec_path: PathBuf,
    pub spec: Spec,
    pub members: Vec<Member>,
    /// Per member: already done (unchanged scene, a done record).
    pub done: Vec<bool>,
}

/// Plans the ensemble of `spec_path` in `out`: every member's scene is
/// expanded and checked before anything is written; `out` must be missing,
/// empty, or an ensemble folder (its `ensemble.json`): never a folder of
/// other files.
pub fn prepare(spec_path: &Path, out: &Path) -> Result<Prepared, EnsembleError> {
    let spec = Spec::load(spec_path)?;
    let members = members::expand(&spec, spec_path)?;
    claim(out)?;
    let mut prep = Prepared {
        root: out.to_owned(),
        spec_path: spec_path.to_owned(),
        spec,
        members,
        done: Vec::new(),
    };
    if !out.join(ENSEMBLE_FILE).is_file() {
        write_record(&prep, &Value::Null)?;
    }
    prep.done = members::write_scenes(out, &prep.members)?;
    Ok(prep)
}

/// Refuses a folder that holds files and is not an ensemble's.
fn claim(out: &Path) -> Result<(), EnsembleError> {
    match std::fs::read_dir(out) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            std::fs::create_dir_all(out).map_err(|e| CacheError::io(out, e))?;
            Ok(())
        }
        Err(e) => Err(CacheError::io(out, e).into()),
        Ok(mut entries) => {
            if out.join(ENSEMBLE_FILE).is_file() || entries.next().is_none() {
                return Ok(());
            }
            Err(CacheError::Refused {
                path: out.to_owned(),
                message: format!(
                    "folder is not empty and holds no {ENSEMBLE_FILE}: not an ensemble folder; choose another --out"
                ),
            }
            .into())
        }
    }
}

impl Prepared {
    /// Members not yet done.
    pub fn pending(&self) -> Vec<&Member> {
        self.members
            .iter()
            .zip(&self.done)
            .filter(|(_, d)| !**d)
            .map(|(m, _)| m)
            .collect()
    }

    /// Writes `plan.json` for the scheduler: the `flip` binary to run, what
    /// members keep, and the pending members' folders (relative to the
    /// ensemble folder, so it can move between machines).
    pub fn write_plan(&self, flip: &Path) -> Result<PathBuf, EnsembleError> {
        let members: Vec<Value> = self
            .pending()
            .iter()
            .map(|m| {
                json!({
                    "id": m.id,
                    "dir": m.dir,
                    "resumable": m.model == crate::scene::Model::Flip,
                    "parameters": m.values,
                })
            })
            .collect();
        let plan = json!({
            "format": "flip-ensemble-plan",
            "version": 1,
            "flip": flip,
            "keep": self.spec.keep,
            "members": members,
        });
        let path = self.root.join(PLAN_FILE);
        write_atomic(&path, &serde_json::to_vec_pretty(&plan).expect("JSON"))?;
        Ok(path)
    }
}

/// The outcome of [`finish`].
pub struct Finished {
    pub done: usize,
    pub failed: Vec<(usize, String)>,
    /// Stem -> file of each map; empty unless every member is done.
    pub maps: std::collections::BTreeMap<String, String>,
    pub reduce_seconds: f64,
}

/// Reads the members' records; when all are done, reduces their rasters
/// into `maps/`. Rewrites `ensemble.json` either way (`timings` from the
/// caller, plus the reduction's).
pub fn finish(prep: &Prepared, timings: Value) -> Result<Finished, EnsembleError> {
    let records: Vec<Option<Record>> = prep.members.iter().map(|m| m.record(&prep.root)).collect();
    let mut failed = Vec::new();
    let mut done = 0;
    for (m, r) in prep.members.iter().zip(&records) {
        match r {
            Some(r) if r.is_done() => done += 1,
            Some(r) => failed.push((m.id, r.error.clone().unwrap_or_else(|| r.status.clone()))),
            None => failed.push((m.id, "not baked".into())),
        }
    }
    let mut maps = Default::default();
    let t0 = std::time::Instant::now();
    if failed.is_empty() {
        maps = reduce_members(prep, &records)?;
    }
    let reduce_seconds = t0.elapsed().as_secs_f64();
    let mut t = match timings {
        Value::Object(m) => m,
        _ => Default::default(),
    };
    t.insert("reduce_s".into(), json!(reduce_seconds));
    let out = Finished {
        done,
        failed,
        maps,
        reduce_seconds,
    };
    write_record_with(prep, &records, &out.maps, Value::Object(t))?;
    Ok(out)
}

fn reduce_members(
    prep: &Prepared,
    records: &[Option<Record>],
) -> Result<std::collections::BTreeMap<String, String>, EnsembleError> {
    let mut frame = None;
    let mut rasters = Vec::with_capacity(records.len());
    let mut first_flood = None;
    for (m, r) in prep.members.iter().zip(records) {
        let flood = r.as_ref().and_then(|r| r.flood.clone()).unwrap_or_default();
        let dir = prep.root.join(&m.dir).join(flood);
        let (f, ras) = reduce::read_member(&dir, frame.as_ref())?;
        frame.get_or_insert(f);
        first_flood.get_or_insert(dir);
        rasters.push(ras);
    }
    let (Some(frame), Some(first)) = (frame, first_flood) else {
        return Ok(Default::default());
    };
    let maps = &prep.spec.maps;
    let reduced = reduce::reduce(&rasters, &maps.depths, &maps.quantiles);
    let stems = reduce::stems(&maps.depths, &maps.quantiles);
    let wkt = std::fs::read_to_string(first.join("max_depth.prj")).ok();
    let ground = crate::flood::asc::read_asc(&first.join("ground.asc"))
        .ok()
        .filter(|g| g.ncols == frame.ncols && g.nrows == frame.nrows)
        .map(|g| reduce::south_first(&g));
    let ctx = products::Context {
        frame: &frame,
        members: rasters.len(),
        wkt: wkt.as_deref().map(str::trim),
        ground: ground.as_deref(),
    };
    products::write_maps(&prep.root, &reduced, &stems, &ctx)
}

fn write_record(prep: &Prepared, timings: &Value) -> Result<(), EnsembleError> {
    let records: Vec<Option<Record>> = prep.members.iter().map(|m| m.record(&prep.root)).collect();
    write_record_with(prep, &records, &Default::default(), timings.clone())
}

fn write_record_with(
    prep: &Prepared,
    records: &[Option<Record>],
    maps: &std::collections::BTreeMap<String, String>,
    timings: Value,
) -> Result<(), EnsembleError> {
    let members: Vec<Value> = prep
        .members
        .iter()
        .zip(records)
        .map(|(m, r)| {
            let r = r.clone().unwrap_or_default();
            json!({
                "id": m.id,
                "dir": m.dir,
                "parameters": m.values,
                "status": if r.status.is_empty() { "pending".to_string() } else { r.status.clone() },
                "flood": r.flood,
                "error": r.error,
                "attempts": r.attempts,
                "host": r.host,
                "seconds": r.seconds,
            })
        })
        .collect();
    let complete = !maps.is_empty();
    let doc = json!({
        "format": FORMAT,
        "version": 1,
        "generator": { "name": "flip", "version": env!("CARGO_PKG_VERSION") },
        "spec_file": std::fs::canonicalize(&prep.spec_path).unwrap_or_else(|_| prep.spec_path.clone()),
        "spec": prep.spec,
        "complete": complete,
        "members_done": records.iter().filter(|r| r.as_ref().is_some_and(|r| r.is_done())).count(),
        "members": members,
        "maps": maps,
        "timings": timings,
    });
    let path = prep.root.join(ENSEMBLE_FILE);
    write_atomic(&path, &serde_json::to_vec_pretty(&doc).expect("JSON"))?;
    Ok(())
}
