//! Obstacles as the grid sees them: a solid flag per cell and a signed
//! distance field (at cell centres) that particles are pushed out along.
//! Domain walls are not part of it: the GPU passes treat the outside of the
//! grid as solid.

pub mod bins;
pub mod boxes;
pub mod bvh;
pub mod cut;
pub mod sdf;
pub mod stl;
pub mod voxelize;
pub mod walls;

pub use walls::walls_ply;

use crate::error::Result;
use crate::grid::Grid;
use crate::scene::{Fill, Obstacle, Scene};
use std::path::Path;

/// Distance reported far from every obstacle (metres); large but finite so
/// that interpolation on the GPU stays well-behaved.
pub const FAR: f32 = 1.0e3;

#[derive(Debug, Clone, PartialEq)]
pub struct SolidField {
    pub grid: Grid,
    /// 1 where the cell is solid, per cell, x fastest.
    pub solid: Vec<u8>,
    /// Signed distance to the nearest obstacle surface at each cell centre,
    /// metres, negative inside.
    pub sdf: Vec<f32>,
    /// Which sub-samples of each MAC face the obstacles and the domain
    /// walls block: the open face shares of the cut-cell pressure stencil.
    pub faces: cut::FaceSamples,
    /// Per cell, what the density splat is multiplied by so that a cut cell
    /// full of liquid reads rest density (`cut::density_scale`); 1 elsewhere.
    pub density_scale: Vec<f32>,
    /// Things the user should hear about that did not stop the build
    /// (skipped degenerate triangles, an obstacle outside the domain); the
    /// CLI prints them.
    pub warnings: Vec<String>,
}

impl SolidField {
    pub fn empty(grid: Grid) -> SolidField {
        let n = grid.cell_count();
        SolidField {
            grid,
            solid: vec![0; n],
            sdf: vec![FAR; n],
            faces: cut::FaceSamples::walls(&grid),
            density_scale: vec![1.0; n],
            warnings: Vec::new(),
        }
    }

    pub fn solid_count(&self) -> usize {
        self.solid.iter().filter(|&&s| s != 0).count()
    }

    /// Open share of every MAC face (cut cells, `cut.rs`).
    pub fn face_open(&self) -> Vec<f32> {
        self.faces.open()
    }

    /// Cells with no open face: solid for the GPU passes. Equal to `solid`
    /// where obstacles are boxes or shells; a slope's cut cells are not.
    pub fn closed(&self) -> Vec<u8> {
        self.faces.closed_cells(&self.grid)
    }

    /// Adds another obstacle: union of solids, minimum of distances.
    pub fn union(&mut self, solid: &[u8], sdf: &[f32]) {
        for (a, &b) in self.solid.iter_mut().zip(solid) {
            *a |= b;
        }
        for (a, &b) in self.sdf.iter_mut().zip(sdf) {
            *a = a.min(b);
        }
    }
}

/// The grid a scene is simulated on: its domain in whole cells.
pub fn scene_grid(scene: &Scene) -> Grid {
    Grid {
        origin: scene.domain.min,
        cell_size: scene.domain.cell_size,
        dims: scene.domain.grid(),
    }
}

/// Builds the solid field of every obstacle of the scene at t = 0.
/// `scene_dir` is the folder STL paths are relative to.
pub fn build(scene: &Scene, scene_dir: &Path) -> Result<SolidField> {
    build_at(scene, scene_dir, 0.0)
}

/// The times at which obstacles are removed (`remove_at` > 0), increasing,
/// each once.
pub fn removal_times(scene: &Scene) -> Vec<f64> {
    let mut t: Vec<f64> = scene
        .obstacles
        .iter()
        .filter_map(|o| o.remove_at)
        .filter(|&t| t > 0.0)
        .collect();
    t.sort_by(f64::total_cmp);
    t.dedup();
    t
}

/// The solid field of the obstacles that stand at time `t` (those with a
/// `remove_at` at or before `t` are gone).
pub fn build_at(scene: &Scene, scene_dir: &Path, t: f64) -> Result<SolidField> {
    let grid = scene_grid(scene);
    let mut field = SolidField::empty(grid);
    for k in 0..6 {
        if scene.boundaries.is_open(k / 2, k % 2) {
            field.faces.open_boundary(&grid, k / 2, k % 2);
        }
    }
    for (i, o) in scene.obstacles.iter().enumerate() {
        if !o.present_at(t) {
            continue;
        }
        if let Some(b) = &o.aabb {
            let (solid, sdf) = boxes::voxelize_box(&grid, b);
            field.faces.block_cells(&grid, &solid);
            field.union(&solid, &sdf);
        }
        if let Some(rel) = &o.stl {
            let path = scene_dir.join(rel);
            let mesh = load_obstacle(o, &path)?;
            let name = format!("obstacles[{i}] ({})", path.display());
            if mesh.degenerate > 0 {
                field.warnings.push(format!(
                    "{name}: skipped {} degenerate (zero-area) triangles",
                    mesh.degenerate
                ));
            }
            let (lo, hi) = mesh.bounds();
            let (dlo, dhi) = (grid.origin, grid.max());
            if (0..3).any(|a| hi[a] < dlo[a] || lo[a] > dhi[a]) {
                field.warnings.push(format!(
                    "{name}: lies entirely outside the domain (mesh bounds {lo:?}..{hi:?} after scale/rotate/translate, domain {dlo:?}..{dhi:?}); it has no effect"
                ));
                continue;
            }
            let v = voxelize::voxelize(&grid, &mesh.triangles, o.fill);
            if !v.solid.contains(&1) {
                field.warnings.push(format!("{name}: makes no cell solid (thinner than a cell, or fill mode {:?} finds no inside)", o.fill));
            }
            match voxelize::fine_solid(&grid, &mesh.triangles, o.fill) {
                Some(fine) => field.faces.block_fine(&grid, &fine),
                None => {
                    if o.fill != Fill::Shell {
                        field.warnings.push(format!("{name}: grid too large for cut cells ({} cells): its faces are closed whole, a staircase", grid.cell_count()));
                    }
                    field.faces.block_cells(&grid, &v.solid);
                }
            }
            field.union(&v.solid, &v.sdf);
        }
    }
    let closed = field.closed();
    field.density_scale =
        cut::density_scale(&grid, &field.sdf, &closed, scene.physics.particles_per_cell);
    Ok(field)
}

/// Loads an obstacle's STL and places it as the scene says.
pub fn load_obstacle(o: &Obstacle, path: &Path) -> Result<stl::Mesh> {
    let mut mesh = stl::Mesh::load(path)?;
    mesh.transform(o.scale, o.rotate_deg, o.translate);
    if mesh
        .triangles
        .iter()
        .flatten()
        .flatten()
        .any(|c| !c.is_finite())
    {
        return Err(crate::error::StlError::Invalid {
            path: path.to_owned(),
            message: format!(
                "coordinates overflow after scale {} / rotate / translate",
                o.scale
            ),
        }
        .into());
    }
    Ok(mesh)
}
