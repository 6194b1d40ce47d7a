//! `flip voxelize`: shows what the simulator will treat as solid, as a point
//! cloud of solid cell centres that Blender imports next to the source STL.

use super::SolidField;
use anyhow::Context;
use std::io::Write;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct VoxelizeArgs {
    /// Scene file (JSON); STL paths in it are relative to its folder.
    pub scene: PathBuf,
    /// Output PLY (binary point cloud of solid cell centres, Z-up metres).
    #[arg(short, long, default_value = "walls.ply")]
    pub output: PathBuf,
}

pub fn run(args: VoxelizeArgs) -> anyhow::Result<()> {
    let scene = crate::scene::Scene::load(&args.scene)?;
    let dir = args.scene.parent().map(PathBuf::from).unwrap_or_default();
    let start = std::time::Instant::now();
    let field = super::build(&scene, &dir)
        .with_context(|| format!("voxelising the obstacles of {}", args.scene.display()))?;
    let seconds = start.elapsed().as_secs_f64();
    for w in &field.warnings {
        eprintln!("warning: {w}");
    }
    let bytes = walls_ply(&field);
    crate::cache::atomic::write_atomic(&args.output, &bytes)?;
    let g = field.grid;
    println!(
        "grid {} x {} x {} ({} cells of {} m), {} obstacles: {} solid cells, voxelised in {:.2} s",
        g.dims[0],
        g.dims[1],
        g.dims[2],
        g.cell_count(),
        g.cell_size,
        scene.obstacles.len(),
        field.solid_count(),
        seconds
    );
    println!(
        "wrote {} points to {}",
        field.solid_count(),
        args.output.display()
    );
    Ok(())
}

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
