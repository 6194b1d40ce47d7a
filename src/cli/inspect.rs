//! `flip inspect CACHE_DIR [--frame N] [--json] [--plot out.png]`.

use anyhow::{bail, Context};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct InspectArgs {
    /// Cache folder (holds cache.json).
    pub cache_dir: PathBuf,
    /// Only this frame (1-based); the manifest's own checks still run.
    #[arg(long, value_name = "N")]
    pub frame: Option<u32>,
    /// Print the report as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Also draw volume, kinetic energy and front position over time as a PNG.
    #[arg(long, value_name = "OUT.png")]
    pub plot: Option<PathBuf>,
}

/// Prints the report; any problem makes the command fail (exit code 1) with
/// the first problem in the error, every problem in the report.
pub fn run(a: InspectArgs) -> anyhow::Result<()> {
    let r = flip::inspect::inspect(&a.cache_dir, a.frame)
        .with_context(|| format!("inspecting {}", a.cache_dir.display()))?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        print!("{}", flip::inspect::table(&r));
    }
    if let Some(out) = &a.plot {
        flip::inspect::plot::render(&r)
            .save_png(out)
            .with_context(|| format!("writing the plot {}", out.display()))?;
        eprintln!("plot written to {}", out.display());
    }
    if let Some(first) = r.problems.first() {
        for p in &r.problems {
            eprintln!("problem: {p}");
        }
        bail!(
            "{} problem(s) in {}; first: {first}",
            r.problems.len(),
            a.cache_dir.display()
        );
    }
    Ok(())
}
