//! One FLIP substep and the seeding's relaxation, written once over the
//! phases both engines implement ([`Passes`]): the WGSL kernels recorded
//! into command encoders (`sim::wgsl::GpuPasses`) or the same passes in
//! native code on the host's cores (`sim::native::NativePasses`). The order
//! of the seed's algorithm (section 5.1) lives in [`substep`] and nowhere
//! else; what a phase does inside (the GPU's fused compute passes and
//! readbacks, the native particle sort and fused gather) is private to its
//! engine. tests/passes.rs runs both engines phase by phase from the same
//! fields and compares what each phase wrote.
//!
//! Two solves per substep share one matrix (fluid cells, Neumann at
//! solids, ghost-fluid free surface): the density projection (a potential
//! psi whose gradient moves particles back to rest density,
//! docs/method.md) and the pressure projection (zero divergence). Only
//! positions carry the first.
//!
//! Also here: the engine-neutral types a bake, a checkpoint and the tests
//! read ([`StepStats`], [`Tally`], [`Snapshot`], [`ColumnSample`],
//! [`SolidUpdate`]) and the constants of the substep's schedule.

use super::host::Host;
use super::params::Params;
use super::pressure::SolveReport;
use super::seed::seed_particles;
use super::whitewater::{Diffuse, WhitewaterParams};
use crate::collision::SolidField;
use crate::error::Error;
use crate::scene::Scene;
use std::collections::BTreeMap;

/// One particle attribute as both engines store it (xyz + a lane: w of a
/// position is non-zero once the particle left the domain; w of a velocity
/// is -(block + 1) for a particle seeded in fluid block `block` and s + 1
/// for one emitted by source s).
pub type Lane = [f32; 4];

/// Layers of velocity extrapolation, in pairs, for a CFL number: a particle
/// moving `cfl` cells per substep plus its one-cell stencil must still read
/// extrapolated velocities (cfl 1: 2 layers; cfl 2: 4).
pub(crate) fn extrapolation_pairs(cfl: f64) -> u32 {
    (((cfl + 1.0) / 2.0).ceil() as u32).clamp(1, 4)
}

/// Relative residual the density projection stops at: it is a correction
/// of a fraction of a cell, re-solved every substep.
pub(crate) const DENSITY_TOLERANCE: f64 = 1e-3;

/// MGPCG iterations of the density projection per substep. It is a
/// correction re-solved every substep from the current density, so a
/// partial solve is enough: on the 1/16 m dam break (3 s), 2 iterations
/// instead of the 4 the tolerance takes keep the volume figure (-1.99% ..
/// +0.55% vs -2.11% .. +0.60%) and the energy (+0.36% vs +0.37% of the
/// releasable), for 12% less CPU time (docs/performance.md). Letting an
/// impact take up to 8 (where the largest density error exceeds 5%) fires
/// on 158 of the res-64 dam break's 160 substeps and moves no figure:
/// obstacle sample, 3 s, volume -0.71% .. +0.18% with it and -0.63% ..
/// +0.21% without; particles in cells more than 5% compressed at its
/// splash 2.4-4.6% with it and 2.5-4.8% without (38-44% with the
/// correction off, which the same figure reads); without it bakes are 1.12x
/// faster (docs/method.md).
pub(crate) const DENSITY_ITERATIONS: u32 = 2;

/// Density projections applied to the seeded particles before frame 1:
/// they remove the smooth part of the jittered seeding's density error.
pub(crate) const SEED_RELAXATION: u32 = 8;

/// Gradient steps on the seeding's density error after the projections
/// (particles_relax): they remove its cell-scale part. On the resting tank
/// of tests/engine.rs (1/32 m, 2 s), max speed: 0 steps 0.018 m/s, 32
/// steps 0.0007, 64 steps 0.0003 m/s (the projections alone reach 0.0003
/// only after 128 of them, 9x the start-up time). On the 65k-particle dam
/// break the 64 steps take 3 s.
pub(crate) const SEED_GRADIENT_STEPS: u32 = 64;

#[derive(Debug, Clone, Copy, Default)]
pub struct StepStats {
    pub dt: f64,
    pub max_speed: f64,
    pub pressure: SolveReport,
    /// The density projection's solve (zero iterations when it is off).
    pub density: SolveReport,
    /// Non-zero when a P2G fixed-point sum overflowed (1) or a particle was
    /// faster than the fixed point takes (2): the step's grid is wrong.
    pub overflow: u32,
}

/// Where the particles of a frame came from and went: seeded, emitted by
/// the sources, removed through open faces, removed by sinks (counts of
/// particles, each carrying `Scene::particle_volume`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Tally {
    pub seeded: u64,
    pub emitted: u64,
    /// Left through an open face (pos.w = 1).
    pub removed: u64,
    /// Entered a sink (pos.w = 2).
    pub sunk: u64,
}

impl Tally {
    /// Counts a removed particle by its mark (pos.w: 2 a sink, else an
    /// open face).
    pub(crate) fn remove(&mut self, mark: f32) {
        if mark == 2.0 {
            self.sunk += 1;
        } else {
            self.removed += 1;
        }
    }

    /// Particles in the domain.
    pub fn alive(&self) -> u64 {
        self.seeded + self.emitted - self.removed - self.sunk
    }
}

/// What a world holds of a solid field (collision::SolidField): closed
/// cells, distance field, open face shares, cut cells' density factors and
/// the solids' velocity on the faces; swapped in at `time` (both engines):
/// a removal's field, or a substep's moving obstacles.
pub struct SolidUpdate {
    pub time: f64,
    pub solid: Vec<u32>,
    pub sdf: Vec<f32>,
    pub face_open: Vec<f32>,
    pub density_scale: Vec<f32>,
    pub obstacle_faces: bool,
    /// Per MAC face, the solids' velocity along its axis, m/s (0: static).
    pub velocity: Vec<f32>,
    /// Whether any solid moves (the passes then read `velocity`).
    pub moving: bool,
}

impl SolidUpdate {
    /// A static field.
    pub fn new(time: f64, field: &SolidField) -> SolidUpdate {
        Self::with_closed(time, field, &field.closed())
    }

    /// A field whose closed cells (`SolidField::closed`) are known.
    fn with_closed(time: f64, field: &SolidField, closed: &[u8]) -> SolidUpdate {
        let faces = crate::collision::cut::face_count(&field.grid);
        SolidUpdate {
            time,
            solid: closed.iter().map(|&s| s as u32).collect(),
            sdf: field.sdf.clone(),
            face_open: field.face_open(),
            density_scale: field.density_scale.clone(),
            obstacle_faces: field.faces.any_closed_inside(&field.grid),
            velocity: vec![0.0; faces],
            moving: false,
        }
    }

    /// The field of a substep with moving obstacles.
    pub fn moved(time: f64, m: crate::collision::motion::MovedField) -> SolidUpdate {
        SolidUpdate {
            velocity: m.velocity,
            moving: true,
            ..SolidUpdate::with_closed(time, &m.field, &m.closed)
        }
    }
}

/// Flood columns sampled at the start of a substep (docs/flood.md).
#[derive(Debug, Clone, Default)]
pub struct ColumnSample {
    /// Start time of the substep, seconds.
    pub time: f64,
    pub dt: f64,
    pub columns: crate::frame::Columns,
}

/// The state a step carries to the next one, as CPU data (see
/// `World::snapshot`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Snapshot {
    /// Raw vec4 lanes, in id order.
    pub positions: Vec<[f32; 4]>,
    pub velocities: Vec<[f32; 4]>,
    /// The pressure solve's warm start, one value per cell.
    pub pressure: Vec<f32>,
    pub time: f64,
    pub max_speed: f64,
}

/// The fields a phase reads and writes, as host arrays (particles in id
/// order): what tests/passes.rs compares between the engines after each
/// phase, and loads into both before the next, so a difference shows in
/// the phase that made it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PhaseFields {
    pub positions: Vec<Lane>,
    pub velocities: Vec<Lane>,
    /// MAC face velocities, the start-of-step field, and which faces hold
    /// liquid (or were extrapolated).
    pub faces: Vec<f32>,
    pub faces_old: Vec<f32>,
    pub valid: Vec<u32>,
    /// Cells: type, fixed-point density splat, particle count, ghost-fluid
    /// diagonal, right-hand side, pressure, density potential.
    pub cell_type: Vec<u32>,
    pub density: Vec<i32>,
    pub count: Vec<u32>,
    pub ghost: Vec<f32>,
    pub rhs: Vec<f32>,
    pub pressure: Vec<f32>,
    pub psi: Vec<f32>,
}

/// What a substep's last phase reports.
#[derive(Debug, Clone, Default)]
pub struct StepEnd {
    pub max_speed: f64,
    pub overflow: u32,
    /// The flood columns sampled at the substep's start,
    /// when sampling is on.
    pub columns: Option<crate::frame::Columns>,
    /// The whitewater's slots in use after the substep (0 when it is off).
    pub diffuse: u32,
}

/// The phases of a substep and of the seeding's relaxation, and the state
/// the host reads and writes between substeps. Each engine implements every
/// phase with its own schedule; [`substep`] and [`relax`] call them in the
/// one order.
pub trait Passes: Send {
    /// This substep's parameters (dt, the live particle count).
    fn begin(&mut self, params: &Params) -> Result<(), Error>;
    /// 1-2: P2G transfer (and the flood columns), normalisation, cell
    /// types, ghost-fluid distances, the domain's walls.
    fn transfer(&mut self) -> Result<(), Error>;
    /// Extrapolation into faces without liquid, then the solid condition
    /// on obstacles' closed faces.
    fn extrapolate(&mut self) -> Result<(), Error>;
    /// 3a: keeps the start-of-step field for the FLIP delta (P2G velocities
    /// with the walls enforced and the faces inside solids extrapolated),
    /// then gravity, walls, bed friction; the density error (the density
    /// projection's right-hand side) when `density`.
    fn forces(&mut self, density: bool) -> Result<(), Error>;
    /// 3b: the density projection's potential psi, from zero every substep
    /// (no hidden state, so a resumed bake continues bit for bit).
    fn density_solve(&mut self, tolerance: f64, max_iterations: u32) -> Result<SolveReport, Error>;
    /// 3c: divergence of the face velocities.
    fn pressure_rhs(&mut self) -> Result<(), Error>;
    /// 3c: pressure, warm-started from the last substep's.
    fn pressure_solve(&mut self, tolerance: f64, max_iterations: u32)
        -> Result<SolveReport, Error>;
    /// 3d: the pressure gradient subtracted from the faces.
    fn pressure_apply(&mut self) -> Result<(), Error>;
    /// 4-5: psi's gradient, G2P (FLIP/PIC blend), RK2 advection,
    /// collisions and the removal of particles through open faces.
    fn advect(&mut self) -> Result<(), Error>;
    /// 6: the whitewater (`passes::whitewater`): its particles advanced
    /// through this substep's liquid, then new ones emitted from the
    /// surface cells' potentials. Called only when the scene has it on.
    fn whitewater(&mut self, w: &WhitewaterParams) -> Result<(), Error>;
    /// What the substep measured (largest speed, overflow, flood columns,
    /// the whitewater's slots in use).
    fn end(&mut self) -> Result<StepEnd, Error>;

    /// Relaxation set-up: `params` with dt = 0, the density aimed at the
    /// rest target.
    fn relax_begin(&mut self, params: &Params) -> Result<(), Error>;
    /// One density projection of the seeding: splat, cell types, density
    /// error, solve, move the particles by grad psi.
    fn relax_project(&mut self, tolerance: f64, max_iterations: u32) -> Result<(), Error>;
    /// `steps` gradient steps on the cell-scale density error.
    fn relax_steps(&mut self, steps: u32) -> Result<(), Error>;
    /// Clears the relaxation's potentials and puts back the substep's
    /// `params`.
    fn relax_end(&mut self, params: &Params) -> Result<(), Error>;

    /// Writes particles into slots `at..` (emission, the seeding's clamp).
    fn write_particles(&mut self, at: u32, pos: &[Lane], vel: &[Lane]) -> Result<(), Error>;
    /// The first `n` particles' lanes, in id order.
    fn read_particles(&self, n: u32) -> Result<(Vec<Lane>, Vec<Lane>), Error>;
    /// The pressure solve's warm start, one value per cell.
    fn read_pressure(&self) -> Result<Vec<f32>, Error>;
    /// The MAC face velocities the last substep ended with.
    fn read_face_velocities(&self) -> Result<Vec<f32>, Error>;
    /// The whitewater's first `n` slots (empty when it is off).
    fn read_whitewater(&self, n: u32) -> Result<Vec<Diffuse>, Error>;
    /// Loads diffuse particles into slots 0.. (the frame's compaction, a
    /// checkpoint, a test); the slots in use become `d.len()`.
    fn write_whitewater(&mut self, d: &[Diffuse]) -> Result<(), Error>;
    /// Each cell's type (`contract::cell`), as the last classification left it.
    fn read_cell_types(&self) -> Result<Vec<u32>, Error>;
    fn write_pressure(&mut self, pressure: &[f32]) -> Result<(), Error>;
    /// The relative density the seeding is relaxed towards.
    fn write_rest_target(&mut self, target: &[f32]) -> Result<(), Error>;
    /// Swaps in a scheduled solid field.
    fn apply_solids(&mut self, removal: &SolidUpdate);
    /// The phases' fields, the first `n` particles among them (after what
    /// the phases recorded has run).
    fn read_fields(&mut self, n: u32) -> Result<PhaseFields, Error>;
    /// Loads `fields` (particles into slots 0..), after what the phases
    /// recorded has run.
    fn write_fields(&mut self, fields: &PhaseFields) -> Result<(), Error>;

    fn enable_profiling(&mut self);
    fn enable_flood_columns(&mut self);
    /// Time per pass so far (ns, count), when profiling is on and timed.
    fn pass_totals(&self) -> Option<&BTreeMap<&'static str, (f64, u64)>>;
    /// Whether the phases run on this machine's cores: the substep then
    /// runs inside rayon's pool, so its parallel loops do not each wake
    /// the pool from outside.
    fn is_native(&self) -> bool;
}

/// One FLIP substep of length `dt`: the one place the phases' order is
/// written.
pub(crate) fn substep<P: Passes + ?Sized>(
    p: &mut P,
    host: &mut Host,
    dt: f64,
) -> Result<StepStats, Error> {
    if let Some(r) = host.solids_for(dt) {
        host.params.motion[0] = if r.moving { 1.0 } else { 0.0 };
        p.apply_solids(&r);
    }
    host.emit(dt, |at, pos, vel| p.write_particles(at, pos, vel))?;
    host.params.dt = dt as f32;
    p.begin(&host.params)?;
    p.transfer()?;
    p.extrapolate()?;
    let project_density = host.params.density_correction > 0.0;
    p.forces(project_density)?;
    let (tolerance, max_iterations) = host.solver_limits();
    let mut density = SolveReport::default();
    if project_density {
        density = p.density_solve(
            tolerance.max(DENSITY_TOLERANCE),
            max_iterations.min(DENSITY_ITERATIONS),
        )?;
    }
    p.pressure_rhs()?;
    let pressure = p.pressure_solve(tolerance, max_iterations)?;
    p.pressure_apply()?;
    p.extrapolate()?;
    p.advect()?;
    if let Some(w) = &host.whitewater {
        p.whitewater(&w.params(dt))?;
    }
    let end = p.end()?;
    if host.motion().is_some() {
        let (q, types) = (p.read_pressure()?, p.read_cell_types()?);
        host.add_solid_work(dt, &q, &types);
    }
    host.finish(dt, end.max_speed, end.columns);
    if let Some(w) = host.whitewater.as_mut() {
        w.finish(end.diffuse);
    }
    Ok(StepStats {
        dt,
        max_speed: end.max_speed,
        pressure,
        density,
        overflow: end.overflow,
    })
}

/// Density projections, then gradient steps on the density error (no time
/// passes, velocities untouched): brings jittered seeding to the lattice's
/// density before the first frame, so the liquid does not spend its first
/// substeps rearranging, nor a resting tank slosh. The solves run over the
/// whole grid (`Params::solver_cells` as `Params::new` sets it): the
/// relaxation's cell types make the cells just outside the blocks fluid
/// too. Relaxed particles are then clamped into the block they were seeded
/// in (`seeded`: their positions before).
pub(crate) fn relax<P: Passes + ?Sized>(
    p: &mut P,
    host: &Host,
    solids: &SolidField,
    seeded: &[Lane],
) -> Result<(), Error> {
    let mut params = host.params;
    params.dt = 0.0;
    params.density_correction = 1.0;
    params.relax_to_target = 1.0;
    let (tolerance, max_iterations) = host.solver_limits();
    p.relax_begin(&params)?;
    for _ in 0..SEED_RELAXATION {
        p.relax_project(tolerance.max(DENSITY_TOLERANCE), max_iterations)?;
    }
    p.relax_steps(SEED_GRADIENT_STEPS)?;
    p.relax_end(&host.params)?;
    let n = seeded.len() as u32;
    let (mut pos, vel) = p.read_particles(n)?;
    clamp_to_blocks(host.scene(), solids, &mut pos, seeded);
    p.write_particles(0, &pos, &vel)
}

/// The relative density the seeding is relaxed towards: the lattice
/// seeding's splat.
pub(crate) fn rest_target(scene: &Scene, solids: &SolidField, ppc: f64) -> Vec<f32> {
    let lattice: Vec<[f32; 3]> = seed_particles(scene, solids, false)
        .positions
        .iter()
        .map(|p| [p[0], p[1], p[2]])
        .collect();
    let mut rho = crate::metrics::density(&lattice, &solids.grid, Some(&solids.closed()));
    crate::metrics::scale_density(&mut rho, &solids.density_scale);
    rho.iter().map(|&r| (r / ppc) as f32).collect()
}

/// Relaxed particles stay inside the block they were seeded in (`seeded`:
/// their positions before the relaxation): one pushed past a block's free
/// surface would start as spray. A box block clamps them to its box, a
/// level block under its level; a mesh block (or a level block's particle
/// that left its polygon) puts one whose sub-cell left it back where it was
/// seeded.
fn clamp_to_blocks(scene: &Scene, solids: &SolidField, pos: &mut [Lane], seeded: &[Lane]) {
    for (p, p0) in pos.iter_mut().zip(seeded) {
        let x0 = [p0[0] as f64, p0[1] as f64, p0[2] as f64];
        let Some(bi) = super::seed::block_of(scene, solids, x0) else {
            continue;
        };
        let pad = 1e-4 * solids.grid.cell_size;
        let block = &scene.fluid[bi];
        match (&block.aabb, block.level) {
            (Some(b), _) => {
                for (a, x) in p.iter_mut().take(3).enumerate() {
                    let (lo, hi) = (b.min[a] + pad, b.max[a] - pad);
                    *x = (*x as f64).clamp(lo, hi.max(lo)) as f32;
                }
            }
            (None, Some(level)) => {
                // Under the level; one whose plan position left the
                // polygon goes back where it was seeded.
                p[2] = p[2].min((level - pad) as f32);
                let x = [p[0] as f64, p[1] as f64, p[2] as f64];
                if block.holds(x) != Some(true) {
                    p[..3].copy_from_slice(&p0[..3]);
                }
            }
            (None, None) => {
                let x = [p[0] as f64, p[1] as f64, p[2] as f64];
                if super::seed::block_of(scene, solids, x) != Some(bi) {
                    p[..3].copy_from_slice(&p0[..3]);
                }
            }
        }
    }
}
