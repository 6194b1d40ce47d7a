//! Obstacles as the grid sees them: a solid flag per cell and a signed
//! distance field (at cell centres) that particles are pushed out along.
//! Domain walls are not part of it: the GPU passes treat the outside of the
//! grid as solid.

pub mod boxes;

use crate::error::Result;
use crate::grid::Grid;
use crate::scene::Scene;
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
}

impl SolidField {
    pub fn empty(grid: Grid) -> SolidField {
        let n = grid.cell_count();
        SolidField { grid, solid: vec![0; n], sdf: vec![FAR; n] }
    }

    pub fn solid_count(&self) -> usize {
        self.solid.iter().filter(|&&s| s != 0).count()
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

/// Builds the solid field of every obstacle of the scene. `scene_dir` is the
/// folder STL paths are relative to.
pub fn build(scene: &Scene, _scene_dir: &Path) -> Result<SolidField> {
    let grid = Grid::of_scene(scene);
    let mut field = SolidField::empty(grid);
    for o in &scene.obstacles {
        if let Some(b) = &o.aabb {
            let (solid, sdf) = boxes::voxelize_box(&grid, b);
            field.union(&solid, &sdf);
        }
    }
    Ok(field)
}
