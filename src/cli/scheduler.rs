//! What `flip ensemble` and `flip render-farm` share: the options of the
//! `flip_ensemble` scheduler (Ray or a local pool) and the Python that runs
//! it.

use clap::Args;
use std::path::PathBuf;
use std::process::Command;

#[derive(Args, Debug, Clone)]
pub struct SchedulerArgs {
    /// Join this Ray cluster (`ray start --head` prints its address);
    /// default: a local Ray cluster on this machine.
    #[arg(long, conflicts_with = "pool")]
    pub address: Option<String>,
    /// No Ray: a local pool of processes on this machine.
    #[arg(long)]
    pub pool: bool,
    /// Tasks at once on this machine (local cluster or pool; default: its
    /// CPUs divided by the CPUs per task).
    #[arg(long)]
    pub workers: Option<u32>,
    /// Re-runs of a task whose worker or process died.
    #[arg(long, default_value_t = 3)]
    pub max_retries: u32,
    /// Python with the flip_ensemble package (default: $FLIP_PYTHON, else
    /// python3).
    #[arg(long)]
    pub python: Option<PathBuf>,
}

impl SchedulerArgs {
    pub fn python_name(&self) -> String {
        match &self.python {
            Some(p) => p.display().to_string(),
            None => std::env::var("FLIP_PYTHON").unwrap_or_else(|_| "python3".into()),
        }
    }

    pub fn name(&self) -> &'static str {
        if self.pool {
            "pool"
        } else {
            "ray"
        }
    }
}

/// Checks that the Python runs and imports flip_ensemble (and Ray, unless
/// `--pool`), so a missing package is named before any work starts.
pub fn check_python(a: &SchedulerArgs) -> anyhow::Result<()> {
    let import = if a.pool {
        "import flip_ensemble"
    } else {
        "import flip_ensemble, ray"
    };
    let out = Command::new(a.python_name())
        .args(["-c", import])
        .output()
        .map_err(|e| {
            anyhow::anyhow!(
                "cannot run {} ({e}): give --python PATH or set FLIP_PYTHON",
                a.python_name()
            )
        })?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        let last = err.lines().last().unwrap_or("").trim();
        anyhow::bail!(
            "{} cannot `{import}` ({last}): install the scheduler with `bash scripts/ensure-ray.sh` (then --python .venv-ensemble/bin/python) or `pip install ./python`{}",
            a.python_name(),
            if a.pool { "" } else { "; --pool runs without Ray" }
        );
    }
    Ok(())
}

/// `PYTHON -m flip_ensemble SUBCOMMAND` with the scheduler's options.
pub fn python_command(a: &SchedulerArgs, subcommand: &str) -> Command {
    let mut cmd = Command::new(a.python_name());
    cmd.arg("-m").arg("flip_ensemble").arg(subcommand);
    if let Some(addr) = &a.address {
        cmd.arg("--address").arg(addr);
    }
    if a.pool {
        cmd.arg("--pool");
    }
    if let Some(w) = a.workers {
        cmd.arg("--workers").arg(w.to_string());
    }
    cmd.arg("--max-retries").arg(a.max_retries.to_string());
    cmd
}
