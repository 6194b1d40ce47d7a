//! The `flip` command line: raw arguments to checked settings, then the
//! library. Each subcommand's arguments live beside the code they drive.

mod bake;
mod gpu;

use clap::{Parser, Subcommand};

#[derive(Parser, Debug)]
#[command(
    name = "flip",
    version,
    about = "GPU FLIP fluid engine: bake JSON scenes into a Blender-ready cache"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Simulate a scene and write its cache (cache.json + points/frame_NNNNNN.ply).
    Bake(bake::BakeArgs),
    /// Print the GPU adapter the engine would use, and its limits.
    Gpu,
    /// Voxelise a scene's obstacles and write the solid cells as a PLY point cloud.
    Voxelize(crate::collision::cli::VoxelizeArgs),
    /// Re-mesh the liquid surface of an existing cache, without re-simulating.
    Mesh(crate::mesh::cli::MeshArgs),
    /// Maps of where the water went, how deep, how fast and when.
    Floodmap(crate::flood::cli::FloodmapArgs),
    /// Per-frame table of a cache; checks every file against the manifest.
    Inspect(crate::inspect::cli::InspectArgs),
}

pub fn run() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Bake(a) => bake::run_bake(a),
        Command::Gpu => gpu::run_gpu(),
        Command::Voxelize(a) => crate::collision::cli::run(a),
        Command::Mesh(a) => crate::mesh::cli::run(a),
        Command::Floodmap(a) => crate::flood::cli::run(a),
        Command::Inspect(a) => crate::inspect::cli::run(a),
    }
}
