//! The simulation grid: cells of `cell_size` over the domain, x fastest.
//! Shared by collision (CPU), the GPU passes and the cache readers; it
//! depends on nothing of ours (`collision::scene_grid` makes a scene's).

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    /// World position of the corner of cell (0, 0, 0) (the domain minimum).
    pub origin: [f64; 3],
    pub cell_size: f64,
    /// Cell counts along x, y, z.
    pub dims: [u32; 3],
}

impl Grid {
    pub fn cell_count(&self) -> usize {
        self.dims.iter().map(|&n| n as usize).product()
    }

    /// Linear index of cell (i, j, k), x fastest.
    pub fn index(&self, i: u32, j: u32, k: u32) -> usize {
        (i as usize) + self.dims[0] as usize * ((j as usize) + self.dims[1] as usize * (k as usize))
    }

    /// World position of the centre of cell (i, j, k).
    pub fn center(&self, i: u32, j: u32, k: u32) -> [f64; 3] {
        let h = self.cell_size;
        [
            self.origin[0] + (i as f64 + 0.5) * h,
            self.origin[1] + (j as f64 + 0.5) * h,
            self.origin[2] + (k as f64 + 0.5) * h,
        ]
    }

    /// Upper corner of the grid.
    pub fn max(&self) -> [f64; 3] {
        [0, 1, 2].map(|a| self.origin[a] + self.dims[a] as f64 * self.cell_size)
    }

    /// Cell containing world point `p`, clamped into the grid.
    pub fn cell_of(&self, p: [f64; 3]) -> [u32; 3] {
        [0, 1, 2].map(|a| {
            let c = ((p[a] - self.origin[a]) / self.cell_size).floor();
            c.clamp(0.0, (self.dims[a] - 1) as f64) as u32
        })
    }
}
