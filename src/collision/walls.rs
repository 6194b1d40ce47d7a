//! The solid cells as a point cloud (`flip voxelize`), so what the
//! simulator treats as solid can be seen in Blender next to the source STL.

use super::SolidField;
use std::io::Write;

/// Binary little-endian PLY of the solid cells' centres (x y z floats).
pub fn walls_ply(field: &SolidField) -> Vec<u8> {
    let g = &field.grid;
    let n = field.solid_count();
    let mut out = Vec::with_capacity(200 + 12 * n);
    // Writing to a Vec cannot fail.
    let _ = write!(
        out,
        "ply\nformat binary_little_endian 1.0\ncomment flip voxelize: solid cell centres, cell size {}\nelement vertex {n}\nproperty float x\nproperty float y\nproperty float z\nend_header\n",
        g.cell_size
    );
    for k in 0..g.dims[2] {
        for j in 0..g.dims[1] {
            for i in 0..g.dims[0] {
                if field.solid[g.index(i, j, k)] != 0 {
                    for c in g.center(i, j, k) {
                        out.extend_from_slice(&(c as f32).to_le_bytes());
                    }
                }
            }
        }
    }
    out
}
