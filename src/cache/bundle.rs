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
    s.map_files(|p| *p = bundled_name(p));
    s
}

/// Writes `cache_dir/scene/`: the resolved scene and a copy of each file it
/// names, read from `scene_dir` (the folder the scene's paths are relative
/// to). Files are replaced atomically in place, each read before it is
/// written, so a scene baked from a cache's own bundle (`flip bake
/// CACHE/scene/scene.json -o CACHE`) bundles itself; files an earlier
/// bundle named (its own `scene/scene.json` says which) that this scene
/// does not name are removed, and nothing else under `scene/` is touched.
pub fn write(cache_dir: &Path, scene: &Scene, scene_dir: &Path) -> Result<(), CacheError> {
    let root = cache_dir.join(DIR);
    // What the bundle held before, read before anything is replaced.
    let earlier: Vec<PathBuf> = std::fs::read(cache_dir.join(SCENE_FILE))
        .ok()
        .and_then(|b| serde_json::from_slice::<Scene>(&b).ok())
        .map(|old| {
            super::owned::bundle_paths(&old)
                .into_iter()
                .map(|rel| cache_dir.join(rel))
                .collect()
        })
        .unwrap_or_default();
    // The bundle's scene first: it names the copies that follow, so a bake
    // killed between two copies leaves files its cache owns (listed), never
    // copies that a re-bake into the folder would take for someone else's.
    std::fs::create_dir_all(&root).map_err(|e| CacheError::io(&root, e))?;
    let path = cache_dir.join(SCENE_FILE);
    let text = serde_json::to_vec_pretty(&bundled_scene(scene))
        .map_err(|e| CacheError::format(&path, e.to_string()))?;
    write_if_changed(&path, &text)?;
    let mut keep = vec![cache_dir.join(SCENE_FILE)];
    for rel in bundled_files(scene, scene_dir) {
        let rel = &rel;
        let from = scene_dir.join(rel);
        let to = root.join(bundled_name(rel));
        let bytes = std::fs::read(&from).map_err(|e| CacheError::io(&from, e))?;
        if keep.contains(&to) {
            // Named twice, perhaps spelt differently: it must be one file.
            if std::fs::read(&to).is_ok_and(|b| b != bytes) {
                return Err(CacheError::Refused {
                    path: from,
                    message: format!(
                        "two different files of the scene would be bundled as {}; rename one",
                        to.display()
                    ),
                });
            }
            continue;
        }
        if let Some(parent) = to.parent() {
            std::fs::create_dir_all(parent).map_err(|e| CacheError::io(parent, e))?;
        }
        write_if_changed(&to, &bytes)?;
        keep.push(to);
    }
    remove_earlier(&root, &earlier, &keep)
}

/// The files a scene names, relative to its folder: STL meshes (obstacles,
/// fluids, sources, sinks), DEMs and roughness rasters, and the `.prj`
/// beside a DEM when there is one (it carries the DEM's reference system).
fn bundled_files(scene: &Scene, scene_dir: &Path) -> Vec<PathBuf> {
    let mut out = scene.named_files();
    for o in &scene.obstacles {
        if let Some(d) = &o.dem {
            let prj = d.with_extension("prj");
            if scene_dir.join(&prj).is_file() {
                out.push(prj);
            }
        }
    }
    out
}

/// Writes `bytes` atomically unless the file already holds them (a re-bake
/// or a resume of the same scene touches nothing).
fn write_if_changed(path: &Path, bytes: &[u8]) -> Result<(), CacheError> {
    if std::fs::read(path).is_ok_and(|old| old == bytes) {
        return Ok(());
    }
    write_atomic(path, bytes)
}

/// Deletes the files of an earlier bundle (`earlier`) that are not in
/// `keep`, then the folders under `root` that this left empty.
fn remove_earlier(root: &Path, earlier: &[PathBuf], keep: &[PathBuf]) -> Result<(), CacheError> {
    for p in earlier.iter().filter(|p| !keep.contains(p)) {
        match std::fs::remove_file(p) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(CacheError::io(p, e)),
        }
        // Up to (not including) the bundle's root, while empty.
        let mut dir = p.parent();
        while let Some(d) = dir.filter(|d| d.starts_with(root) && *d != root) {
            if std::fs::remove_dir(d).is_err() {
                break;
            }
            dir = d.parent();
        }
    }
    Ok(())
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

    fn scene_naming(stl: &str) -> Scene {
        let text = format!(
            r#"{{"domain":{{"min":[0,0,0],"max":[1,1,1],"cell_size":0.25}},
                "fluid":[{{"box":{{"min":[0,0,0],"max":[0.5,0.5,0.5]}}}}],
                "obstacles":[{{"stl":"{stl}"}}]}}"#
        );
        Scene::parse(&text, Path::new("s.json")).unwrap()
    }

    #[test]
    fn a_bundle_holds_the_scene_and_its_files_and_can_bundle_itself() {
        let t = tempfile::tempdir().unwrap();
        let scenes = t.path().join("scenes");
        std::fs::create_dir_all(t.path().join("m")).unwrap();
        std::fs::create_dir_all(&scenes).unwrap();
        std::fs::write(t.path().join("m/a.stl"), b"solid a").unwrap();
        std::fs::write(scenes.join("b.stl"), b"solid b").unwrap();
        let cache = t.path().join("cache");
        write(&cache, &scene_naming("../m/a.stl"), &scenes).unwrap();
        assert_eq!(
            std::fs::read(cache.join("scene/_up/m/a.stl")).unwrap(),
            b"solid a"
        );
        let bundled: Scene =
            serde_json::from_slice(&std::fs::read(cache.join(SCENE_FILE)).unwrap()).unwrap();
        assert_eq!(bundled, bundled_scene(&scene_naming("../m/a.stl")));
        // Baked again from its own bundle: the files stay.
        write(&cache, &bundled, &cache.join(DIR)).unwrap();
        assert_eq!(
            std::fs::read(cache.join("scene/_up/m/a.stl")).unwrap(),
            b"solid a"
        );
        // Another scene: its file comes in, the old one goes.
        write(&cache, &scene_naming("b.stl"), &scenes).unwrap();
        assert!(cache.join("scene/b.stl").is_file());
        assert!(!cache.join("scene/_up").exists());
    }

    #[test]
    fn a_file_the_bundle_never_named_stays() {
        let t = tempfile::tempdir().unwrap();
        std::fs::write(t.path().join("a.stl"), b"solid a").unwrap();
        std::fs::write(t.path().join("b.stl"), b"solid b").unwrap();
        let cache = t.path().join("cache");
        write(&cache, &scene_naming("a.stl"), t.path()).unwrap();
        std::fs::write(cache.join("scene/notes.txt"), b"mine").unwrap();
        write(&cache, &scene_naming("b.stl"), t.path()).unwrap();
        assert!(
            !cache.join("scene/a.stl").exists(),
            "the earlier bundle's file"
        );
        assert_eq!(
            std::fs::read(cache.join("scene/notes.txt")).unwrap(),
            b"mine"
        );
    }

    #[test]
    fn a_folder_that_is_not_a_cache_keeps_its_own_scene_folder() {
        let t = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(t.path().join("scene")).unwrap();
        std::fs::write(t.path().join("scene/mine.stl"), b"precious").unwrap();
        let e = crate::cache::CacheWriter::create(t.path(), &scene_naming("x.stl"), true)
            .err()
            .expect("refused");
        assert!(e.to_string().contains("scene bundle"), "{e}");
        assert!(t.path().join("scene/mine.stl").is_file());
    }

    #[test]
    fn two_files_of_one_bundled_name_are_refused() {
        let t = tempfile::tempdir().unwrap();
        let scenes = t.path().join("scenes");
        std::fs::create_dir_all(scenes.join("_up")).unwrap();
        std::fs::write(t.path().join("a.stl"), b"solid outside").unwrap();
        std::fs::write(scenes.join("_up/a.stl"), b"solid inside").unwrap();
        let mut scene = scene_naming("../a.stl");
        let mut twin = scene.obstacles[0].clone();
        twin.stl = Some("_up/a.stl".into());
        scene.obstacles.push(twin);
        let e = write(&t.path().join("cache"), &scene, &scenes).unwrap_err();
        assert!(e.to_string().contains("rename one"), "{e}");
        // The same file named twice is fine.
        let mut same = scene_naming("./b.stl");
        std::fs::write(scenes.join("b.stl"), b"solid b").unwrap();
        let mut twin = same.obstacles[0].clone();
        twin.stl = Some("b.stl".into());
        same.obstacles.push(twin);
        write(&t.path().join("cache2"), &same, &scenes).unwrap();
    }
}
