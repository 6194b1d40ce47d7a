//! Meshed liquid surface: a frame's particles to a closed triangle mesh
//! (docs/meshing.md). Density field on a fine lattice (`levelset`), clipped
//! by walls and obstacles, marching cubes (`marching_cubes`), Taubin
//! smoothing and normals (`smooth`), velocities for motion blur
//! (`velocity`). `output` puts meshes in a cache; `remesh` redoes them for a
//! finished cache.

pub mod levelset;
pub mod marching_cubes;
pub mod output;
pub mod remesh;
pub mod smooth;
pub mod velocity;

/// The scene's `mesh` section, re-exported where the mesher is.
pub use crate::scene::MeshSettings;
pub use output::{mesh_into_cache, write_mesh_file};
pub use remesh::{remesh_cache, FrameRange, RemeshReport};

use crate::cache::{MeshFrame, PointFrame};
use crate::collision::SolidField;
use crate::grid::Grid;
use levelset::{Clip, Kernel, Lattice, Sources};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// What the mesher needs to know about the simulation besides the particles.
#[derive(Debug, Clone, Copy)]
pub struct MeshContext<'a> {
    /// The simulation grid; its box is the domain the mesh is capped by.
    pub grid: Grid,
    /// Obstacles, to cut the surface where it would show inside them.
    pub solid: Option<&'a SolidField>,
    /// Half the initial particle spacing (the cache's `particle_radius`).
    pub particle_radius: f64,
}

/// Counts and timings of one meshing, for reports and benchmarks.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MeshStats {
    pub particles: usize,
    /// Mirror images added near the domain walls.
    pub mirrored: usize,
    /// Lattice blocks that held any particle.
    pub blocks: usize,
    pub lattice: [u32; 3],
    /// Wall time of the block pass (density field and marching cubes).
    pub field_s: f64,
    /// Thread time of that pass spent on the field, and on marching cubes.
    pub field_thread_s: f64,
    pub march_thread_s: f64,
    /// Wall time merging the blocks' vertices.
    pub merge_s: f64,
    pub smooth_s: f64,
    pub velocity_s: f64,
    /// Zero-area triangles dropped (none are expected).
    pub dropped: usize,
}

/// Meshes one frame. Settings are expected to be checked
/// ([`MeshSettings::check`]); values out of range are clamped into it.
pub fn mesh_points(points: &PointFrame, settings: &MeshSettings, ctx: &MeshContext) -> MeshFrame {
    mesh_points_with_stats(points, settings, ctx).0
}

pub fn mesh_points_with_stats(
    points: &PointFrame,
    settings: &MeshSettings,
    ctx: &MeshContext,
) -> (MeshFrame, MeshStats) {
    let s = sanitized(settings);
    let grid = ctx.grid;
    let mut stats = MeshStats {
        particles: points.len(),
        ..MeshStats::default()
    };
    if points.is_empty()
        || grid.cell_count() == 0
        || grid.cell_size.is_nan()
        || grid.cell_size <= 0.0
    {
        return (MeshFrame::default(), stats);
    }
    let r = if ctx.particle_radius.is_finite() && ctx.particle_radius > 0.0 {
        ctx.particle_radius
    } else {
        0.25 * grid.cell_size
    };
    let support = s.radius * r;
    let lat = Lattice::over(&grid, s.resolution);
    stats.lattice = lat.count;

    let t = Instant::now();
    let src = Sources::with_mirrors(points, &grid, support);
    stats.mirrored = src.pos.len().saturating_sub(points.len());
    let kernel = Kernel::new(support, r);
    let clip = Clip {
        domain_min: grid.origin,
        domain_max: grid.max(),
        solid: ctx
            .solid
            .filter(|f| f.solid_count() > 0 || f.sdf.iter().any(|&d| d < 0.0)),
    };
    let groups = levelset::bin_into_blocks(&lat, &src, support);
    stats.blocks = groups.len();
    let (field_ns, march_ns) = (AtomicU64::new(0), AtomicU64::new(0));
    let parts: Vec<marching_cubes::BlockMesh> = groups
        .par_iter()
        .map(|(b, list)| {
            let t = Instant::now();
            let f = levelset::block_field(&lat, *b, list, &src, &kernel, s.iso, &clip);
            let t2 = Instant::now();
            let m = marching_cubes::march_block(&lat, &f, &clip);
            field_ns.fetch_add((t2 - t).as_nanos() as u64, Ordering::Relaxed);
            march_ns.fetch_add(t2.elapsed().as_nanos() as u64, Ordering::Relaxed);
            m
        })
        .collect();
    stats.field_s = t.elapsed().as_secs_f64();
    stats.field_thread_s = field_ns.into_inner() as f64 * 1e-9;
    stats.march_thread_s = march_ns.into_inner() as f64 * 1e-9;

    let t = Instant::now();
    let (mut positions, triangles) = assemble(parts);
    stats.merge_s = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let lock = locks(&positions, &clip, lat.min_spacing());
    smooth::taubin(&mut positions, &triangles, &lock, s.smoothing);
    let before = triangles.len();
    let triangles: Vec<[u32; 3]> = triangles
        .into_iter()
        .filter(|t| {
            let n = smooth::face_normal(&positions, t);
            let a2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
            a2 > 0.0 && a2.is_finite()
        })
        .collect();
    stats.dropped = before - triangles.len();
    let normals = smooth::vertex_normals(&positions, &triangles);
    stats.smooth_s = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let velocities = velocity::interpolate(&src, &positions, support);
    stats.velocity_s = t.elapsed().as_secs_f64();
    (
        MeshFrame {
            positions,
            normals,
            velocities,
            triangles,
        },
        stats,
    )
}

fn sanitized(s: &MeshSettings) -> MeshSettings {
    let d = MeshSettings::default();
    let pick =
        |v: f64, lo: f64, hi: f64, def: f64| if v.is_finite() { v.clamp(lo, hi) } else { def };
    MeshSettings {
        resolution: pick(s.resolution, 0.25, 16.0, d.resolution),
        smoothing: s.smoothing.min(100),
        radius: pick(s.radius, 1.0, 16.0, d.radius),
        iso: pick(s.iso, 0.01, 0.99, d.iso),
    }
}

/// Merges the blocks' vertices by lattice-edge name and renumbers triangles.
fn assemble(parts: Vec<marching_cubes::BlockMesh>) -> (Vec<[f32; 3]>, Vec<[u32; 3]>) {
    let mut verts: Vec<(u64, [f32; 3])> =
        Vec::with_capacity(parts.iter().map(|p| p.verts.len()).sum());
    let mut tris: Vec<[u64; 3]> = Vec::with_capacity(parts.iter().map(|p| p.tris.len()).sum());
    for mut p in parts {
        verts.append(&mut p.verts);
        tris.append(&mut p.tris);
    }
    verts.par_sort_unstable_by_key(|v| v.0);
    verts.dedup_by_key(|v| v.0);
    let keys: Vec<u64> = verts.iter().map(|v| v.0).collect();
    let triangles = tris
        .par_iter()
        .map(|t| t.map(|k| keys.binary_search(&k).map(|i| i as u32).unwrap_or(0)))
        .collect();
    (verts.into_iter().map(|v| v.1).collect(), triangles)
}

/// Vertices on a wall keep their coordinate across it; vertices on an
/// obstacle's surface keep all three.
fn locks(pos: &[[f32; 3]], clip: &Clip, spacing: f64) -> Vec<smooth::Lock> {
    let tol = 1e-3 * spacing;
    pos.par_iter()
        .map(|p| {
            let p = p.map(f64::from);
            let mut l = 0u8;
            for (a, &x) in p.iter().enumerate() {
                if (x - clip.domain_min[a]).abs() < tol || (x - clip.domain_max[a]).abs() < tol {
                    l |= 1 << a;
                }
            }
            if let Some(s) = clip.solid {
                if s.sdf_at(p) < 0.5 * spacing {
                    l = 0b111;
                }
            }
            l
        })
        .collect()
}
