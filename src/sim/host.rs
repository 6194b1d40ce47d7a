//! The bookkeeping both engines share, kept on the host: the substep's
//! parameters, particle slots and their capacity, the sources' emission,
//! the scheduled solid fields, the clock and the speed that sets the next
//! substep. An engine's passes only see what [`Host`] hands them.

use super::params::Params;
use super::sources::SourceSites;
use super::substep::{Lane, SolidUpdate, Tally};
use crate::collision::motion::Motion;
use crate::collision::SolidField;
use crate::error::{Error, SimError};
use crate::scene::Scene;

pub(crate) struct Host {
    /// The uniform every pass reads; `dims[3]` is the live particle count.
    pub params: Params,
    /// The scene in grid-local coordinates, as the solids are.
    scene: Scene,
    /// The sources' emission sites, and what each has emitted so far.
    sources: Vec<SourceSites>,
    emitted: Vec<u64>,
    /// Particles seeded at t = 0 (the first slots), and slots allocated.
    seeded: u32,
    capacity: u32,
    /// Solid fields from a time on, not yet swapped in (obstacles removed
    /// at a time).
    removals: Vec<SolidUpdate>,
    /// Simulated time, seconds.
    pub time: f64,
    /// Largest particle speed after the last step (sets the next substep).
    pub max_speed: f64,
    /// The last substep's flood columns, when sampling is on.
    pub columns: Option<super::substep::ColumnSample>,
    /// The moving obstacles, placed anew every substep.
    motion: Option<Motion>,
    /// The last substep's moving faces: (open share, solid velocity).
    moving_faces: Option<(Vec<f32>, Vec<f32>)>,
    /// Work the moving solids did on the liquid since t = 0, J.
    pub solid_work: f64,
    /// Wall time spent placing the moving solids (s) and the substeps that
    /// did (`--stats`).
    pub motion_time: (f64, u64),
    /// The whitewater's bookkeeping, when the scene has it on.
    pub whitewater: Option<super::whitewater::WhitewaterHost>,
    /// Per source, the emission times of its particles 0.. found so far
    /// (`birth`; a pure function of the hydrograph, so never checkpointed).
    births: Vec<Vec<f32>>,
}

impl Host {
    /// The bookkeeping of a world starting from `positions`/`velocities`
    /// (seeded ones have vel.w = -(block + 1), or 0 where the block is not
    /// known; those of source s vel.w = s + 1) in
    /// `scene` (grid-local). Slots are allocated for the seeded particles
    /// and all the sources' hydrographs can emit.
    pub fn new(
        scene: &Scene,
        solids: &SolidField,
        positions: &[Lane],
        velocities: &[Lane],
    ) -> Result<Host, SimError> {
        let params = Params::new(scene, &solids.grid, positions.len() as u32);
        let seeded = velocities.iter().filter(|v| v[3] <= 0.0).count() as u32;
        let emitted: Vec<u64> = (0..scene.sources.len())
            .map(|s| velocities.iter().filter(|v| v[3] == (s + 1) as f32).count() as u64)
            .collect();
        let capacity = seeded as u64 + scene.source_particle_bound();
        if capacity < positions.len() as u64 || capacity > u32::MAX as u64 {
            return Err(SimError::TooLarge {
                what: "particles (seeded plus the sources' hydrograph volume)".into(),
                needed: format!("{} particles", capacity.max(positions.len() as u64)),
                limit: format!("{} slots", capacity.min(u32::MAX as u64)),
            });
        }
        let max_speed = velocities
            .iter()
            .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt() as f64)
            .fold(0.0, f64::max);
        Ok(Host {
            params,
            sources: (0..scene.sources.len())
                .map(|i| SourceSites::new(scene, solids, i))
                .collect(),
            scene: scene.clone(),
            emitted,
            seeded,
            capacity: capacity as u32,
            removals: Vec::new(),
            time: 0.0,
            max_speed,
            columns: None,
            motion: None,
            moving_faces: None,
            solid_work: 0.0,
            motion_time: (0.0, 0),
            whitewater: super::whitewater::WhitewaterHost::new(scene),
            births: vec![Vec::new(); scene.sources.len()],
        })
    }

    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    pub fn capacity(&self) -> u32 {
        self.capacity
    }

    pub fn particle_count(&self) -> u32 {
        self.params.dims[3]
    }

    /// The solves' relative tolerance and iteration cap (`pressure`).
    pub fn solver_limits(&self) -> (f64, u32) {
        let p = &self.scene.pressure;
        (p.tolerance, p.max_iterations)
    }

    /// From time `t` on the grid's solids are `field` (an obstacle removed
    /// at `t`, collision::build_at): swapped in before the first substep
    /// that starts at or after `t`. A restored world given the same
    /// schedule swaps in, before its first substep, every field whose time
    /// has passed, so it continues as the uninterrupted one.
    pub fn schedule_solids(&mut self, t: f64, field: &SolidField) {
        self.removals.push(SolidUpdate::new(t, field));
        self.removals.sort_by(|a, b| a.time.total_cmp(&b.time));
    }

    /// The latest scheduled solid field whose time has come (the earlier
    /// ones are dropped with it).
    pub fn due_removal(&mut self) -> Option<SolidUpdate> {
        let k = self.removals.iter().rposition(|r| r.time <= self.time)?;
        self.removals.drain(..=k).next_back()
    }

    /// Moving obstacles: from now on every substep places them anew.
    pub fn set_motion(&mut self, motion: Motion) {
        self.motion = Some(motion);
    }

    pub fn motion(&self) -> Option<&Motion> {
        self.motion.as_ref()
    }

    /// The solids a substep of `dt` starting now runs with, when they
    /// change: the moving obstacles at the substep's end (their velocity
    /// over it on the faces), else a removal whose time has come.
    pub fn solids_for(&mut self, dt: f64) -> Option<SolidUpdate> {
        let Some(m) = &self.motion else {
            return self.due_removal();
        };
        let t0 = std::time::Instant::now();
        let update = SolidUpdate::moved(self.time, m.at(self.time, dt));
        self.moving_faces = Some((update.face_open.clone(), update.velocity.clone()));
        self.motion_time.0 += t0.elapsed().as_secs_f64();
        self.motion_time.1 += 1;
        Some(update)
    }

    /// The speed of the fastest moving solid over the next `dt`, m/s (0:
    /// none moves): the substep's CFL bound counts it.
    pub fn solid_speed(&self, dt: f64) -> f64 {
        self.motion.as_ref().map_or(0.0, |m| m.speed(self.time, dt))
    }

    /// Adds the work the moving solids did on the liquid over the substep
    /// of `dt` just run, from its pressure `q` (p / rho, per cell) and cell
    /// types: on each face the solid's share (1 - open) h^2 pushes with the
    /// fluid's pressure on either side, power sum (p_upper - p_lower) A u.
    pub fn add_solid_work(&mut self, dt: f64, q: &[f32], types: &[u32]) {
        let Some((open, vel)) = &self.moving_faces else {
            return;
        };
        let rho = self.scene.physics.density;
        let d = self.params.dims;
        let (n, h) = (
            [d[0] as usize, d[1] as usize, d[2] as usize],
            self.params.h as f64,
        );
        let fluid_q = |c: [usize; 3], ok: bool| -> f64 {
            if !ok {
                return 0.0;
            }
            let i = c[0] + n[0] * (c[1] + n[1] * c[2]);
            if types[i] == crate::sim::contract::cell::FLUID {
                q[i] as f64
            } else {
                0.0
            }
        };
        let mut power = 0.0;
        for axis in 0..3 {
            let fd = crate::collision::cut::face_grid(n, axis);
            let off = [0usize, 1, 2]
                .iter()
                .take(axis)
                .map(|&a| {
                    crate::collision::cut::face_grid(n, a)
                        .iter()
                        .product::<usize>()
                })
                .sum::<usize>();
            for k in 0..fd[2] {
                for j in 0..fd[1] {
                    for i in 0..fd[0] {
                        let f = off + i + fd[0] * (j + fd[1] * k);
                        let u = vel[f] as f64;
                        if u == 0.0 {
                            continue;
                        }
                        let c1 = [i, j, k];
                        let mut c0 = c1;
                        let lower = c0[axis] > 0;
                        if lower {
                            c0[axis] -= 1;
                        }
                        let upper = c1[axis] < n[axis];
                        let dp = fluid_q(c1, upper) - fluid_q(c0, lower);
                        power += rho * dp * (1.0 - open[f] as f64) * h * h * u;
                    }
                }
            }
        }
        self.solid_work += power * dt;
    }

    /// Emits the sources' particles for the substep [time, time + dt] into
    /// the next free slots (before the step, so they move with it), through
    /// `write(first slot, positions, velocities)`.
    pub fn emit(
        &mut self,
        dt: f64,
        mut write: impl FnMut(u32, &[Lane], &[Lane]) -> Result<(), Error>,
    ) -> Result<(), Error> {
        let t1 = self.time + dt;
        for i in 0..self.sources.len() {
            let target = self.scene.emitted_by(i, t1);
            let first = self.emitted[i];
            if target <= first {
                continue;
            }
            let room = (self.capacity - self.params.dims[3]) as u64;
            let n = (target - first).min(room);
            let (pos, vel): (Vec<Lane>, Vec<Lane>) = (first..first + n)
                .map(|k| self.sources[i].particle(k))
                .unzip();
            write(self.params.dims[3], &pos, &vel)?;
            self.params.dims[3] += n as u32;
            self.emitted[i] = first + n;
        }
        Ok(())
    }

    /// After a substep of `dt`: the clock, the speed and the flood columns
    /// sampled at its start.
    pub fn finish(&mut self, dt: f64, max_speed: f64, columns: Option<crate::frame::Columns>) {
        if let Some(columns) = columns {
            self.columns = Some(super::substep::ColumnSample {
                time: self.time,
                dt,
                columns,
            });
        }
        self.time += dt;
        self.max_speed = max_speed;
    }

    /// When source `s` emitted its particle `k`: when its hydrograph had
    /// delivered k + 1 particle volumes (to within the substep that
    /// emitted it).
    pub fn birth(&mut self, s: usize, k: usize) -> f32 {
        let vp = self.scene.particle_volume();
        let (source, known) = (&self.scene.sources[s], &mut self.births[s]);
        while known.len() <= k {
            let n = known.len() as f64 + 1.0;
            known.push(source.time_of_volume(n * vp) as f32);
        }
        known[k]
    }

    /// Where the particles came from and went (none removed yet: the
    /// caller counts them with `Tally::remove`).
    pub fn tally(&self) -> Tally {
        Tally {
            seeded: self.seeded as u64,
            emitted: self.emitted.iter().sum(),
            ..Default::default()
        }
    }
}
