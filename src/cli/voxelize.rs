//! `flip voxelize`: shows what the simulator will treat as solid, as a point
//! cloud of solid cell centres that Blender imports next to the source STL.

use anyhow::Context;
use flip::collision::walls_ply;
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
    let scene = flip::scene::Scene::load(&args.scene)?;
    let dir = args.scene.parent().map(PathBuf::from).unwrap_or_default();
    let start = std::time::Instant::now();
    let field = flip::collision::build(&scene, &dir)
        .with_context(|| format!("voxelising the obstacles of {}", args.scene.display()))?;
    let seconds = start.elapsed().as_secs_f64();
    for w in &field.warnings {
        eprintln!("warning: {w}");
    }
    let bytes = walls_ply(&field);
    flip::cache::atomic::write_atomic(&args.output, &bytes)?;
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
