//! `flip ensemble SPEC.json -o OUT`: plans the members (library), has the
//! `flip_ensemble` Python package bake them (Ray or a local pool), then
//! reduces their flood rasters into the ensemble's maps (library).

use super::scheduler::{check_python, python_command, SchedulerArgs};
use anyhow::{bail, Context};
use clap::Args;
use flip::ensemble;
use serde_json::json;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

#[derive(Args, Debug)]
pub struct EnsembleArgs {
    /// Ensemble spec (JSON, see docs/ensembles.md).
    pub spec: PathBuf,
    /// Ensemble folder (made, or an earlier run of this ensemble: its done
    /// members are kept).
    #[arg(short, long)]
    pub out: PathBuf,
    /// CPUs (and bake threads) per member.
    #[arg(long, default_value_t = 1)]
    pub cpus_per_member: u32,
    /// Plan the members and write their scenes, bake nothing.
    #[arg(long)]
    pub plan_only: bool,
    #[command(flatten)]
    pub scheduler: SchedulerArgs,
}

pub fn run(a: EnsembleArgs) -> anyhow::Result<()> {
    let t0 = Instant::now();
    let prep = ensemble::prepare(&a.spec, &a.out)
        .with_context(|| format!("planning the ensemble of {}", a.spec.display()))?;
    let pending = prep.pending().len();
    let n = prep.members.len();
    eprintln!(
        "ensemble: {n} members in {}, {} done, {pending} to bake",
        a.out.display(),
        n - pending
    );
    let prepare_s = t0.elapsed().as_secs_f64();
    if a.plan_only {
        return Ok(());
    }
    let t1 = Instant::now();
    let interrupted = Arc::new(AtomicBool::new(false));
    if pending > 0 {
        check_python(&a.scheduler)?;
        let flip = std::env::current_exe().context("locating the flip binary")?;
        let plan = prep.write_plan(&flip)?;
        // Ctrl-C reaches the scheduler too (same process group): it stops
        // its tasks; this process waits for it, then records what is done.
        let flag = interrupted.clone();
        let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
        let mut cmd = python_command(&a.scheduler, "bake");
        cmd.arg(&plan)
            .arg("--cpus-per-member")
            .arg(a.cpus_per_member.max(1).to_string());
        let status = cmd
            .status()
            .with_context(|| format!("starting the scheduler ({})", a.scheduler.python_name()))?;
        if status.code() == Some(2) && !interrupted.load(Ordering::SeqCst) {
            bail!(
                "the scheduler ({}) refused the plan {}; is the flip_ensemble package installed \
                 (bash scripts/ensure-ray.sh, then --python .venv-ensemble/bin/python)?",
                a.scheduler.python_name(),
                plan.display()
            );
        }
    }
    let bake_s = t1.elapsed().as_secs_f64();
    let fin = ensemble::finish(
        &prep,
        json!({ "prepare_s": prepare_s, "bake_s": bake_s, "total_s": t0.elapsed().as_secs_f64(),
                "scheduler": a.scheduler.name(), "cpus_per_member": a.cpus_per_member }),
    )
    .context("reducing the ensemble")?;
    if interrupted.load(Ordering::SeqCst) {
        bail!(
            "interrupted: {} of {n} members done (kept); run the same command again to bake the rest",
            fin.done
        );
    }
    if !fin.failed.is_empty() {
        let list: Vec<String> = fin
            .failed
            .iter()
            .take(5)
            .map(|(id, e)| format!("member {id}: {e}"))
            .collect();
        bail!(
            "{} of {n} members not done, no maps written ({}); see {}/members/*/bake.log, and run again to retry them",
            fin.failed.len(),
            list.join("; "),
            a.out.display()
        );
    }
    eprintln!(
        "ensemble: {n} members reduced into {} maps in {:.3} s ({}/maps); {:.1} s in all",
        fin.maps.len(),
        fin.reduce_seconds,
        a.out.display(),
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}
