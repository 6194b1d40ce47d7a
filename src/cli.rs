//! The `flip` command line: raw arguments to checked settings, then the
//! library. Each subcommand's arguments live beside the code they drive.

use clap::{Parser, Subcommand};

#[derive(Parser, Debug)]
#[command(name = "flip", version, about = "GPU FLIP fluid engine: bake JSON scenes into a Blender-ready cache")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Voxelise a scene's obstacles and write the solid cells as a PLY point cloud.
    Voxelize(crate::collision::cli::VoxelizeArgs),
}

pub fn run() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Voxelize(a) => crate::collision::cli::run(a),
    }
}
