//! Where meshes go in a cache: `mesh/frame_NNNNNN.ply`, written atomically and
//! then listed in the manifest. The bake and `flip mesh` both write through
//! here, so their files are named and laid out alike.

use super::{mesh_points, MeshContext, MeshSettings};
use crate::cache::atomic::write_atomic_with;
use crate::cache::{frame_file_name, ply, CacheWriter, MeshFrame, PointFrame};
use crate::error::CacheError;
use std::path::Path;

/// Writes `mesh` as frame `frame`'s mesh file in the cache folder `dir`
/// (creating `mesh/`); returns the path to list in the manifest and the
/// triangle count.
pub fn write_mesh_file(
    dir: &Path,
    frame: u32,
    mesh: &MeshFrame,
) -> Result<(String, u64), CacheError> {
    let mesh_dir = dir.join("mesh");
    std::fs::create_dir_all(&mesh_dir).map_err(|e| CacheError::io(&mesh_dir, e))?;
    let rel = format!("mesh/{}", frame_file_name(frame));
    write_atomic_with(&dir.join(&rel), |w| ply::write_mesh(w, mesh))?;
    Ok((rel, mesh.triangles.len() as u64))
}

/// For the bake: meshes a frame that `writer` has just written and lists the
/// mesh in its manifest. Returns the triangle count.
pub fn mesh_into_cache(
    writer: &mut CacheWriter,
    frame: u32,
    points: &PointFrame,
    settings: &MeshSettings,
    ctx: &MeshContext,
) -> Result<u64, CacheError> {
    let mesh = mesh_points(points, settings, ctx);
    let (rel, triangles) = write_mesh_file(writer.dir(), frame, &mesh)?;
    writer.set_mesh(frame, rel, triangles)?;
    Ok(triangles)
}
