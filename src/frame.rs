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
