//! From a spec to member scenes on disk: the base scene with the fixed
//! overrides and each member's draws written at their JSON pointers, checked
//! by the scene format, its file paths made absolute (a member bakes from
//! its own folder, on any node that sees the base scene's folder), written
//! to `members/NNNN/scene.json`.
//!
//! A member's record (`members/NNNN/record.json`, written by the scheduler
//! when its bake ends) says whether it is done. A member whose scene text
//! changed since (another spec) loses its record before its new scene is
//! written, so it is baked again; a member whose scene is unchanged and
//! whose record says done is never baked again.

use super::sample::{inverse_cdf, probabilities};
use super::spec::Spec;
use crate::cache::atomic::write_atomic;
use crate::error::{CacheError, EnsembleError};
use crate::scene::{Model, Scene};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Members' folders, under the ensemble's folder.
pub const MEMBERS_DIR: &str = "members";
/// A member's record, in its folder.
pub const RECORD_FILE: &str = "record.json";

/// One planned member.
#[derive(Debug, Clone, PartialEq)]
pub struct Member {
    pub id: usize,
    /// Folder, relative to the ensemble's.
    pub dir: PathBuf,
    /// Parameter name -> drawn value.
    pub values: BTreeMap<String, Value>,
    /// The scene it bakes, as written to `dir/scene.json`.
    pub scene_text: String,
    pub model: Model,
}

/// What the scheduler wrote when the member's bake ended.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
pub struct Record {
    /// `done` or `failed`.
    pub status: String,
    /// The member's `flood/` folder, relative to its own folder.
    #[serde(default)]
    pub flood: Option<String>,
    #[serde(default)]
    pub error: Option<String>,
    #[serde(default)]
    pub attempts: u32,
    #[serde(default)]
    pub host: Option<String>,
    #[serde(default)]
    pub seconds: Option<f64>,
}

impl Record {
    pub fn is_done(&self) -> bool {
        self.status == "done" && self.flood.is_some()
    }
}

impl Member {
    pub fn scene_path(&self) -> PathBuf {
        self.dir.join("scene.json")
    }

    /// `name = value, ...` for messages.
    pub fn describe(&self) -> String {
        describe(&self.values)
    }

    /// The member's record in the ensemble folder `root`, if it has one.
    pub fn record(&self, root: &Path) -> Option<Record> {
        let text = std::fs::read(root.join(&self.dir).join(RECORD_FILE)).ok()?;
        serde_json::from_slice(&text).ok()
    }
}

/// Folder name of member `id` of `n`: at least four digits, as many as the
/// largest id needs, so the folders sort in member order.
pub fn dir_name(id: usize, n: usize) -> String {
    let width = n.saturating_sub(1).to_string().len().max(4);
    format!("{id:0width$}")
}

/// The base scene (relative to the spec file) as JSON.
pub fn base_scene(spec: &Spec, spec_path: &Path) -> Result<(PathBuf, Value), EnsembleError> {
    let dir = spec_path.parent().unwrap_or(Path::new("."));
    let path = dir.join(&spec.scene);
    let text = std::fs::read_to_string(&path).map_err(|source| EnsembleError::Io {
        path: path.clone(),
        source,
    })?;
    let value: Value = serde_json::from_str(&text).map_err(|e| EnsembleError::Spec {
        path: spec_path.to_owned(),
        field: "scene".into(),
        message: format!("{}: not JSON: {e}", path.display()),
    })?;
    Ok((path, value))
}

/// Sets `pointer` in `doc` to `value`: an existing field, or a new key of an
/// existing object (`/physics/manning_n` where `physics` has none yet).
fn set_pointer(doc: &mut Value, pointer: &str, value: Value) -> Result<(), String> {
    if let Some(slot) = doc.pointer_mut(pointer) {
        *slot = value;
        return Ok(());
    }
    let (parent, last) = pointer.rsplit_once('/').ok_or("is not a JSON pointer")?;
    let key = last.replace("~1", "/").replace("~0", "~");
    match doc.pointer_mut(parent) {
        Some(Value::Object(map)) => {
            map.insert(key, value);
            Ok(())
        }
        Some(Value::Array(a)) => Err(format!(
            "{pointer} is past the end of {parent} ({} entries)",
            a.len()
        )),
        Some(_) => Err(format!("{parent} is not an object")),
        None => Err(format!("{parent} is not in the base scene")),
    }
}

/// Every member of `spec`, expanded and checked (nothing is written).
pub fn expand(spec: &Spec, spec_path: &Path) -> Result<Vec<Member>, EnsembleError> {
    let (base_path, mut base) = base_scene(spec, spec_path)?;
    let bad = |field: String, message: String| EnsembleError::Spec {
        path: spec_path.to_owned(),
        field,
        message,
    };
    for (k, v) in &spec.set {
        set_pointer(&mut base, k, v.clone()).map_err(|m| bad(format!("set.{k}"), m))?;
    }
    let base_dir =
        std::fs::canonicalize(base_path.parent().unwrap_or(Path::new("."))).map_err(|source| {
            EnsembleError::Io {
                path: base_path.clone(),
                source,
            }
        })?;
    let n = spec.members as usize;
    let u = probabilities(spec.sampling, n, spec.parameters.len(), spec.seed);
    let mut out = Vec::with_capacity(n);
    for (id, row) in u.iter().enumerate() {
        let mut doc = base.clone();
        let mut values = BTreeMap::new();
        for (k, p) in spec.parameters.iter().enumerate() {
            let v = inverse_cdf(&p.distribution, row[k]);
            set_pointer(&mut doc, &p.path, v.clone())
                .map_err(|m| bad(format!("parameters[{k}].path"), m))?;
            values.insert(p.name.clone(), v);
        }
        let dir = Path::new(MEMBERS_DIR).join(dir_name(id, n));
        let text = serde_json::to_string(&doc).expect("a JSON value serialises");
        let scene_file = dir.join("scene.json");
        let member_err = |source| EnsembleError::Member {
            member: id,
            parameters: describe(&values),
            source,
        };
        let mut scene = Scene::parse(&text, &scene_file).map_err(member_err)?;
        scene.map_files(|p| {
            if p.is_relative() {
                *p = base_dir.join(&*p);
            }
        });
        scene.validate(&scene_file).map_err(member_err)?;
        let model = scene.model;
        let scene_text = serde_json::to_string_pretty(&scene).expect("a scene serialises") + "\n";
        out.push(Member {
            id,
            dir,
            values,
            scene_text,
            model,
        });
    }
    Ok(out)
}

fn describe(values: &BTreeMap<String, Value>) -> String {
    values
        .iter()
        .map(|(k, v)| format!("{k} = {v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Writes each member's scene under `root`, removing first the record of a
/// member whose scene changed; returns which members are already done.
pub fn write_scenes(root: &Path, members: &[Member]) -> Result<Vec<bool>, EnsembleError> {
    let mut done = Vec::with_capacity(members.len());
    for m in members {
        let dir = root.join(&m.dir);
        std::fs::create_dir_all(&dir).map_err(|e| CacheError::io(&dir, e))?;
        let scene = root.join(m.scene_path());
        let same = std::fs::read_to_string(&scene).is_ok_and(|t| t == m.scene_text);
        if !same {
            let record = dir.join(RECORD_FILE);
            match std::fs::remove_file(&record) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => return Err(CacheError::io(&record, e).into()),
            }
            write_atomic(&scene, m.scene_text.as_bytes())?;
        }
        done.push(same && m.record(root).is_some_and(|r| r.is_done()));
    }
    Ok(done)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pointers_replace_fields_add_keys_and_name_what_is_missing() {
        let mut d: Value = serde_json::json!({"physics": {}, "obstacles": [{"box": 1}]});
        set_pointer(&mut d, "/physics/manning_n", 0.03.into()).unwrap();
        set_pointer(&mut d, "/obstacles/0/box", 2.into()).unwrap();
        assert_eq!(d["physics"]["manning_n"], 0.03);
        assert_eq!(d["obstacles"][0]["box"], 2);
        let e = set_pointer(&mut d, "/obstacles/3/breach", 1.into()).unwrap_err();
        assert!(e.contains("/obstacles/3 is not in the base scene"), "{e}");
        let e = set_pointer(&mut d, "/obstacles/1", 1.into()).unwrap_err();
        assert!(e.contains("past the end"), "{e}");
    }

    #[test]
    fn folder_names_sort_in_member_order() {
        assert_eq!(dir_name(7, 20), "0007");
        assert_eq!(dir_name(7, 20_000), "00007");
    }
}
