//! `World`: a simulation a bake drives, one type over either engine's
//! passes: the host's bookkeeping ([`Host`]) and the passes ([`Passes`]),
//! stepped by the one [`substep`]. `FlipWorld` runs the WGSL kernels on an
//! adapter, `NativeWorld` the same passes on this machine's cores; a world
//! of either kind boxed as `World<dyn Passes>` is the bake's `Engine`.

use super::host::Host;
use super::native::NativePasses;
use super::substep::{self, rest_target, Lane, Passes, Snapshot, StepStats, Tally};
use super::wgsl::GpuPasses;
use super::whitewater::{Diffuse, SECTION as WHITEWATER_SECTION};
use crate::collision::SolidField;
use crate::error::{Error, SimError};
use crate::frame::PointFrame;
use crate::gpu::GpuContext;
use crate::scene::Scene;
use std::collections::BTreeMap;

/// The bookkeeping and the passes of one simulation. `P` may be unsized
/// (`dyn Passes`), so the passes come last.
pub struct World<P: ?Sized> {
    host: Host,
    pub passes: P,
}

/// The WGSL kernels on an adapter.
pub type FlipWorld<'a> = World<GpuPasses<'a>>;
/// Every pass in native code on the host's cores.
pub type NativeWorld = World<NativePasses>;

impl<'a> FlipWorld<'a> {
    /// Seeds the scene's particles and relaxes them, on the adapter.
    pub fn new(gpu: &'a GpuContext, scene: &Scene, solids: &SolidField) -> Result<Self, Error> {
        World::seeded(scene, solids, |host, pos, vel| {
            Ok(GpuPasses::new(gpu, host, solids, pos, vel)?)
        })
    }

    /// Starts from given particles (xyz in the first three lanes).
    pub fn with_particles(
        gpu: &'a GpuContext,
        scene: &Scene,
        solids: &SolidField,
        positions: &[Lane],
        velocities: &[Lane],
    ) -> Result<Self, Error> {
        World::build(scene, solids, positions, velocities, |host, pos, vel| {
            Ok(GpuPasses::new(gpu, host, solids, pos, vel)?)
        })
    }

    /// Continues from a snapshot of either engine.
    pub fn restore(
        gpu: &'a GpuContext,
        scene: &Scene,
        solids: &SolidField,
        snap: &Snapshot,
    ) -> Result<Self, Error> {
        let w = Self::with_particles(gpu, scene, solids, &snap.positions, &snap.velocities)?;
        w.restored(snap)
    }
}

impl NativeWorld {
    /// Seeds the scene's particles and relaxes them, natively.
    pub fn new(scene: &Scene, solids: &SolidField) -> Result<Self, Error> {
        World::seeded(scene, solids, |host, pos, vel| {
            Ok(NativePasses::new(host, solids, pos, vel))
        })
    }

    pub fn with_particles(
        scene: &Scene,
        solids: &SolidField,
        positions: &[Lane],
        velocities: &[Lane],
    ) -> Result<Self, Error> {
        World::build(scene, solids, positions, velocities, |host, pos, vel| {
            Ok(NativePasses::new(host, solids, pos, vel))
        })
    }

    pub fn restore(scene: &Scene, solids: &SolidField, snap: &Snapshot) -> Result<Self, Error> {
        let w = Self::with_particles(scene, solids, &snap.positions, &snap.velocities)?;
        w.restored(snap)
    }
}

impl<P: Passes> World<P> {
    /// A world of `positions`/`velocities` in `scene` (world coordinates):
    /// the host's bookkeeping in grid-local coordinates, as the solids are,
    /// and the passes `make` builds over all the slots (the particles, then
    /// free slots for the sources).
    fn build(
        scene: &Scene,
        solids: &SolidField,
        positions: &[Lane],
        velocities: &[Lane],
        make: impl FnOnce(&Host, &[Lane], &[Lane]) -> Result<P, Error>,
    ) -> Result<Self, Error> {
        let local = scene.to_local();
        let host = Host::new(&local, solids, positions, velocities)?;
        let cap = host.capacity() as usize;
        let (mut pos, mut vel) = (positions.to_vec(), velocities.to_vec());
        pos.resize(cap, [0.0; 4]);
        vel.resize(cap, [0.0; 4]);
        let passes = make(&host, &pos, &vel)?;
        Ok(World { host, passes })
    }

    /// The scene's seeded particles, relaxed towards the lattice's density
    /// (`substep::relax`) when the density correction is on.
    fn seeded(
        scene: &Scene,
        solids: &SolidField,
        make: impl FnOnce(&Host, &[Lane], &[Lane]) -> Result<P, Error>,
    ) -> Result<Self, Error> {
        // Seeding happens in grid-local coordinates, as the solids are.
        let local = scene.to_local();
        let seeded = super::seed::seed_particles(&local, solids, true);
        let mut w = Self::build(&local, solids, &seeded.positions, &seeded.velocities, make)?;
        if w.host.params.density_correction > 0.0 && !seeded.positions.is_empty() {
            let target = rest_target(&local, solids, w.host.params.rest_density as f64);
            w.passes.write_rest_target(&target)?;
            let (host, passes) = (&w.host, &mut w.passes);
            if passes.is_native() {
                on_pool(|| substep::relax(passes, host, solids, &seeded.positions))?;
            } else {
                substep::relax(passes, host, solids, &seeded.positions)?;
            }
        }
        Ok(w)
    }

    /// The solver's warm start, time and speed of `snap`.
    fn restored(mut self, snap: &Snapshot) -> Result<Self, Error> {
        let cells = self.host.params.cell_count() as usize;
        if snap.pressure.len() != cells {
            return Err(SimError::Snapshot(format!(
                "snapshot has {} pressure cells, the grid {cells}",
                snap.pressure.len()
            ))
            .into());
        }
        self.passes.write_pressure(&snap.pressure)?;
        self.host.time = snap.time;
        self.host.max_speed = snap.max_speed;
        Ok(self)
    }
}

impl<P: Passes + ?Sized> World<P> {
    /// One FLIP substep of length `dt`.
    pub fn step(&mut self, dt: f64) -> Result<StepStats, Error> {
        let (host, passes) = (&mut self.host, &mut self.passes);
        if passes.is_native() {
            on_pool(|| substep::substep(passes, host, dt))
        } else {
            substep::substep(passes, host, dt)
        }
    }

    /// From time `t` on the grid's solids are `field` (`Host::schedule_solids`).
    pub fn schedule_solids(&mut self, t: f64, field: &SolidField) {
        self.host.schedule_solids(t, field);
    }

    /// The scene's moving obstacles, placed anew every substep.
    pub fn set_motion(&mut self, motion: crate::collision::motion::Motion) {
        self.host.set_motion(motion);
    }

    /// Work the moving solids did on the liquid since t = 0, J.
    pub fn solid_work(&self) -> f64 {
        self.host.solid_work
    }

    /// Wall seconds spent placing the moving solids, and the substeps
    /// that did.
    pub fn motion_time(&self) -> (f64, u64) {
        self.host.motion_time
    }

    /// A resumed bake's work so far (from its checkpoint).
    pub fn set_solid_work(&mut self, joules: f64) {
        self.host.solid_work = joules;
    }

    /// The moving obstacles' poses now (grid-local), by obstacle index.
    pub fn obstacle_poses(&self) -> Vec<(usize, crate::collision::motion::Pose)> {
        self.host
            .motion()
            .map_or_else(Vec::new, |m| m.poses(self.host.time))
    }

    pub fn particle_count(&self) -> u32 {
        self.host.particle_count()
    }

    /// Times every pass (GPU timestamps where the adapter has them, or
    /// native wall time).
    pub fn enable_profiling(&mut self) {
        self.passes.enable_profiling();
    }

    /// Samples flood columns (depth, speed) at the start of every substep.
    pub fn enable_flood_columns(&mut self) {
        self.passes.enable_flood_columns();
    }

    /// Time per pass so far (ns, count), when profiling is on and timed.
    pub fn pass_totals(&self) -> Option<&BTreeMap<&'static str, (f64, u64)>> {
        self.passes.pass_totals()
    }

    pub fn is_native(&self) -> bool {
        self.passes.is_native()
    }

    /// The uniform the next substep starts from (`dims[3]`: the live
    /// particles), for tests that run the phases one by one.
    pub fn params(&self) -> super::params::Params {
        self.host.params
    }

    /// Simulated time, seconds.
    pub fn time(&self) -> f64 {
        self.host.time
    }

    /// Puts the clock at `t` (the bake lands each frame on its exact time).
    pub fn set_time(&mut self, t: f64) {
        self.host.time = t;
    }

    /// Largest particle speed after the last step.
    /// The largest speed the next substep must resolve: the particles'
    /// after the last one, or a moving solid's (over the next millisecond:
    /// keys are linear between them).
    pub fn max_speed(&self) -> f64 {
        self.host.max_speed.max(self.host.solid_speed(1e-3))
    }

    /// The last substep's flood columns, when sampling is on.
    pub fn columns(&self) -> Option<&substep::ColumnSample> {
        self.host.columns.as_ref()
    }

    /// The particles in the domain (removed ones left out; ids are the
    /// slots: the seeding order, then the order the sources emitted them,
    /// never reused) and the tally of where all of them came from and went.
    pub fn read_particles_tallied(&self) -> Result<(PointFrame, Tally), Error> {
        let (pos, vel) = self.read_lanes()?;
        Ok(self.split(&pos, &vel))
    }

    /// Every particle slot's position and velocity lanes, the removed ones
    /// too (their mark in pos.w, their last state kept): the coupled model
    /// hands the newly removed ones on to the shallow-water engine.
    pub fn read_lanes(&self) -> Result<(Vec<Lane>, Vec<Lane>), Error> {
        let n = self.host.particle_count();
        if n == 0 {
            return Ok((Vec::new(), Vec::new()));
        }
        self.passes.read_particles(n)
    }

    /// [`World::read_lanes`]'s slots as the frame of the particles in the
    /// domain and the tally of where all of them came from and went.
    pub fn split(&self, pos: &[Lane], vel: &[Lane]) -> (PointFrame, Tally) {
        let mut tally = self.host.tally();
        let mut frame = PointFrame::default();
        for (i, (p, v)) in pos.iter().zip(vel).enumerate() {
            if p[3] != 0.0 {
                tally.remove(p[3]);
                continue;
            }
            frame.positions.push([p[0], p[1], p[2]]);
            frame.velocities.push([v[0], v[1], v[2]]);
            frame.ids.push(i as u32);
        }
        (frame, tally)
    }

    /// The render attributes of the particles `split` keeps from these
    /// lanes, in its order: speed, the grid's vorticity at each one, age
    /// (the clock minus its emission time; seeded ones were born at 0) and
    /// source (the fluid block of a seeded particle, the fluid blocks'
    /// count plus s for source s's).
    pub fn point_attributes(
        &mut self,
        pos: &[Lane],
        vel: &[Lane],
    ) -> Result<crate::frame::PointAttributes, Error> {
        let p = self.host.params;
        let grid = crate::grid::Grid {
            origin: [0, 1, 2].map(|a| p.origin[a] as f64),
            cell_size: p.h as f64,
            dims: [p.dims[0], p.dims[1], p.dims[2]],
        };
        let vort = crate::metrics::vorticity(&self.passes.read_face_velocities()?, &grid);
        let blocks = self.host.scene().fluid.len();
        let now = self.host.time as f32;
        let mut emitted = vec![0usize; self.host.scene().sources.len()];
        let mut out = crate::frame::PointAttributes::default();
        for (x, v) in pos.iter().zip(vel) {
            // Source s's particles take slots in the order they were
            // emitted: the k-th met is its particle k.
            let (source, born) = if v[3] > 0.0 {
                let s = v[3] as usize - 1;
                let k = emitted[s];
                emitted[s] += 1;
                ((blocks + s) as u16, self.host.birth(s, k))
            } else {
                (((-v[3]) as usize).saturating_sub(1) as u16, 0.0)
            };
            if x[3] != 0.0 {
                continue;
            }
            out.speed
                .push((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt());
            out.vorticity.push(crate::metrics::sample_cells(
                &vort,
                &grid,
                [x[0], x[1], x[2]],
            ));
            out.age.push((now - born).max(0.0));
            out.source.push(source);
        }
        Ok(out)
    }

    pub fn read_particles(&self) -> Result<PointFrame, Error> {
        Ok(self.read_particles_tallied()?.0)
    }

    /// The whitewater at a frame's end (`None` when it is off): the removed
    /// particles dropped, the rest sorted by emission and the new ones
    /// given ids (`WhitewaterHost::compact`), loaded back into the slots.
    pub fn whitewater_frame(&mut self) -> Result<Option<Vec<Diffuse>>, Error> {
        let Some(w) = self.host.whitewater.as_mut() else {
            return Ok(None);
        };
        let d = w.compact(self.passes.read_whitewater(w.count)?);
        self.passes.write_whitewater(&d)?;
        Ok(Some(d))
    }

    /// The whitewater's slots in use, in slot order (`None` when it is off).
    pub fn read_whitewater(&self) -> Result<Option<Vec<Diffuse>>, Error> {
        match &self.host.whitewater {
            Some(w) => Ok(Some(self.passes.read_whitewater(w.count)?)),
            None => Ok(None),
        }
    }

    /// Loads diffuse particles into the whitewater's slots (tests; a bake
    /// restores them from its checkpoint with `restore_whitewater`).
    pub fn write_whitewater(&mut self, d: &[Diffuse]) -> Result<(), Error> {
        if let Some(w) = self.host.whitewater.as_mut() {
            if d.len() > w.capacity() as usize {
                return Err(SimError::Snapshot(format!(
                    "{} diffuse particles, more than max_particles ({})",
                    d.len(),
                    w.capacity()
                ))
                .into());
            }
            w.count = d.len() as u32;
            self.passes.write_whitewater(d)?;
        }
        Ok(())
    }

    /// The whitewater's checkpoint section (taken at a frame's end, after
    /// `whitewater_frame`), when it is on.
    pub fn whitewater_section(&self) -> Result<Option<(String, Vec<u8>)>, Error> {
        match &self.host.whitewater {
            Some(w) => {
                let d = self.passes.read_whitewater(w.count)?;
                Ok(Some((WHITEWATER_SECTION.to_string(), w.encode(&d))))
            }
            None => Ok(None),
        }
    }

    /// Continues the whitewater of a checkpoint's section.
    pub fn restore_whitewater(&mut self, bytes: &[u8]) -> Result<(), Error> {
        if let Some(w) = self.host.whitewater.as_mut() {
            let d = w.decode(bytes)?;
            self.passes.write_whitewater(&d)?;
        }
        Ok(())
    }

    /// Everything a later step depends on, read back bit for bit: a world
    /// restored from it continues exactly as this one would (checkpoints).
    pub fn snapshot(&self) -> Result<Snapshot, Error> {
        let (positions, velocities) = self.passes.read_particles(self.host.particle_count())?;
        Ok(Snapshot {
            positions,
            velocities,
            pressure: self.passes.read_pressure()?,
            time: self.host.time,
            max_speed: self.host.max_speed,
        })
    }
}

/// Runs `f` on one of rayon's worker threads. A parallel loop started from
/// a thread outside the pool is queued to the pool and the caller sleeps
/// until it is done (a futex wake and wait per loop); a native substep
/// starts about six hundred loops (most in the MGPCG's V-cycles, many on
/// coarse levels that run as one task), so the whole substep runs inside
/// the pool, where a loop that does not split runs in place.
fn on_pool<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    let mut out = None;
    rayon::scope(|_| out = Some(f()));
    out.expect("the scope ran its body")
}
