//! The scene inside the cache (`scene/`): the bake writes the resolved scene
//! and a copy of every file it names (STL obstacles), so a cache moved to
//! another folder or machine re-meshes and re-maps exactly as where it was
//! baked. The manifest's `scene_dir` is then the relative `"scene"`.
//!
//! A file the scene names by a plain relative path (`meshes/wall.stl`) keeps
//! that path under `scene/`; `..` components become `_up` and an absolute
//! path is put under `_abs/`, so nothing is ever written outside `scene/`.
//! [`bundled_name`] is that mapping, used by the writer and by the reader.

use super::atomic::write_atomic;
use crate::error::CacheError;
use crate::scene::Scene;
use std::path::{Component, Path, PathBuf};

/// Folder of the bundled scene, relative to the cache folder.
pub const DIR: &str = "scene";
/// The resolved scene, with its file paths as bundled.
pub const SCENE_FILE: &str = "scene/scene.json";

/// Where a file the scene names as `rel` lies under `scene/`.
pub fn bundled_name(rel: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in rel.components() {
        match c {
            Component::Normal(part) => out.push(part),
            Component::ParentDir => out.push("_up"),
            Component::RootDir | Component::Prefix(_) => {
                if out.as_os_str().is_empty() {
                    out.push("_abs");
                }
            }
            Component::CurDir => {}
        }
    }
    out
}

/// The scene with every file path replaced by its bundled name.
pub fn bundled_scene(scene: &Scene) -> Scene {
    let mut s = scene.clone();
    for o in &mut s.obstacles {
        if let Some(p) = &o.stl {
            o.stl = Some(bundled_name(p));
        }
    }
    s
}

/// Writes `cache_dir/scene/`: the resolved scene and a copy of each file it
/// names, read from `scene_dir` (the folder the scene's paths are relative to).
pub fn write(cache_dir: &Path, scene: &Scene, scene_dir: &Path) -> Result<(), CacheError> {
    let root = cache_dir.join(DIR);
    if root.is_dir() {
        std::fs::remove_dir_all(&root).map_err(|e| CacheError::io(&root, e))?;
    }
    std::fs::create_dir_all(&root).map_err(|e| CacheError::io(&root, e))?;
    for rel in scene.obstacles.iter().filter_map(|o| o.stl.as_ref()) {
        let from = scene_dir.join(rel);
        let to = root.join(bundled_name(rel));
        if to.is_file() {
            continue;
        }
        if let Some(parent) = to.parent() {
            std::fs::create_dir_all(parent).map_err(|e| CacheError::io(parent, e))?;
        }
        let bytes = std::fs::read(&from).map_err(|e| CacheError::io(&from, e))?;
        write_atomic(&to, &bytes)?;
    }
    let path = cache_dir.join(SCENE_FILE);
    let text = serde_json::to_vec_pretty(&bundled_scene(scene))
        .map_err(|e| CacheError::format(&path, e.to_string()))?;
    write_atomic(&path, &text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bundled_names_stay_inside_the_bundle() {
        assert_eq!(bundled_name(Path::new("a/b.stl")), Path::new("a/b.stl"));
        assert_eq!(bundled_name(Path::new("./b.stl")), Path::new("b.stl"));
        assert_eq!(
            bundled_name(Path::new("../m/b.stl")),
            Path::new("_up/m/b.stl")
        );
        assert_eq!(
            bundled_name(Path::new("/abs/b.stl")),
            Path::new("_abs/abs/b.stl")
        );
    }
}
