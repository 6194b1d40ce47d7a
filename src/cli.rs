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
    /// Re-mesh the liquid surface of an existing cache, without re-simulating.
    Mesh(crate::mesh::cli::MeshArgs),
}

pub fn run() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Mesh(a) => crate::mesh::cli::run(a),
    }
}
