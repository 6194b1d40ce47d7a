//! The simulation a bake drives: the WGSL passes on the adapter
//! (`FlipWorld`) or the same passes in native code on the host's cores
//! (`NativeWorld`), chosen by `pressure.backend` (docs/performance.md: on
//! a CPU adapter the native passes run the substep many times faster).
//! Both take the same scene, solids, schedule and snapshots and report the
//! same figures, so a bake, a checkpoint or a resume does not care which.

use super::native::NativeWorld;
use super::world::{ColumnSample, FlipWorld, Snapshot, StepStats, Tally};
use crate::collision::SolidField;
use crate::error::GpuError;
use crate::frame::PointFrame;
use crate::gpu::GpuContext;
use crate::scene::Scene;
use std::collections::BTreeMap;

pub enum Engine<'a> {
    Gpu(Box<FlipWorld<'a>>),
    Native(Box<NativeWorld>),
}

/// Whether `scene` runs natively on this adapter (`pressure.backend`).
pub fn runs_native(gpu: &GpuContext, scene: &Scene) -> bool {
    let p = &scene.pressure;
    p.backend.native(gpu.info.device_type, p.solver)
}

impl<'a> Engine<'a> {
    /// Seeds the scene's particles (and relaxes them).
    pub fn new(
        gpu: &'a GpuContext,
        scene: &Scene,
        solids: &SolidField,
    ) -> Result<Engine<'a>, GpuError> {
        Ok(if runs_native(gpu, scene) {
            Engine::Native(Box::new(NativeWorld::new(scene, solids)?))
        } else {
            Engine::Gpu(Box::new(FlipWorld::new(gpu, scene, solids)?))
        })
    }

    /// Continues from a snapshot (of either engine).
    pub fn restore(
        gpu: &'a GpuContext,
        scene: &Scene,
        solids: &SolidField,
        snap: &Snapshot,
    ) -> Result<Engine<'a>, GpuError> {
        Ok(if runs_native(gpu, scene) {
            Engine::Native(Box::new(NativeWorld::restore(scene, solids, snap)?))
        } else {
            Engine::Gpu(Box::new(FlipWorld::restore(gpu, scene, solids, snap)?))
        })
    }

    pub fn is_native(&self) -> bool {
        matches!(self, Engine::Native(_))
    }

    pub fn step(&mut self, dt: f64) -> Result<StepStats, GpuError> {
        match self {
            Engine::Gpu(w) => w.step(dt),
            Engine::Native(w) => w.step(dt),
        }
    }

    /// Times every pass (GPU timestamps, or native wall time).
    pub fn enable_profiling(&mut self) {
        match self {
            Engine::Gpu(w) => w.enable_profiling(),
            Engine::Native(w) => w.enable_profiling(),
        }
    }

    pub fn enable_flood_columns(&mut self) {
        match self {
            Engine::Gpu(w) => w.enable_flood_columns(),
            Engine::Native(w) => w.enable_flood_columns(),
        }
    }

    pub fn schedule_solids(&mut self, t: f64, field: &SolidField) {
        match self {
            Engine::Gpu(w) => w.schedule_solids(t, field),
            Engine::Native(w) => w.schedule_solids(t, field),
        }
    }

    pub fn particle_count(&self) -> u32 {
        match self {
            Engine::Gpu(w) => w.particle_count(),
            Engine::Native(w) => w.particle_count(),
        }
    }

    pub fn read_particles_tallied(&self) -> Result<(PointFrame, Tally), GpuError> {
        match self {
            Engine::Gpu(w) => w.read_particles_tallied(),
            Engine::Native(w) => Ok(w.read_particles_tallied()),
        }
    }

    pub fn read_particles(&self) -> Result<PointFrame, GpuError> {
        Ok(self.read_particles_tallied()?.0)
    }

    pub fn snapshot(&self) -> Result<Snapshot, GpuError> {
        match self {
            Engine::Gpu(w) => w.snapshot(),
            Engine::Native(w) => Ok(w.snapshot()),
        }
    }

    /// Simulated time, seconds.
    pub fn time(&self) -> f64 {
        match self {
            Engine::Gpu(w) => w.time,
            Engine::Native(w) => w.time,
        }
    }

    /// Puts the clock at `t` (the bake lands each frame on its exact time).
    pub fn set_time(&mut self, t: f64) {
        match self {
            Engine::Gpu(w) => w.time = t,
            Engine::Native(w) => w.time = t,
        }
    }

    /// Largest particle speed after the last step.
    pub fn max_speed(&self) -> f64 {
        match self {
            Engine::Gpu(w) => w.max_speed,
            Engine::Native(w) => w.max_speed,
        }
    }

    /// The last substep's flood columns, when sampling is on.
    pub fn columns(&self) -> Option<&ColumnSample> {
        match self {
            Engine::Gpu(w) => w.columns.as_ref(),
            Engine::Native(w) => w.columns.as_ref(),
        }
    }

    /// Time per pass so far (ns, count), when profiling is on and timed.
    pub fn pass_totals(&self) -> Option<&BTreeMap<&'static str, (f64, u64)>> {
        match self {
            Engine::Gpu(w) => w.profiler.as_ref().map(|p| &p.totals),
            Engine::Native(w) => w.timings.as_ref(),
        }
    }
}
