//! `flip render-farm CACHE -o OUT [--frames A-B]`: renders a cache's frames
//! with Blender as Ray tasks (or in a local pool), chunk by chunk, through
//! the `flip_ensemble` scheduler (docs/ensembles.md, "Farm renders").

use super::scheduler::{check_python, python_command, SchedulerArgs};
use anyhow::{bail, Context};
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct FarmArgs {
    /// The cache to render (a folder every node sees at the same path).
    pub cache: PathBuf,
    /// Folder of the rendered frames (frame_NNNN.png) and farm.json.
    #[arg(short, long)]
    pub out: PathBuf,
    /// Frames to render, A-B (inclusive); default: the cache's range.
    #[arg(long)]
    pub frames: Option<String>,
    /// Frames per task (one Blender process each).
    #[arg(long)]
    pub chunk: Option<u32>,
    /// A .blend holding the cache object, camera and lights; default: the
    /// scene headless.py sets up around the cache.
    #[arg(long)]
    pub blend: Option<PathBuf>,
    /// Blender executable on the nodes.
    #[arg(long)]
    pub blender: Option<PathBuf>,
    /// The add-on's headless.py (default: blender_addon/headless.py beside
    /// the flip_ensemble package).
    #[arg(long)]
    pub headless: Option<PathBuf>,
    /// CPUs (Blender threads) per chunk.
    #[arg(long, default_value_t = 1)]
    pub cpus_per_chunk: u32,
    #[command(flatten)]
    pub scheduler: SchedulerArgs,
    /// Further arguments for headless.py (after --): --resolution 960x540
    /// --samples 32 --engine cycles --surface ...
    #[arg(last = true)]
    pub extra: Vec<String>,
}

pub fn run(a: FarmArgs) -> anyhow::Result<()> {
    check_python(&a.scheduler)?;
    let mut cmd = python_command(&a.scheduler, "farm");
    cmd.arg("--cache")
        .arg(&a.cache)
        .arg("--out")
        .arg(&a.out)
        .arg("--cpus-per-chunk")
        .arg(a.cpus_per_chunk.max(1).to_string());
    if let Some(f) = &a.frames {
        cmd.arg("--frames").arg(f);
    }
    if let Some(c) = a.chunk {
        cmd.arg("--chunk").arg(c.to_string());
    }
    for (flag, v) in [
        ("--blend", &a.blend),
        ("--blender", &a.blender),
        ("--headless", &a.headless),
    ] {
        if let Some(v) = v {
            cmd.arg(flag).arg(v);
        }
    }
    if !a.extra.is_empty() {
        cmd.arg("--").args(&a.extra);
    }
    let status = cmd
        .status()
        .with_context(|| format!("starting the scheduler ({})", a.scheduler.python_name()))?;
    if !status.success() {
        bail!(
            "the farm render of {} did not complete (exit {}); see {}/farm.json; the same command again renders only the missing frames",
            a.cache.display(),
            status.code().map_or("by a signal".into(), |c| c.to_string()),
            a.out.display()
        );
    }
    Ok(())
}
