//! `flip bake --resume`: which checkpoint a cache can continue from, and the
//! cache made ready to continue after it.

use super::{decode, list, scene_hash, Checkpoint, DIR};
use crate::cache::manifest::Manifest;
use crate::cache::{Cache, CacheWriter};
use crate::error::CacheError;
use crate::scene::Scene;
use std::path::Path;

/// What `--resume` found in a cache folder.
#[derive(Debug)]
pub enum Plan {
    /// Continue after this checkpoint's frame.
    From(Box<Checkpoint>),
    /// The cache already holds every frame of this scene.
    Complete,
    /// Nothing usable: bake from frame 1.
    Fresh,
}

/// Finds the newest checkpoint of `scene` that the cache can continue from.
/// Each one refused (corrupt, another scene, frames missing) is explained in
/// `notes`, and the next older one is tried.
pub fn plan(cache_dir: &Path, scene: &Scene, notes: &mut Vec<String>) -> Plan {
    let cache = match Cache::open(cache_dir) {
        Ok(c) => c,
        Err(e) => {
            notes.push(format!("nothing to resume ({e}); starting a new bake"));
            return Plan::Fresh;
        }
    };
    let m = &cache.manifest;
    let hash = scene_hash(scene);
    let same_scene =
        serde_json::from_value::<Scene>(m.scene.clone()).is_ok_and(|s| scene_hash(&s) == hash);
    let listed_through = |k: u32| {
        (1..=k).all(|f| {
            m.frame(f)
                .is_some_and(|e| cache_dir.join(&e.points).is_file())
        })
    };
    if same_scene && listed_through(scene.output.frames) {
        return Plan::Complete;
    }
    for (frame, path) in list(cache_dir) {
        let name = path.display();
        let c = match std::fs::read(&path)
            .map_err(|e| CacheError::io(&path, e))
            .and_then(|b| decode(&b, &path))
        {
            Ok(c) => c,
            Err(e) => {
                notes.push(format!("checkpoint refused: {e}"));
                continue;
            }
        };
        let why = if c.scene_hash != hash {
            Some("it was written for a different scene (the scene file changed since)".to_owned())
        } else if c.frame != frame {
            Some(format!(
                "it holds frame {} but is named for frame {frame}",
                c.frame
            ))
        } else if c.frame >= scene.output.frames {
            Some(format!(
                "it is at frame {}, not before the last frame {}",
                c.frame, scene.output.frames
            ))
        } else if c.snapshot.pressure.len()
            != scene
                .domain
                .grid()
                .iter()
                .map(|&n| n as usize)
                .product::<usize>()
            || c.snapshot.velocities.len() != c.snapshot.positions.len()
        {
            Some("its grid or particle arrays do not match the scene".to_owned())
        } else if !same_scene || !listed_through(c.frame) {
            Some(format!(
                "cache.json does not list every frame up to {} with its file",
                c.frame
            ))
        } else {
            None
        };
        match why {
            Some(w) => notes.push(format!("checkpoint {name} refused: {w}")),
            None => return Plan::From(Box::new(c)),
        }
    }
    notes.push(format!(
        "no usable checkpoint in {}; starting a new bake",
        cache_dir.join(DIR).display()
    ));
    Plan::Fresh
}

/// Number in a frame file name `frame_NNNNNN.ply` (or its temporary form).
fn frame_of(name: &str) -> Option<u32> {
    let n = name.strip_prefix('.').unwrap_or(name);
    n.strip_prefix("frame_")?.split('.').next()?.parse().ok()
}

/// Prepares the cache to continue after checkpoint `c`: frames, temporary
/// files and checkpoints newer than it are deleted, and the manifest lists
/// frames up to `c.frame` (with `frame_end` of the scene as now asked).
pub fn reopen(cache_dir: &Path, scene: &Scene, c: &Checkpoint) -> Result<CacheWriter, CacheError> {
    let cache = Cache::open(cache_dir)?;
    let mut manifest: Manifest = cache.manifest;
    for sub in ["points", "mesh", "whitewater", DIR] {
        let dir = cache_dir.join(sub);
        for e in std::fs::read_dir(&dir).into_iter().flatten().flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            // Only the cache's own names: a user's file here is kept.
            let rel = Path::new(sub).join(&name);
            if !crate::cache::owned::cache_pattern(&rel) {
                continue;
            }
            let stale = name.ends_with(".tmp") || frame_of(&name).is_some_and(|f| f > c.frame);
            if stale {
                std::fs::remove_file(e.path()).map_err(|err| CacheError::io(e.path(), err))?;
            }
        }
    }
    for (frame, path) in list(cache_dir) {
        if frame > c.frame {
            std::fs::remove_file(&path).map_err(|e| CacheError::io(&path, e))?;
        }
    }
    manifest.frame_end = scene.output.frames;
    manifest.scene =
        serde_json::to_value(scene).map_err(|e| CacheError::format(cache_dir, e.to_string()))?;
    CacheWriter::reopen(cache_dir, manifest, c.frame)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_numbers_of_file_names() {
        assert_eq!(frame_of("frame_000012.ply"), Some(12));
        assert_eq!(frame_of(".frame_000012.ply.tmp"), Some(12));
        assert_eq!(frame_of("notes.txt"), None);
    }
}
