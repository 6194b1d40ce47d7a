//! Process-wide counts of what the CPU asks of the GPU: dispatches,
//! submits, synchronisations (waits for the GPU) and bytes read back. On a
//! software driver each has a fixed cost beside the arithmetic; `flip bake
//! --stats` and `cargo bench --bench bake` divide them per substep so the
//! overheads show next to the per-pass GPU times.

use std::sync::atomic::{AtomicU64, Ordering};

static DISPATCHES: AtomicU64 = AtomicU64::new(0);
static SUBMITS: AtomicU64 = AtomicU64::new(0);
static SYNCS: AtomicU64 = AtomicU64::new(0);
static READBACK_BYTES: AtomicU64 = AtomicU64::new(0);

/// A snapshot of the counts (subtract two for what happened in between).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counts {
    pub dispatches: u64,
    pub submits: u64,
    pub syncs: u64,
    pub readback_bytes: u64,
}

impl std::ops::Sub for Counts {
    type Output = Counts;
    fn sub(self, o: Counts) -> Counts {
        Counts {
            dispatches: self.dispatches - o.dispatches,
            submits: self.submits - o.submits,
            syncs: self.syncs - o.syncs,
            readback_bytes: self.readback_bytes - o.readback_bytes,
        }
    }
}

impl Counts {
    /// One line of these counts divided by `substeps`.
    pub fn per_substep(&self, substeps: u64) -> String {
        let per = |x: u64| x as f64 / substeps.max(1) as f64;
        format!(
            "per substep: {:.1} dispatches, {:.1} submits, {:.1} GPU waits, {:.0} bytes read back (frames' particles included)",
            per(self.dispatches),
            per(self.submits),
            per(self.syncs),
            per(self.readback_bytes)
        )
    }
}

pub fn now() -> Counts {
    Counts {
        dispatches: DISPATCHES.load(Ordering::Relaxed),
        submits: SUBMITS.load(Ordering::Relaxed),
        syncs: SYNCS.load(Ordering::Relaxed),
        readback_bytes: READBACK_BYTES.load(Ordering::Relaxed),
    }
}

pub(crate) fn dispatched() {
    DISPATCHES.fetch_add(1, Ordering::Relaxed);
}

pub(crate) fn synced(bytes: u64) {
    SYNCS.fetch_add(1, Ordering::Relaxed);
    READBACK_BYTES.fetch_add(bytes, Ordering::Relaxed);
}

/// `queue.submit`, counted.
pub fn submit(queue: &wgpu::Queue, commands: wgpu::CommandBuffer) {
    SUBMITS.fetch_add(1, Ordering::Relaxed);
    queue.submit([commands]);
}
