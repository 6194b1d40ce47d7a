//! The substep's phases as WGSL kernels on an adapter (`GpuPasses`): each
//! phase records its kernels into the current command encoder, which is
//! submitted where the host must wait (before a solve, at the substep's
//! end). Everything stays on the GPU; a substep reads back 16 bytes (the
//! maximum speed, which sets the next substep, and the P2G overflow flag),
//! the fluid slab's bounds and the solvers' residuals.

use super::host::Host;
use super::params::Params;
use super::passes::faces::gpu::{BedFriction, FacesExtrapolate};
use super::passes::flood::gpu::FloodColumns;
use super::passes::pressure::{PressureSolver, SolveReport};
use super::passes::single::SinglePass;
use super::passes::whitewater::gpu::WhitewaterGpu;
use super::passes::{cells, density, faces, particles, pressure, transfer};
use super::state::{slot, SimState};
use super::substep::{extrapolation_pairs, Lane, Passes, PhaseFields, SolidUpdate, StepEnd};
use super::whitewater::{Diffuse, WhitewaterParams};
use crate::collision::SolidField;
use crate::error::{Error, GpuError};
use crate::gpu::profiler::Profiler;
use crate::gpu::readback::{map_staging, read_buffer, read_buffers};
use crate::gpu::GpuContext;
use crate::scene::Solver;
use std::collections::BTreeMap;

pub struct GpuPasses<'a> {
    gpu: &'a GpuContext,
    /// This substep's uniform (the host's, with the solvers' slab set here).
    params: Params,
    pub state: SimState,
    solver: Solver,
    p2g: SinglePass,
    normalize: SinglePass,
    classify: SinglePass,
    ghost: SinglePass,
    density_rhs: SinglePass,
    extrapolate: FacesExtrapolate,
    constrain: SinglePass,
    /// Whether the scene has obstacle faces for `constrain` to hold.
    has_obstacle_faces: bool,
    forces: SinglePass,
    boundary: SinglePass,
    rhs: SinglePass,
    pressure: PressureSolver,
    apply: SinglePass,
    g2p: SinglePass,
    advect: SinglePass,
    psi_gradient: SinglePass,
    relax_step: SinglePass,
    friction: Option<BedFriction>,
    extrapolation_pairs: u32,
    staging: wgpu::Buffer,
    flood: Option<FloodColumns>,
    /// The whitewater's kernels and buffers, when the scene has it on.
    whitewater: Option<WhitewaterGpu>,
    /// The commands recorded since the last submission.
    encoder: Option<wgpu::CommandEncoder>,
    /// Per-pass GPU times, when profiling is on.
    profiler: Option<Profiler>,
}

impl<'a> GpuPasses<'a> {
    /// Uploads the slots `pos`/`vel` (the host's capacity) and the solids,
    /// and builds every kernel.
    pub(crate) fn new(
        gpu: &'a GpuContext,
        host: &Host,
        solids: &SolidField,
        pos: &[Lane],
        vel: &[Lane],
    ) -> Result<GpuPasses<'a>, GpuError> {
        let (scene, params) = (host.scene(), &host.params);
        let d = &gpu.device;
        let state = SimState::new(d, &gpu.limits, params, pos, vel, solids)?;
        // The reduce slots, then the whitewater's allocator.
        let staging = d.create_buffer(&wgpu::BufferDescriptor {
            label: Some("step readback"),
            size: slot::COUNT * 4 + WhitewaterGpu::READBACK,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let whitewater = scene
            .whitewater
            .enabled
            .then(|| WhitewaterGpu::new(d, &state, scene.whitewater.max_particles));
        Ok(GpuPasses {
            gpu,
            params: *params,
            solver: scene.pressure.solver,
            p2g: transfer::gpu::p2g_scatter(d, &state),
            normalize: transfer::gpu::p2g_normalize(d, &state),
            classify: cells::gpu::cells_classify(d, &state),
            ghost: cells::gpu::cells_ghost(d, &state),
            density_rhs: density::gpu::density_rhs(d, &state),
            extrapolate: FacesExtrapolate::new(d, &state),
            constrain: faces::gpu::faces_constrain(d, &state),
            has_obstacle_faces: solids.faces.any_closed_inside(&solids.grid),
            forces: faces::gpu::forces_apply(d, &state),
            boundary: faces::gpu::boundary_enforce(d, &state),
            rhs: pressure::gpu::pressure_rhs(d, &state),
            pressure: PressureSolver::new(d, params, &state, scene.pressure.solver),
            apply: pressure::gpu::pressure_apply(d, &state),
            g2p: particles::gpu::g2p_gather(d, &state),
            advect: particles::gpu::particles_advect(d, &state),
            psi_gradient: density::gpu::faces_psi_gradient(d, &state),
            relax_step: particles::gpu::particles_relax(d, &state),
            friction: BedFriction::new(d, &state, scene, solids),
            extrapolation_pairs: extrapolation_pairs(scene.physics.cfl),
            state,
            staging,
            flood: None,
            whitewater,
            encoder: None,
            profiler: None,
        })
    }

    /// Submits what was recorded (with the profiler's timestamps resolved
    /// and collected).
    fn submit(&mut self) {
        let Some(mut enc) = self.encoder.take() else {
            return;
        };
        if let Some(p) = &self.profiler {
            p.resolve(&mut enc);
        }
        crate::gpu::counters::submit(&self.gpu.queue, enc.finish());
        if let Some(p) = self.profiler.as_mut() {
            p.collect(&self.gpu.device);
        }
    }

    /// Records one compute pass labelled `label` (timed when profiling).
    fn pass(&mut self, label: &'static str, record: impl FnOnce(&mut wgpu::ComputePass, &Self)) {
        open(&mut self.encoder, &self.gpu.device);
        let mut enc = self.encoder.take().expect("opened");
        let mut prof = self.profiler.take();
        {
            let mut pass = begin(&mut enc, &mut prof, label);
            record(&mut pass, self);
        }
        self.profiler = prof;
        self.encoder = Some(enc);
    }

    fn write_params(&self, params: &Params) {
        self.gpu
            .queue
            .write_buffer(&self.state.params, 0, bytemuck::bytes_of(params));
    }

    /// A solve's wall time, for the profile.
    fn add_wall(&mut self, label: &'static str, t0: std::time::Instant) {
        if let Some(p) = self.profiler.as_mut() {
            p.add_wall(label, t0.elapsed().as_secs_f64());
        }
    }

    /// Narrows both solves of this step to the z-slab that holds every fluid
    /// cell (the layers cells_classify recorded; `pressure::slab`): one
    /// small readback, and every solver dispatch shrinks to the liquid's
    /// height (docs/performance.md).
    fn restrict_solvers_to_the_liquid(&mut self) -> Result<(), GpuError> {
        let (dev, queue, s) = (&self.gpu.device, &self.gpu.queue, &self.state);
        let raw = read_buffers(dev, queue, &[(&s.reduce, slot::COUNT * 4)])?;
        let word = |k: u64| {
            raw.first()
                .and_then(|b| b.get(k as usize * 4..k as usize * 4 + 4))
                .map(|w| u32::from_le_bytes([w[0], w[1], w[2], w[3]]))
                .unwrap_or(0)
        };
        let (top, bottom) = (word(slot::FLUID_TOP), word(slot::FLUID_BOTTOM));
        let nz = self.params.dims[2];
        let layers = (top > 0 && bottom > 0).then(|| (nz - bottom.min(nz), top - 1));
        let dims = [self.params.dims[0], self.params.dims[1], nz];
        let [first, count] = pressure::slab(dims, layers);
        self.params.solver_cells = [first, count, 0, 0];
        self.write_params(&self.params);
        self.pressure.set_layers(queue, layers);
        Ok(())
    }

    /// Reads any cell-sized f32/u32 buffer (for tests and diagnostics).
    pub fn read_cells(&self, buffer: &wgpu::Buffer) -> Result<Vec<u8>, GpuError> {
        read_buffer(
            &self.gpu.device,
            &self.gpu.queue,
            buffer,
            self.state.cells_n as u64 * 4,
        )
    }

    pub fn read_faces(&self, buffer: &wgpu::Buffer) -> Result<Vec<u8>, GpuError> {
        read_buffer(
            &self.gpu.device,
            &self.gpu.queue,
            buffer,
            self.state.faces_n as u64 * 4,
        )
    }
}

impl Passes for GpuPasses<'_> {
    fn begin(&mut self, params: &Params) -> Result<(), Error> {
        self.params = *params;
        self.state.particles = params.dims[3];
        self.write_params(params);
        Ok(())
    }

    fn transfer(&mut self) -> Result<(), Error> {
        let s = &self.state;
        let (mom, wsum, density, count, reduce) =
            (&s.mom, &s.wsum, &s.density, &s.count, &s.reduce);
        let enc = open(&mut self.encoder, &self.gpu.device);
        for b in [mom, wsum, density, count, reduce] {
            enc.clear_buffer(b, 0, None);
        }
        if let Some(f) = &self.flood {
            f.clear(enc);
        }
        self.pass("p2g_scatter", |pass, w| {
            w.p2g.record(pass, &w.state);
            if let Some(f) = &w.flood {
                f.record(pass, &w.state);
            }
        });
        self.pass("p2g_normalize+classify+ghost+boundary", |pass, w| {
            let s = &w.state;
            w.normalize.record(pass, s);
            w.classify.record(pass, s);
            w.ghost.record(pass, s);
            w.boundary.record(pass, s);
        });
        Ok(())
    }

    fn extrapolate(&mut self) -> Result<(), Error> {
        let pairs = self.extrapolation_pairs;
        self.pass("faces_extrapolate", |pass, w| {
            w.extrapolate.record(pass, &w.state, pairs)
        });
        if self.has_obstacle_faces {
            self.pass("faces_constrain", |pass, w| {
                w.constrain.record(pass, &w.state)
            });
            let s = &self.state;
            let (tmp, faces, n) = (&s.faces_tmp, &s.faces, s.faces_n as u64 * 4);
            open(&mut self.encoder, &self.gpu.device).copy_buffer_to_buffer(tmp, 0, faces, 0, n);
        }
        Ok(())
    }

    fn forces(&mut self, density: bool) -> Result<(), Error> {
        let s = &self.state;
        let (faces, faces_old, n) = (&s.faces, &s.faces_old, s.faces_n as u64 * 4);
        let enc = open(&mut self.encoder, &self.gpu.device);
        enc.copy_buffer_to_buffer(faces, 0, faces_old, 0, n);
        self.pass("forces+boundary+density_rhs", |pass, w| {
            let s = &w.state;
            w.forces.record(pass, s);
            w.boundary.record(pass, s);
            if let Some(f) = &w.friction {
                f.record(pass, s);
            }
            if density {
                w.density_rhs.record(pass, s);
            }
        });
        self.submit();
        self.restrict_solvers_to_the_liquid()?;
        Ok(())
    }

    fn density_solve(&mut self, tolerance: f64, max_iterations: u32) -> Result<SolveReport, Error> {
        // The solver works on `pressure`: keep the pressure's warm start
        // aside; psi starts from zero.
        let s = &self.state;
        let (p, keep, n) = (&s.pressure, &s.pressure_keep, s.cells_n as u64 * 4);
        let enc = open(&mut self.encoder, &self.gpu.device);
        enc.copy_buffer_to_buffer(p, 0, keep, 0, n);
        enc.clear_buffer(p, 0, None);
        self.submit();
        let t0 = std::time::Instant::now();
        let (dev, queue, s) = (&self.gpu.device, &self.gpu.queue, &self.state);
        let report = self
            .pressure
            .solve(dev, queue, s, tolerance, max_iterations)?;
        self.add_wall("density solve (wall)", t0);
        let s = &self.state;
        let (p, psi, keep, n) = (&s.pressure, &s.psi, &s.pressure_keep, s.cells_n as u64 * 4);
        let enc = open(&mut self.encoder, &self.gpu.device);
        enc.copy_buffer_to_buffer(p, 0, psi, 0, n);
        enc.copy_buffer_to_buffer(keep, 0, p, 0, n);
        Ok(report)
    }

    fn pressure_rhs(&mut self) -> Result<(), Error> {
        let reduce = &self.state.reduce;
        let enc = open(&mut self.encoder, &self.gpu.device);
        enc.clear_buffer(reduce, slot::MAX_RHS * 4, Some(4));
        self.pass("pressure_rhs", |pass, w| w.rhs.record(pass, &w.state));
        self.submit();
        Ok(())
    }

    fn pressure_solve(
        &mut self,
        tolerance: f64,
        max_iterations: u32,
    ) -> Result<SolveReport, Error> {
        let t0 = std::time::Instant::now();
        let (dev, queue, s) = (&self.gpu.device, &self.gpu.queue, &self.state);
        let report = self
            .pressure
            .solve(dev, queue, s, tolerance, max_iterations)?;
        self.add_wall("pressure solve (wall)", t0);
        Ok(report)
    }

    fn pressure_apply(&mut self) -> Result<(), Error> {
        let reduce = &self.state.reduce;
        let enc = open(&mut self.encoder, &self.gpu.device);
        enc.clear_buffer(reduce, slot::MAX_SPEED * 4, Some(4));
        self.pass("pressure_apply", |pass, w| w.apply.record(pass, &w.state));
        Ok(())
    }

    fn advect(&mut self) -> Result<(), Error> {
        self.pass("g2p_gather", |pass, w| w.g2p.record(pass, &w.state));
        self.pass("particles_advect", |pass, w| {
            w.psi_gradient.record(pass, &w.state);
            w.advect.record(pass, &w.state);
        });
        Ok(())
    }

    fn end(&mut self) -> Result<StepEnd, Error> {
        {
            let (reduce, staging) = (&self.state.reduce, &self.staging);
            let flood = &self.flood;
            let enc = open(&mut self.encoder, &self.gpu.device);
            enc.copy_buffer_to_buffer(reduce, 0, staging, 0, slot::COUNT * 4);
            if let Some(f) = flood {
                f.copy_out(enc);
            }
            if let Some(w) = &self.whitewater {
                w.copy_out(enc, staging, slot::COUNT * 4);
            }
        }
        self.submit();
        let dev = &self.gpu.device;
        let n = slot::COUNT * 4
            + self
                .whitewater
                .as_ref()
                .map_or(0, |_| WhitewaterGpu::READBACK);
        let bytes = map_staging(dev, &self.staging, n)?;
        let diffuse = match &self.whitewater {
            Some(w) => w.slots_in_use(&bytes[slot::COUNT as usize * 4..]),
            None => 0,
        };
        let columns = match &self.flood {
            Some(f) => {
                let raw: Vec<[f32; 4]> = bytemuck::pod_collect_to_vec(&map_staging(
                    dev,
                    &f.staging,
                    f.column_count as u64 * 16,
                )?);
                let lane = |k: usize| raw.iter().map(|c| c[k]).collect();
                Some(crate::frame::Columns {
                    depth: lane(0),
                    speed: lane(1),
                    u: lane(2),
                    v: lane(3),
                })
            }
            None => None,
        };
        let word = |k: u64| {
            let k = k as usize * 4;
            u32::from_le_bytes([bytes[k], bytes[k + 1], bytes[k + 2], bytes[k + 3]])
        };
        Ok(StepEnd {
            max_speed: f32::from_bits(word(slot::MAX_SPEED)) as f64,
            overflow: word(slot::OVERFLOW),
            columns,
            diffuse,
        })
    }

    fn whitewater(&mut self, w: &WhitewaterParams) -> Result<(), Error> {
        let Some(ww) = self.whitewater.as_mut() else {
            return Ok(());
        };
        ww.begin(&self.gpu.queue, w);
        self.pass("whitewater", |pass, me| {
            if let Some(ww) = &me.whitewater {
                ww.record(pass, &me.state);
            }
        });
        Ok(())
    }

    fn relax_begin(&mut self, params: &Params) -> Result<(), Error> {
        self.write_params(params);
        Ok(())
    }

    fn relax_project(&mut self, tolerance: f64, max_iterations: u32) -> Result<(), Error> {
        let s = &self.state;
        let cleared = [
            &s.mom,
            &s.wsum,
            &s.density,
            &s.count,
            &s.reduce,
            &s.pressure,
        ];
        let enc = open(&mut self.encoder, &self.gpu.device);
        for b in cleared {
            enc.clear_buffer(b, 0, None);
        }
        self.pass("relax", |pass, w| {
            let s = &w.state;
            w.p2g.record(pass, s);
            w.normalize.record(pass, s);
            w.classify.record(pass, s);
            w.ghost.record(pass, s);
            w.density_rhs.record(pass, s);
        });
        self.submit();
        let (dev, queue, s) = (&self.gpu.device, &self.gpu.queue, &self.state);
        self.pressure
            .solve(dev, queue, s, tolerance, max_iterations)?;
        let s = &self.state;
        let (p, psi, n) = (&s.pressure, &s.psi, s.cells_n as u64 * 4);
        let (faces, faces_old) = (&s.faces, &s.faces_old);
        let enc = open(&mut self.encoder, &self.gpu.device);
        enc.copy_buffer_to_buffer(p, 0, psi, 0, n);
        // dt = 0: advection moves particles by grad psi only.
        for b in [faces, faces_old] {
            enc.clear_buffer(b, 0, None);
        }
        self.pass("relax", |pass, w| {
            w.psi_gradient.record(pass, &w.state);
            w.advect.record(pass, &w.state);
        });
        self.submit();
        Ok(())
    }

    fn relax_steps(&mut self, steps: u32) -> Result<(), Error> {
        // The cell-scale error: density splat, cut-cell scale (classify),
        // one gradient step; all of them in one submission.
        for _ in 0..steps {
            let s = &self.state;
            let cleared = [&s.mom, &s.wsum, &s.density, &s.count];
            let enc = open(&mut self.encoder, &self.gpu.device);
            for b in cleared {
                enc.clear_buffer(b, 0, None);
            }
            self.pass("relax", |pass, w| {
                let s = &w.state;
                w.p2g.record(pass, s);
                w.classify.record(pass, s);
                w.relax_step.record(pass, s);
            });
        }
        self.submit();
        Ok(())
    }

    fn relax_end(&mut self, params: &Params) -> Result<(), Error> {
        let s = &self.state;
        let enc = open(&mut self.encoder, &self.gpu.device);
        for b in [&s.pressure, &s.psi] {
            enc.clear_buffer(b, 0, None);
        }
        self.submit();
        self.write_params(params);
        Ok(())
    }

    fn write_particles(&mut self, at: u32, pos: &[Lane], vel: &[Lane]) -> Result<(), Error> {
        let offset = at as u64 * 16;
        let queue = &self.gpu.queue;
        queue.write_buffer(&self.state.pos, offset, bytemuck::cast_slice(pos));
        queue.write_buffer(&self.state.vel, offset, bytemuck::cast_slice(vel));
        Ok(())
    }

    /// Ids are the slots on the GPU.
    fn read_particles(&self, n: u32) -> Result<(Vec<Lane>, Vec<Lane>), Error> {
        if n == 0 {
            return Ok((Vec::new(), Vec::new()));
        }
        let s = &self.state;
        let bytes = n as u64 * 16;
        let mut raw = read_buffers(
            &self.gpu.device,
            &self.gpu.queue,
            &[(&s.pos, bytes), (&s.vel, bytes)],
        )?;
        let vel = bytemuck::pod_collect_to_vec(&raw.pop().unwrap_or_default());
        let pos = bytemuck::pod_collect_to_vec(&raw.pop().unwrap_or_default());
        Ok((pos, vel))
    }

    fn read_face_velocities(&self) -> Result<Vec<f32>, Error> {
        Ok(bytemuck::pod_collect_to_vec(
            &self.read_faces(&self.state.faces)?,
        ))
    }

    fn read_whitewater(&self, n: u32) -> Result<Vec<Diffuse>, Error> {
        match &self.whitewater {
            Some(w) => Ok(w.read(&self.gpu.device, &self.gpu.queue, n)?),
            None => Ok(Vec::new()),
        }
    }

    fn write_whitewater(&mut self, d: &[Diffuse]) -> Result<(), Error> {
        if let Some(w) = self.whitewater.as_mut() {
            w.write(&self.gpu.queue, d)?;
        }
        Ok(())
    }

    fn read_pressure(&self) -> Result<Vec<f32>, Error> {
        Ok(bytemuck::pod_collect_to_vec(
            &self.read_cells(&self.state.pressure)?,
        ))
    }

    fn read_cell_types(&self) -> Result<Vec<u32>, Error> {
        Ok(bytemuck::pod_collect_to_vec(
            &self.read_cells(&self.state.cell_type)?,
        ))
    }

    fn write_pressure(&mut self, pressure: &[f32]) -> Result<(), Error> {
        self.gpu
            .queue
            .write_buffer(&self.state.pressure, 0, bytemuck::cast_slice(pressure));
        Ok(())
    }

    fn write_rest_target(&mut self, target: &[f32]) -> Result<(), Error> {
        self.gpu
            .queue
            .write_buffer(&self.state.psi_target, 0, bytemuck::cast_slice(target));
        Ok(())
    }

    /// Uploads the field and rebuilds the pressure solver (the multigrid's
    /// coarse levels are made from the open face shares).
    fn apply_solids(&mut self, r: &SolidUpdate) {
        let (queue, s) = (&self.gpu.queue, &mut self.state);
        queue.write_buffer(&s.solid, 0, bytemuck::cast_slice(&r.solid));
        queue.write_buffer(&s.sdf, 0, bytemuck::cast_slice(&r.sdf));
        queue.write_buffer(&s.face_open, 0, bytemuck::cast_slice(&r.face_open));
        queue.write_buffer(&s.density_scale, 0, bytemuck::cast_slice(&r.density_scale));
        queue.write_buffer(&s.solid_vel, 0, bytemuck::cast_slice(&r.velocity));
        s.face_open_host = r.face_open.clone();
        self.has_obstacle_faces = r.obstacle_faces;
        self.pressure =
            PressureSolver::new(&self.gpu.device, &self.params, &self.state, self.solver);
    }

    fn read_fields(&mut self, n: u32) -> Result<PhaseFields, Error> {
        self.submit();
        let (positions, velocities) = self.read_particles(n)?;
        let s = &self.state;
        let pod = |b: Vec<u8>| bytemuck::pod_collect_to_vec::<u8, u32>(&b);
        let faces = |b| -> Result<Vec<u32>, Error> { Ok(pod(self.read_faces(b)?)) };
        let cells = |b| -> Result<Vec<u32>, Error> { Ok(pod(self.read_cells(b)?)) };
        let float = |v: Vec<u32>| v.into_iter().map(f32::from_bits).collect();
        let int = |v: Vec<u32>| v.into_iter().map(|x| x as i32).collect();
        Ok(PhaseFields {
            positions,
            velocities,
            faces: float(faces(&s.faces)?),
            faces_old: float(faces(&s.faces_old)?),
            valid: faces(&s.valid)?,
            cell_type: cells(&s.cell_type)?,
            density: int(cells(&s.density)?),
            count: cells(&s.count)?,
            ghost: float(cells(&s.ghost)?),
            rhs: float(cells(&s.rhs)?),
            pressure: float(cells(&s.pressure)?),
            psi: float(cells(&s.psi)?),
        })
    }

    fn write_fields(&mut self, f: &PhaseFields) -> Result<(), Error> {
        // What was recorded runs first: the writes replace its results.
        self.submit();
        self.write_particles(0, &f.positions, &f.velocities)?;
        let (queue, s) = (&self.gpu.queue, &self.state);
        let put = |b: &wgpu::Buffer, bytes: &[u8]| queue.write_buffer(b, 0, bytes);
        put(&s.faces, bytemuck::cast_slice(&f.faces));
        put(&s.faces_old, bytemuck::cast_slice(&f.faces_old));
        put(&s.valid, bytemuck::cast_slice(&f.valid));
        put(&s.cell_type, bytemuck::cast_slice(&f.cell_type));
        put(&s.density, bytemuck::cast_slice(&f.density));
        put(&s.count, bytemuck::cast_slice(&f.count));
        put(&s.ghost, bytemuck::cast_slice(&f.ghost));
        put(&s.rhs, bytemuck::cast_slice(&f.rhs));
        put(&s.pressure, bytemuck::cast_slice(&f.pressure));
        put(&s.psi, bytemuck::cast_slice(&f.psi));
        Ok(())
    }

    /// Times every pass with timestamp queries (where the adapter has them).
    fn enable_profiling(&mut self) {
        if self.gpu.timestamps {
            self.profiler = Some(Profiler::new(&self.gpu.device, &self.gpu.queue));
        }
    }

    fn enable_flood_columns(&mut self) {
        let n = self.params.dims[0] * self.params.dims[1];
        self.flood = Some(FloodColumns::new(&self.gpu.device, &self.state, n));
    }

    fn pass_totals(&self) -> Option<&BTreeMap<&'static str, (f64, u64)>> {
        self.profiler.as_ref().map(|p| &p.totals)
    }

    fn is_native(&self) -> bool {
        false
    }
}

/// The encoder the next commands go into (a new one after a submission).
fn open<'e>(
    encoder: &'e mut Option<wgpu::CommandEncoder>,
    device: &wgpu::Device,
) -> &'e mut wgpu::CommandEncoder {
    encoder.get_or_insert_with(|| {
        device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("substep"),
        })
    })
}

/// A compute pass, timed when a profiler is given.
fn begin<'e>(
    enc: &'e mut wgpu::CommandEncoder,
    prof: &mut Option<Profiler>,
    label: &'static str,
) -> wgpu::ComputePass<'e> {
    let timestamp_writes = prof.as_mut().and_then(|p| p.writes(label));
    enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
        label: Some(label),
        timestamp_writes,
    })
}
