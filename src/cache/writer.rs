//! Writes a cache frame by frame. Each frame file is written atomically and the
//! manifest is rewritten after it, so the cache is valid after any frame.

use super::atomic::write_atomic_with;
use super::manifest::{
    Bounds, FrameEntry, Generator, Manifest, CRS_KEY, FORMAT, VERSION, WORLD_OFFSET_KEY,
};
use super::owned::{name_some, remove_owned, Holdings};
use super::{frame_file_name, ply, PointFrame};
use crate::error::CacheError;
use crate::scene::Scene;
use std::path::{Path, PathBuf};

pub struct CacheWriter {
    dir: PathBuf,
    manifest: Manifest,
}

/// Is `dir` an existing flip cache (has a readable manifest of our format)?
pub fn is_cache(dir: &Path) -> bool {
    std::fs::read(Manifest::path(dir))
        .ok()
        .and_then(|b| serde_json::from_slice::<serde_json::Value>(&b).ok())
        .and_then(|v| {
            v.get("format")
                .and_then(|f| f.as_str())
                .map(|f| f == FORMAT)
        })
        .unwrap_or(false)
}

impl CacheWriter {
    /// Prepares `dir` for a new bake. The cache's own files (those its
    /// manifest lists and those carrying its names, `owned::Holdings`) are
    /// replaced; any other file is left untouched. A folder holding files
    /// that are not a cache's own is refused unless `force` (then the cache
    /// is written beside them), and refused even with `force` when the bake
    /// would write over one of them (the message names them).
    pub fn create(dir: &Path, scene: &Scene, force: bool) -> Result<CacheWriter, CacheError> {
        if dir.exists() && !dir.is_dir() {
            return Err(CacheError::Refused {
                path: dir.into(),
                message: "output path exists and is not a folder".into(),
            });
        }
        if dir.is_dir() {
            // A linked sub-folder would take the cache's writes elsewhere,
            // past the foreign-file checks (links are never followed).
            for sub in super::owned::PRODUCT_DIRS
                .iter()
                .chain([&super::bundle::DIR])
            {
                let p = dir.join(sub);
                // (A plain file there fails the first write into it, naming it.)
                if std::fs::symlink_metadata(&p).is_ok_and(|m| m.file_type().is_symlink()) {
                    return Err(CacheError::Refused {
                        path: p,
                        message: "is a symbolic link where the cache writes its own folder; the cache's files would land behind it: remove the link or choose another output folder".into(),
                    });
                }
            }
            let held = Holdings::of(dir)?;
            if !held.foreign.is_empty() && !held.cache && !force {
                return Err(CacheError::Refused {
                    path: dir.into(),
                    message: format!(
                        "folder is not empty and is not a flip cache (it holds {}); pass --force to write the cache beside these files (they are left untouched)",
                        name_some(&held.foreign)
                    ),
                });
            }
            let bundle = dir.join(super::bundle::DIR);
            if !held.cache && bundle.exists() {
                return Err(CacheError::Refused {
                    path: bundle,
                    message: "the cache's scene bundle would be written into this folder, which is not a flip cache's; choose another output folder".into(),
                });
            }
            let collisions = held.collisions(scene);
            if !collisions.is_empty() {
                return Err(CacheError::Refused {
                    path: dir.into(),
                    message: format!(
                        "the bake would write over {} file(s) that are not this cache's own: {}; move them or choose another output folder",
                        collisions.len(),
                        name_some(&collisions)
                    ),
                });
            }
            // The scene bundle is not removed: its files are replaced in place
            // (a scene may name files inside it, see `bundle::write`).
            remove_owned(dir, &held.owned)?;
        }
        let points = dir.join("points");
        std::fs::create_dir_all(&points).map_err(|e| CacheError::io(&points, e))?;
        // Frames, bounds and the grid are grid-local; the world offset says
        // where that origin is (docs/cache-format.md).
        let local = scene.to_local();
        let mut extra = serde_json::Map::new();
        extra.insert(
            WORLD_OFFSET_KEY.into(),
            serde_json::to_value(local.world_offset)
                .map_err(|e| CacheError::format(dir, e.to_string()))?,
        );
        let manifest = Manifest {
            format: FORMAT.into(),
            version: VERSION,
            generator: Generator::default(),
            scene: serde_json::to_value(scene)
                .map_err(|e| CacheError::format(dir, e.to_string()))?,
            fps: scene.output.fps,
            frame_start: 1,
            frame_end: scene.output.frames,
            cell_size: scene.domain.cell_size,
            grid: scene.domain.grid(),
            particle_radius: scene.particle_radius(),
            domain: Bounds {
                min: local.domain.min,
                max: local.domain.max,
            },
            up_axis: "Z".into(),
            units: "m".into(),
            complete: false,
            frames: Vec::new(),
            extra,
        };
        let w = CacheWriter {
            dir: dir.to_owned(),
            manifest,
        };
        w.write_manifest()?;
        Ok(w)
    }

    /// Continues an existing cache (resume): keeps frames up to `keep_until`.
    pub fn reopen(
        dir: &Path,
        manifest: Manifest,
        keep_until: u32,
    ) -> Result<CacheWriter, CacheError> {
        let mut manifest = manifest;
        manifest.frames.retain(|f| f.frame <= keep_until);
        manifest.complete = false;
        let w = CacheWriter {
            dir: dir.to_owned(),
            manifest,
        };
        w.write_manifest()?;
        Ok(w)
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    pub fn manifest(&self) -> &Manifest {
        &self.manifest
    }

    pub fn write_manifest(&self) -> Result<(), CacheError> {
        self.manifest.write(&self.dir)
    }

    /// Writes the particle file of `entry.frame`, then lists it in the manifest.
    pub fn write_frame(
        &mut self,
        entry: FrameEntry,
        points: &PointFrame,
    ) -> Result<(), CacheError> {
        self.write_frame_with(entry, points, None)
    }

    /// [`write_frame`](Self::write_frame) with the particles' render
    /// attributes in the PLY.
    pub fn write_frame_with(
        &mut self,
        mut entry: FrameEntry,
        points: &PointFrame,
        attrs: Option<&crate::frame::PointAttributes>,
    ) -> Result<(), CacheError> {
        let rel = format!("points/{}", frame_file_name(entry.frame));
        let path = self.dir.join(&rel);
        let comment = format!("flip-cache frame {} time {}", entry.frame, entry.time);
        write_atomic_with(&path, |w| {
            ply::write_points_with(w, points, attrs, &comment)?;
            if crate::fault::armed("frame", entry.frame) {
                std::io::Write::flush(w)?;
                crate::fault::at("frame", entry.frame);
            }
            Ok(())
        })?;
        crate::fault::at("unlisted", entry.frame);
        entry.points = rel;
        self.manifest.frames.retain(|f| f.frame != entry.frame);
        self.manifest.frames.push(entry);
        self.manifest.frames.sort_by_key(|f| f.frame);
        self.manifest.complete = self.manifest.frames.len() as u32 >= self.manifest.frame_end;
        self.write_manifest()
    }

    /// Writes frame `frame`'s whitewater (`whitewater/frame_NNNNNN.ply`,
    /// atomically) and returns its path relative to the cache, for the
    /// frame's entry (listed by the `write_frame` that follows).
    pub fn write_whitewater(
        &self,
        frame: u32,
        time: f64,
        d: &crate::frame::DiffuseFrame,
    ) -> Result<String, CacheError> {
        let dir = self.dir.join("whitewater");
        std::fs::create_dir_all(&dir).map_err(|e| CacheError::io(&dir, e))?;
        let rel = format!("whitewater/{}", frame_file_name(frame));
        let comment = format!("flip-cache whitewater frame {frame} time {time}");
        write_atomic_with(&self.dir.join(&rel), |w| ply::write_diffuse(w, d, &comment))?;
        Ok(rel)
    }

    /// Records a field the format does not define (kept by every rewrite).
    pub fn set_extra(&mut self, key: &str, value: serde_json::Value) -> Result<(), CacheError> {
        self.manifest.extra.insert(key.to_owned(), value);
        self.write_manifest()
    }

    /// Records the reference system of the scene's terrain (a DEM's `.prj`
    /// or GeoTIFF EPSG code) under `crs`; written with the next manifest.
    pub fn set_crs(&mut self, crs: Option<&crate::collision::dem::Crs>) -> Result<(), CacheError> {
        match crs {
            Some(c) => {
                let v = serde_json::to_value(c)
                    .map_err(|e| CacheError::format(&self.dir, e.to_string()))?;
                self.manifest.extra.insert(CRS_KEY.into(), v);
            }
            None => {
                self.manifest.extra.remove(CRS_KEY);
            }
        }
        self.write_manifest()
    }

    /// Bundles the scene into the cache (`scene/`, see [`super::bundle`]) and
    /// points the manifest at it (from its next write, the first frame's), so
    /// the cache no longer needs the folder the scene's paths are relative to.
    pub fn bundle_scene(&mut self, scene: &Scene, scene_dir: &Path) -> Result<(), CacheError> {
        super::bundle::write(&self.dir, scene, scene_dir)?;
        let extra = &mut self.manifest.extra;
        extra.insert(
            super::manifest::SCENE_DIR_KEY.into(),
            super::bundle::DIR.into(),
        );
        extra.insert(
            super::manifest::SCENE_FILE_KEY.into(),
            super::bundle::SCENE_FILE.into(),
        );
        Ok(())
    }

    /// Attaches a mesh file that was written beside frame `frame`.
    pub fn set_mesh(&mut self, frame: u32, rel: String, triangles: u64) -> Result<(), CacheError> {
        if let Some(f) = self.manifest.frames.iter_mut().find(|f| f.frame == frame) {
            f.mesh = Some(rel);
            f.triangles = Some(triangles);
        }
        self.write_manifest()
    }
}
