//! What one frame is, in memory: the particles the simulation hands over and
//! the surface the mesher builds. Plain data, shared by `sim`, `cache`,
//! `mesh`, `flood` and `inspect`; it depends on nothing of ours.

/// Particles of one frame, in id order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PointFrame {
    pub positions: Vec<[f32; 3]>,
    pub velocities: Vec<[f32; 3]>,
    pub ids: Vec<u32>,
}

impl PointFrame {
    pub fn len(&self) -> usize {
        self.positions.len()
    }
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }
}

/// The render attributes of a frame's liquid particles, one value per
/// point of its `PointFrame`, in the same order (docs/cache-format.md).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PointAttributes {
    /// |velocity|, m/s.
    pub speed: Vec<f32>,
    /// |curl u| of the grid's velocity at the particle, 1/s.
    pub vorticity: Vec<f32>,
    /// Seconds since the particle was seeded or emitted.
    pub age: Vec<f32>,
    /// Where it came from: its index in the manifest's `point_sources`
    /// (the fluid blocks, then the sources).
    pub source: Vec<u16>,
}

/// The whitewater's diffuse particles of one frame, in id order
/// (`whitewater/frame_NNNNNN.ply`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DiffuseFrame {
    pub positions: Vec<[f32; 3]>,
    pub velocities: Vec<[f32; 3]>,
    pub ids: Vec<u32>,
    /// 0 spray, 1 foam, 2 bubble (`sim::contract::diffuse`).
    pub kinds: Vec<u8>,
    /// Lifetime left, seconds.
    pub life: Vec<f32>,
}

impl DiffuseFrame {
    pub fn len(&self) -> usize {
        self.positions.len()
    }
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }
    /// Particles of each kind: [spray, foam, bubble].
    pub fn counts(&self) -> [u64; 3] {
        let mut n = [0u64; 3];
        for &k in &self.kinds {
            if let Some(c) = n.get_mut(k as usize) {
                *c += 1;
            }
        }
        n
    }
}

/// A triangle mesh with per-vertex normals and velocities.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MeshFrame {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub velocities: Vec<[f32; 3]>,
    pub triangles: Vec<[u32; 3]>,
}

/// Per (x, y) column of a grid, x fastest: the water depth (m) and the
/// depth-averaged velocity, as the magnitude of the column's mean velocity
/// and its x and y components (m/s). What the flood products and gauges
/// sample, from either engine.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Columns {
    pub depth: Vec<f32>,
    pub speed: Vec<f32>,
    pub u: Vec<f32>,
    pub v: Vec<f32>,
}
