//! Which files of an output folder are a cache's own, so that a new bake
//! replaces exactly those and never a file a user keeps beside them
//! (docs/cache-format.md, "What a bake replaces").
//!
//! A cache owns the files its manifest lists (frames, meshes, flood
//! products, the scene bundle) and the files in its sub-folders that carry
//! its own naming patterns (`points/frame_NNNNNN.ply` of a frame being
//! written when a bake died, `checkpoints/ckpt_NNNNNN.bin`, the atomic
//! writer's `.NAME.tmp`). Everything else is foreign: never deleted, and
//! never overwritten (a bake that would write over one is refused, naming
//! it). A folder that is not a cache owns nothing.

use super::bundle;
use super::manifest::Manifest;
use crate::error::CacheError;
use crate::scene::Scene;
use std::collections::BTreeSet;
use std::path::{Component, Path, PathBuf};

/// The lock a bake holds on its output folder (`super::lock`); never a
/// foreign file.
pub const LOCK_FILE: &str = ".flip-bake.lock";

/// Names of the flood layers (`flood/NAME.asc`, `.tif`, `.prj`, `.png`). The cache
/// sits below `flood` in the layers, so the list is kept here and
/// `flood::raster::Layer::name` is tested against it.
pub const FLOOD_LAYERS: [&str; 12] = [
    "max_depth",
    "arrival_time",
    "max_speed",
    "max_hazard",
    "time_wet",
    "ground",
    "max_wse",
    "time_of_peak",
    "hazard_arr",
    "hazard_rating",
    "hazard_rating_class",
    "recession_time",
];

/// Sub-folders a bake writes frames, products and checkpoints into.
pub const PRODUCT_DIRS: [&str; 5] = [
    "points",
    "mesh",
    "whitewater",
    "flood",
    super::checkpoint::DIR,
];

/// The name a file has before the atomic writer renames it (`.NAME.tmp`),
/// or `None` for a name that is not a temporary one.
fn untemp(name: &str) -> Option<&str> {
    name.strip_prefix('.')?.strip_suffix(".tmp")
}

/// `PREFIX` + at least six digits + `SUFFIX`: the frame and checkpoint
/// names (`frame_000012.ply`, `ckpt_000010.bin`).
fn numbered(name: &str, prefix: &str, suffix: &str) -> bool {
    name.strip_prefix(prefix)
        .and_then(|n| n.strip_suffix(suffix))
        .is_some_and(|d| d.len() >= 6 && d.bytes().all(|b| b.is_ascii_digit()))
}

/// Whether a gauge CSV name (`NAME.csv`) is one a scene could give
/// (`Output::validate`'s rule: letters, digits, `-`, `_`, `.`).
fn gauge_csv(name: &str) -> bool {
    name.strip_suffix(".csv").is_some_and(|g| {
        !g.is_empty()
            && !g.starts_with('.')
            && g.chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
    })
}

/// Whether `rel` (relative to the output folder) carries one of the names
/// a cache gives its frames, products and checkpoints, or their
/// temporary forms. Gauge and line CSVs are not matched by pattern (any
/// CSV could be a user's): a cache owns those its manifest lists.
pub fn cache_pattern(rel: &Path) -> bool {
    let parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    let parts: Vec<&str> = parts.iter().map(String::as_str).collect();
    let plain = |name: &str| untemp(name).unwrap_or(name).to_owned();
    match parts.as_slice() {
        [name] => plain(name) == "cache.json",
        [dir, name] if *dir == bundle::DIR => plain(name) == "scene.json",
        [dir, name] if *dir == "points" || *dir == "mesh" || *dir == "whitewater" => {
            numbered(&plain(name), "frame_", ".ply")
        }
        [dir, name] if *dir == super::checkpoint::DIR => numbered(&plain(name), "ckpt_", ".bin"),
        ["flood", name] => {
            let n = plain(name);
            n == "summary.json"
                || n == "extent.geojson"
                || FLOOD_LAYERS.iter().any(|l| {
                    [".asc", ".tif", ".prj", ".png"]
                        .iter()
                        .any(|ext| n == format!("{l}{ext}"))
                })
        }
        ["flood", "gauges" | "lines", name] => untemp(name).is_some_and(gauge_csv),
        _ => false,
    }
}

/// A path from a manifest, if it is a plain relative path inside the
/// cache's product folders or bundle (no `..`, not absolute): a manifest
/// edited to name `../thesis.txt` owns nothing.
fn listed_path(s: &str) -> Option<PathBuf> {
    let p = PathBuf::from(s);
    let mut parts = p.components();
    let first = match parts.next()? {
        Component::Normal(f) => f.to_string_lossy().into_owned(),
        _ => return None,
    };
    let inside = PRODUCT_DIRS.contains(&first.as_str()) || first == bundle::DIR;
    let rest_plain = parts.all(|c| matches!(c, Component::Normal(_)));
    (inside && rest_plain && p.components().count() >= 2).then_some(p)
}

/// Every string value in a JSON tree (the flood entry lists its files as
/// values, gauges in a nested object).
fn strings(v: &serde_json::Value, out: &mut Vec<String>) {
    match v {
        serde_json::Value::String(s) => out.push(s.clone()),
        serde_json::Value::Array(a) => a.iter().for_each(|x| strings(x, out)),
        serde_json::Value::Object(o) => o.values().for_each(|x| strings(x, out)),
        _ => {}
    }
}

/// The files the bundle of `scene` holds, relative to the cache folder
/// (`scene/scene.json` and `scene/NAME` for every file it names; a DEM's
/// `.prj` is counted whether or not one is beside it).
pub fn bundle_paths(scene: &Scene) -> Vec<PathBuf> {
    let root = Path::new(bundle::DIR);
    let mut out = vec![PathBuf::from(bundle::SCENE_FILE)];
    for rel in scene.named_files() {
        out.push(root.join(bundle::bundled_name(&rel)));
    }
    for o in &scene.obstacles {
        if let Some(d) = &o.dem {
            out.push(root.join(bundle::bundled_name(&d.with_extension("prj"))));
        }
    }
    out
}

/// The files the manifest of the cache in `dir` lists (relative paths):
/// frames, meshes, flood products, and the scene bundle as its
/// `scene/scene.json` names it. Empty when `dir` holds no readable manifest.
pub fn listed(dir: &Path) -> BTreeSet<PathBuf> {
    let mut out = BTreeSet::new();
    let Some(m) = std::fs::read(Manifest::path(dir))
        .ok()
        .and_then(|b| serde_json::from_slice::<serde_json::Value>(&b).ok())
    else {
        return out;
    };
    let mut names = Vec::new();
    if let Some(frames) = m.get("frames").and_then(|f| f.as_array()) {
        for f in frames {
            for key in ["points", "mesh", "whitewater"] {
                if let Some(s) = f.get(key).and_then(|v| v.as_str()) {
                    names.push(s.to_owned());
                }
            }
        }
    }
    if let Some(flood) = m.get(super::manifest::FLOOD_KEY) {
        strings(flood, &mut names);
    }
    out.extend(names.iter().filter_map(|s| listed_path(s)));
    // The bundle: the files its own scene.json names.
    let bundled = std::fs::read(dir.join(bundle::SCENE_FILE))
        .ok()
        .and_then(|b| serde_json::from_slice::<Scene>(&b).ok());
    if let Some(scene) = bundled {
        out.extend(bundle_paths(&scene));
    }
    out
}

/// What an output folder holds, sorted into the cache's own files and
/// everyone else's (paths relative to the folder; the lock file is
/// neither).
#[derive(Debug, Default)]
pub struct Holdings {
    /// Whether the folder holds a flip cache's manifest.
    pub cache: bool,
    pub owned: Vec<PathBuf>,
    pub foreign: Vec<PathBuf>,
}

impl Holdings {
    /// Sorts every file under `dir` (symbolic links are files: never
    /// followed). In a cache, a file is owned when the manifest lists it
    /// or it carries a cache name ([`cache_pattern`]); in any other folder
    /// every file is foreign.
    pub fn of(dir: &Path) -> Result<Holdings, CacheError> {
        let cache = super::writer::is_cache(dir);
        let listed = if cache { listed(dir) } else { BTreeSet::new() };
        let mut h = Holdings {
            cache,
            ..Default::default()
        };
        let mut files = Vec::new();
        walk(dir, Path::new(""), &mut files)?;
        for rel in files {
            if rel == Path::new(LOCK_FILE) {
                continue;
            }
            // A listed file's temporary form (`.NAME.tmp`) is the cache's
            // too: what a bake killed mid-write leaves.
            let untemped = rel
                .file_name()
                .and_then(|n| untemp(&n.to_string_lossy()).map(|u| rel.with_file_name(u)));
            let listed_temp = untemped.is_some_and(|u| listed.contains(&u));
            if cache && (listed.contains(&rel) || listed_temp || cache_pattern(&rel)) {
                h.owned.push(rel);
            } else {
                h.foreign.push(rel);
            }
        }
        Ok(h)
    }

    /// The foreign files a bake of `scene` would write over: files with a
    /// cache name ([`cache_pattern`]), the scene's gauge and line CSVs, and
    /// the bundle's files.
    pub fn collisions(&self, scene: &Scene) -> Vec<PathBuf> {
        let bundle = bundle_paths(scene);
        let gauges: Vec<PathBuf> = scene
            .output
            .gauges
            .iter()
            .map(|g| PathBuf::from(format!("flood/gauges/{}.csv", g.name)))
            .chain(
                scene
                    .flood
                    .lines
                    .iter()
                    .map(|l| PathBuf::from(format!("flood/lines/{}.csv", l.name))),
            )
            .collect();
        let written = |rel: &Path| {
            let plain = rel
                .file_name()
                .and_then(|n| untemp(&n.to_string_lossy()).map(str::to_owned))
                .map_or_else(|| rel.to_owned(), |n| rel.with_file_name(n));
            cache_pattern(rel) || bundle.contains(&plain) || gauges.contains(&plain)
        };
        self.foreign
            .iter()
            .filter(|rel| written(rel))
            .cloned()
            .collect()
    }
}

/// Appends the files under `dir/rel` to `out`, relative to `dir`.
fn walk(dir: &Path, rel: &Path, out: &mut Vec<PathBuf>) -> Result<(), CacheError> {
    let here = dir.join(rel);
    let entries = std::fs::read_dir(&here).map_err(|e| CacheError::io(&here, e))?;
    for e in entries {
        let e = e.map_err(|err| CacheError::io(&here, err))?;
        let child = rel.join(e.file_name());
        let kind = e.file_type().map_err(|err| CacheError::io(e.path(), err))?;
        if kind.is_dir() {
            walk(dir, &child, out)?;
        } else {
            out.push(child);
        }
    }
    Ok(())
}

/// "a, b, c and 4 more": at most ten paths of `files`, for a message.
pub fn name_some(files: &[PathBuf]) -> String {
    const SHOWN: usize = 10;
    let mut s: Vec<String> = files
        .iter()
        .take(SHOWN)
        .map(|p| p.display().to_string())
        .collect();
    if files.len() > SHOWN {
        s.push(format!("and {} more", files.len() - SHOWN));
    }
    s.join(", ")
}

/// Deletes the cache's own files under `dir` (`owned`, relative paths) in
/// the product folders, then those folders if that left them empty. The
/// manifest and the bundle are not deleted: the new bake rewrites the
/// first and replaces the second in place (`bundle::write`).
pub fn remove_owned(dir: &Path, owned: &[PathBuf]) -> Result<(), CacheError> {
    for rel in owned {
        let top = rel.components().next().map(|c| c.as_os_str().to_owned());
        let in_products = top.is_some_and(|t| PRODUCT_DIRS.iter().any(|d| t == *d));
        if !in_products {
            continue;
        }
        let p = dir.join(rel);
        match std::fs::remove_file(&p) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(CacheError::io(&p, e)),
        }
    }
    // Deepest first; a folder still holding a user's file stays.
    for sub in [
        "flood/gauges",
        "points",
        "mesh",
        "whitewater",
        "flood",
        super::checkpoint::DIR,
    ] {
        let _ = std::fs::remove_dir(dir.join(sub));
    }
    Ok(())
}

/// What [`free`] did.
#[derive(Debug, Default)]
pub struct Freed {
    /// The cache's own files, deleted (relative paths).
    pub removed: Vec<PathBuf>,
    /// Every other file, left where it was.
    pub kept: Vec<PathBuf>,
}

/// Deletes a cache: exactly its own files (frames, meshes, flood
/// products, checkpoints, the bundle, the manifest last, so an interrupted
/// free leaves a cache that lists what is left), then its folders that
/// this left empty, the output folder included. Every other file stays.
/// Refused for a folder that is not a cache, and while a bake holds its
/// lock (`flip free`, the add-on's Free button).
pub fn free(dir: &Path) -> Result<Freed, CacheError> {
    if !super::writer::is_cache(dir) {
        return Err(CacheError::Refused {
            path: dir.into(),
            message: "is not a flip cache (no cache.json of ours); nothing was deleted".into(),
        });
    }
    let lock = super::lock::BakeLock::acquire(dir)?;
    let held = Holdings::of(dir)?;
    let manifest = Path::new("cache.json");
    let mut removed = Vec::new();
    for rel in held.owned.iter().filter(|r| *r != manifest) {
        let p = dir.join(rel);
        match std::fs::remove_file(&p) {
            Ok(()) => removed.push(rel.clone()),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(CacheError::io(&p, e)),
        }
    }
    let m = dir.join(manifest);
    std::fs::remove_file(&m).map_err(|e| CacheError::io(&m, e))?;
    removed.push(manifest.to_owned());
    // Folders left empty, deepest first (a folder with a user's file stays).
    let mut dirs: BTreeSet<PathBuf> = BTreeSet::new();
    for rel in &removed {
        let mut d = rel.parent();
        while let Some(x) = d.filter(|x| !x.as_os_str().is_empty()) {
            dirs.insert(x.to_owned());
            d = x.parent();
        }
    }
    let mut dirs: Vec<PathBuf> = dirs.into_iter().collect();
    dirs.sort_by_key(|d| std::cmp::Reverse(d.components().count()));
    for d in dirs {
        let _ = std::fs::remove_dir(dir.join(d));
    }
    drop(lock);
    let _ = std::fs::remove_dir(dir);
    Ok(Freed {
        removed,
        kept: held.foreign,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cache_names_are_recognised_and_others_are_not() {
        for own in [
            "cache.json",
            ".cache.json.tmp",
            "points/frame_000001.ply",
            "points/.frame_000012.ply.tmp",
            "points/frame_1234567.ply",
            "mesh/frame_000003.ply",
            "checkpoints/ckpt_000010.bin",
            "checkpoints/.ckpt_000010.bin.tmp",
            "flood/max_depth.asc",
            "flood/arrival_time.png",
            "flood/ground.prj",
            "flood/summary.json",
            "flood/.summary.json.tmp",
            "flood/gauges/.bridge.csv.tmp",
            "flood/max_depth.tif",
            "flood/extent.geojson",
            "flood/lines/.weir.csv.tmp",
            "scene/scene.json",
            "scene/.scene.json.tmp",
        ] {
            assert!(cache_pattern(Path::new(own)), "{own}");
        }
        for foreign in [
            "notes.txt",
            "points/notes.txt",
            "points/frame_1.ply",
            "points/frame_000001.ply.bak",
            "points/sub/frame_000001.ply",
            "mesh/render.blend",
            "checkpoints/ckpt_000010.bin.old",
            "flood/my_map.png",
            "flood/gauges/bridge.csv",
            "flood/lines/weir.csv",
            "scene.json",
            "scene/notes.txt",
            "frame_000001.ply",
        ] {
            assert!(!cache_pattern(Path::new(foreign)), "{foreign}");
        }
    }

    #[test]
    #[cfg(unix)]
    fn a_linked_product_folder_is_refused_and_its_target_untouched() {
        let t = tempfile::tempdir().unwrap();
        let elsewhere = t.path().join("elsewhere");
        std::fs::create_dir_all(&elsewhere).unwrap();
        std::fs::write(elsewhere.join("frame_000001.ply"), b"mine").unwrap();
        let out = t.path().join("out");
        std::fs::create_dir_all(&out).unwrap();
        std::os::unix::fs::symlink(&elsewhere, out.join("points")).unwrap();
        let scene = Scene::parse(
            r#"{"domain":{"min":[0,0,0],"max":[1,1,1],"cell_size":0.25},
                "fluid":[{"box":{"min":[0,0,0],"max":[0.5,0.5,0.5]}}]}"#,
            Path::new("s.json"),
        )
        .unwrap();
        let e = crate::cache::CacheWriter::create(&out, &scene, true)
            .err()
            .expect("refused");
        assert!(e.to_string().contains("symbolic link"), "{e}");
        assert_eq!(
            std::fs::read(elsewhere.join("frame_000001.ply")).unwrap(),
            b"mine"
        );
    }

    #[test]
    fn listed_paths_stay_inside_the_cache() {
        assert!(listed_path("points/frame_000001.ply").is_some());
        assert!(listed_path("flood/gauges/a.csv").is_some());
        assert!(listed_path("../thesis.txt").is_none());
        assert!(listed_path("/etc/passwd").is_none());
        assert!(listed_path("points/../../x").is_none());
        assert!(listed_path("thesis.txt").is_none());
        assert!(listed_path("points").is_none());
    }
}
