//! Opens a cache folder for the tools that read it (inspect, mesh, flood).

use super::manifest::{Manifest, FORMAT, VERSION};
use super::{ply, MeshFrame, PointFrame};
use crate::error::CacheError;
use std::path::{Path, PathBuf};

pub struct Cache {
    pub dir: PathBuf,
    pub manifest: Manifest,
}

impl Cache {
    pub fn open(dir: &Path) -> Result<Cache, CacheError> {
        let path = dir.join("cache.json");
        let bytes = std::fs::read(&path).map_err(|e| CacheError::io(&path, e))?;
        let manifest: Manifest = serde_json::from_slice(&bytes)
            .map_err(|e| CacheError::format(&path, format!("not a valid manifest: {e}")))?;
        if manifest.format != FORMAT || manifest.version != VERSION {
            return Err(CacheError::format(
                &path,
                format!(
                    "format '{}' version {} is not {FORMAT} {VERSION}",
                    manifest.format, manifest.version
                ),
            ));
        }
        Ok(Cache {
            dir: dir.to_owned(),
            manifest,
        })
    }

    /// Particles of a listed frame.
    pub fn points(&self, frame: u32) -> Result<PointFrame, CacheError> {
        let e = self.manifest.frame(frame).ok_or_else(|| {
            CacheError::format(
                self.dir.join("cache.json"),
                format!("frame {frame} is not in the cache"),
            )
        })?;
        let path = self.dir.join(&e.points);
        let f = ply::read_points(&path)?;
        if f.len() as u64 != e.count {
            return Err(CacheError::format(
                &path,
                format!("holds {} points but the manifest says {}", f.len(), e.count),
            ));
        }
        Ok(f)
    }

    /// Surface mesh of a listed frame, if it has one.
    pub fn mesh(&self, frame: u32) -> Result<Option<MeshFrame>, CacheError> {
        match self.manifest.frame(frame).and_then(|e| e.mesh.as_ref()) {
            Some(rel) => ply::read_mesh(&self.dir.join(rel)).map(Some),
            None => Ok(None),
        }
    }
}
