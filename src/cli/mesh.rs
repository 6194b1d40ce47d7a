//! `flip mesh CACHE_DIR`: re-mesh a finished cache. Settings start from the
//! cache's own scene (`mesh` section) and the flags override them.

use anyhow::Context;
use flip::cache::Cache;
use flip::mesh::remesh::{remesh_cache_with, FrameRange};
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args, Debug)]
pub struct MeshArgs {
    /// Cache folder (holds cache.json).
    pub cache_dir: PathBuf,
    /// Level-set samples per simulation cell (default: the cache's scene, else 2).
    #[arg(long)]
    pub resolution: Option<f64>,
    /// Taubin smoothing passes (default: the cache's scene, else 2).
    #[arg(long)]
    pub smoothing: Option<u32>,
    /// Kernel radius in particle radii (default: the cache's scene, else 4).
    #[arg(long)]
    pub radius: Option<f64>,
    /// Frames to mesh, `A-B` or `A` (default: every frame of the cache).
    #[arg(long)]
    pub frames: Option<FrameRange>,
    /// Folder the scene's relative STL paths are resolved against (default:
    /// the copies bundled in the cache, see docs/cache-format.md).
    #[arg(long, value_name = "DIR")]
    pub scene_dir: Option<PathBuf>,
}

pub fn run(args: MeshArgs) -> anyhow::Result<()> {
    let dir = &args.cache_dir;
    let mut s = Cache::open(dir)
        .with_context(|| format!("cannot open cache {}", dir.display()))?
        .mesh_settings();
    if let Some(r) = args.resolution {
        s.resolution = r;
    }
    if let Some(n) = args.smoothing {
        s.smoothing = n;
    }
    if let Some(r) = args.radius {
        s.radius = r;
    }
    let t = Instant::now();
    let report = remesh_cache_with(
        dir,
        &s,
        args.frames.unwrap_or(FrameRange::ALL),
        args.scene_dir.as_deref(),
        |frame, tris| {
            println!("frame {frame}: {tris} triangles");
        },
    )
    .with_context(|| format!("cannot re-mesh {}", dir.display()))?;
    if let Some(w) = &report.obstacle_warning {
        eprintln!("warning: {w}");
    }
    println!(
        "meshed {} frames in {:.2} s (resolution {}, smoothing {}, radius {})",
        report.frames.len(),
        t.elapsed().as_secs_f64(),
        s.resolution,
        s.smoothing,
        s.radius
    );
    Ok(())
}
