//! The `flip` command line, part of the binary only: raw arguments (clap) to
//! checked settings, then the library's typed stages; errors gain context
//! with `anyhow` here and nowhere in the library. One file per subcommand.

mod bake;
mod ensemble;
mod farm;
mod floodmap;
mod free;
mod gpu;
mod inspect;
mod mesh;
mod scheduler;
mod voxelize;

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
    Voxelize(voxelize::VoxelizeArgs),
    /// Re-mesh the liquid surface of an existing cache, without re-simulating.
    Mesh(mesh::MeshArgs),
    /// Maps of where the water went, how deep, how fast and when.
    Floodmap(floodmap::FloodmapArgs),
    /// Per-frame table of a cache; checks every file against the manifest.
    Inspect(inspect::InspectArgs),
    /// Delete a cache's own files (frames, meshes, products, checkpoints,
    /// bundle, manifest); any other file in the folder is kept.
    Free(free::FreeArgs),
    /// Bake a scene over drawn parameters (Ray or a local pool) and map the
    /// probability of flooding (docs/ensembles.md).
    Ensemble(ensemble::EnsembleArgs),
    /// Render a cache's frames with Blender on a Ray cluster (or a local
    /// pool), a chunk per task, a lost chunk retried (docs/ensembles.md).
    RenderFarm(farm::FarmArgs),
}

pub fn run() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Bake(a) => bake::run_bake(a),
        Command::Gpu => gpu::run_gpu(),
        Command::Voxelize(a) => voxelize::run(a),
        Command::Mesh(a) => mesh::run(a),
        Command::Floodmap(a) => floodmap::run(a),
        Command::Inspect(a) => inspect::run(a),
        Command::Free(a) => free::run(a),
        Command::Ensemble(a) => ensemble::run(a),
        Command::RenderFarm(a) => farm::run(a),
    }
}

/// The error and its causes on one line, `context: error: cause`. A cause
/// that an error's own message already shows (the library's errors name their
/// cause and also return it as `source`) is not repeated.
pub fn message(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if out.contains(&text) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&text);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    fn parse(args: &[&str]) -> Result<Cli, clap::Error> {
        Cli::try_parse_from(std::iter::once("flip").chain(args.iter().copied()))
    }

    #[test]
    fn error_messages_name_each_cause_once() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
        let e = anyhow::Error::from(flip::Error::from(flip::error::StlError::Read {
            path: "a.stl".into(),
            source: io,
        }))
        .context("baking s.json");
        assert_eq!(
            message(&e),
            "baking s.json: cannot read STL file a.stl: no such file"
        );
    }

    #[test]
    fn the_command_line_is_well_formed() {
        Cli::command().debug_assert();
    }

    #[test]
    fn subcommands_parse_their_arguments() {
        match parse(&["bake", "s.json", "-o", "out", "--frames", "3", "--resume"])
            .unwrap()
            .command
        {
            Command::Bake(a) => {
                assert_eq!(a.scene, std::path::Path::new("s.json"));
                assert_eq!(a.out, std::path::Path::new("out"));
                assert_eq!(a.frames, Some(3));
                assert!(a.resume && !a.force && !a.quiet && !a.stats);
            }
            c => panic!("{c:?}"),
        }
        match parse(&[
            "mesh",
            "c",
            "--frames",
            "2-5",
            "--smoothing",
            "0",
            "--scene-dir",
            "d",
        ])
        .unwrap()
        .command
        {
            Command::Mesh(a) => {
                let r = a.frames.unwrap();
                assert_eq!((r.first, r.last), (2, 5));
                assert_eq!(a.smoothing, Some(0));
                assert_eq!(a.scene_dir.as_deref(), Some(std::path::Path::new("d")));
            }
            c => panic!("{c:?}"),
        }
        match parse(&["floodmap", "c", "--threshold", "0.05"])
            .unwrap()
            .command
        {
            Command::Floodmap(a) => assert_eq!(a.threshold, Some(0.05)),
            c => panic!("{c:?}"),
        }
        match parse(&["inspect", "c", "--frame", "4", "--json"])
            .unwrap()
            .command
        {
            Command::Inspect(a) => assert!(a.frame == Some(4) && a.json && a.plot.is_none()),
            c => panic!("{c:?}"),
        }
        match parse(&["voxelize", "s.json"]).unwrap().command {
            Command::Voxelize(a) => assert_eq!(a.output, std::path::Path::new("walls.ply")),
            c => panic!("{c:?}"),
        }
        assert!(matches!(parse(&["gpu"]).unwrap().command, Command::Gpu));
        match parse(&["free", "c"]).unwrap().command {
            Command::Free(a) => assert_eq!(a.cache_dir, std::path::Path::new("c")),
            c => panic!("{c:?}"),
        }
    }

    #[test]
    fn bad_arguments_are_refused_by_the_parser() {
        use clap::error::ErrorKind;
        let kind = |args: &[&str]| parse(args).unwrap_err().kind();
        assert_eq!(
            kind(&["bake", "s.json"]),
            ErrorKind::MissingRequiredArgument
        );
        assert_eq!(
            kind(&["bake", "s.json", "-o", "o", "--frames", "x"]),
            ErrorKind::ValueValidation
        );
        assert_eq!(
            kind(&["mesh", "c", "--frames", "7-3"]),
            ErrorKind::ValueValidation
        );
        assert_eq!(
            kind(&["inspect", "c", "--frame", "-1"]),
            ErrorKind::UnknownArgument
        );
        assert_eq!(kind(&["fly"]), ErrorKind::InvalidSubcommand);
        assert_eq!(
            kind(&[]),
            ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
        );
    }
}
