//! The substep's phases in native code on the host's cores
//! (`NativePasses`): the passes of `sim::wgsl` (the same kernels in the
//! same order, the same two solves), each a function of this folder named
//! like its shader. It exists for machines whose only adapter is a CPU
//! (lavapipe) or that have none: there the GPU's memory is host memory and
//! its compute the same cores, and native code ran the passes 40-70x
//! faster than the WGSL did (docs/performance.md). No state crosses to a
//! device, so a substep has no dispatch, submit or readback at all. Private
//! to this schedule: the particle sort by cell (`order`), and g2p_gather
//! fused into the advection's loop (both read the same three stencils at
//! the particle; the psi gradient, which neither reads, moves before them).

use super::passes::cells::native::{self as cells, ClassifyIn};
use super::passes::density::native as density;
use super::passes::faces::{native as faces, spans};
use super::passes::flood::native as flood;
use super::passes::lattice::{Cells, Lattice};
use super::passes::particles::native::{self as particles, AdvectIn, RelaxIn};
use super::passes::pressure::native as pressure;
use super::passes::transfer::native::{self as transfer, Sums};
use super::passes::transfer::order::Order;
use super::passes::whitewater::native as ww;
use super::whitewater::{Diffuse, WhitewaterParams};
use crate::collision::SolidField;
use crate::error::Error;
use crate::sim::host::Host;
use crate::sim::params::Params;
use crate::sim::passes::pressure::{NativeMgpcg, SolveReport};
use crate::sim::substep::{extrapolation_pairs, Lane, Passes, PhaseFields, SolidUpdate, StepEnd};
use std::collections::BTreeMap;
use std::time::Instant;

/// Whether any cell is solid or any distance is nearer than FAR (what
/// `AdvectIn::obstacles` and `RelaxIn::obstacles` say).
fn any_obstacle(solid: &[u32], sdf: &[f32]) -> bool {
    solid.iter().any(|&s| s != 0) || sdf.iter().any(|&d| d != crate::collision::FAR)
}

/// The simulation's fields as host arrays (the buffers of `sim::state`).
struct Fields {
    pos: Vec<Lane>,
    vel: Vec<Lane>,
    sums: Sums,
    /// The other threads' P2G grids, kept between substeps.
    spare: Vec<Sums>,
    faces: Vec<f32>,
    faces_old: Vec<f32>,
    faces_tmp: Vec<f32>,
    valid: Vec<u32>,
    valid_tmp: Vec<u32>,
    face_open: Vec<f32>,
    /// The moving solids' velocity along each face's axis (0: static).
    solid_vel: Vec<f32>,
    solid: Vec<u32>,
    /// 1 in a sink's cells (empty: no sinks), as the GPU's `sink`.
    sink: Vec<u32>,
    density_scale: Vec<f32>,
    sdf: Vec<f32>,
    cell_type: Vec<u32>,
    rhs: Vec<f32>,
    pressure: Vec<f32>,
    ghost: Vec<f32>,
    psi: Vec<f32>,
    psi_target: Vec<f32>,
    bed_n: Option<Vec<f32>>,
}

pub struct NativePasses {
    /// This substep's uniform (the host's), and its grid.
    params: Params,
    lat: Lattice,
    f: Fields,
    /// Slot to id, the particles sorted by cell each substep.
    order: Order,
    solver: NativeMgpcg,
    has_obstacle_faces: bool,
    /// Any solid cell, or a distance nearer than FAR (`AdvectIn::obstacles`).
    obstacles: bool,
    extrapolation_pairs: u32,
    flood: bool,
    /// What the substep measured, for `end`.
    overflow: u32,
    max_speed: f32,
    columns: Option<crate::frame::Columns>,
    /// Wall time per pass (ns, count), when profiling is on.
    timings: Option<BTreeMap<&'static str, (f64, u64)>>,
    /// The whitewater's particles (the slots in use) and each cell's
    /// emission count, when the scene has it on.
    whitewater: Option<(Vec<Diffuse>, Vec<u32>)>,
}

impl NativePasses {
    /// The fields of the slots `pos`/`vel` (the host's capacity) and the
    /// solids.
    pub(crate) fn new(host: &Host, solids: &SolidField, pos: &[Lane], vel: &[Lane]) -> Self {
        let (scene, params) = (host.scene(), host.params);
        let (nf, nc) = (params.face_count() as usize, params.cell_count() as usize);
        let face_open = solids.face_open();
        let f = Fields {
            pos: pos.to_vec(),
            vel: vel.to_vec(),
            sums: Sums::new(nf, nc),
            spare: Vec::new(),
            faces: vec![0.0; nf],
            faces_old: vec![0.0; nf],
            faces_tmp: vec![0.0; nf],
            valid: vec![0; nf],
            valid_tmp: vec![0; nf],
            solid_vel: vec![0.0; nf],
            solid: solids.closed().iter().map(|&s| s as u32).collect(),
            sink: solids.regions.sink.iter().map(|&s| s as u32).collect(),
            density_scale: solids.density_scale.clone(),
            sdf: solids.sdf.clone(),
            cell_type: vec![0; nc],
            rhs: vec![0.0; nc],
            pressure: vec![0.0; nc],
            ghost: vec![0.0; nc],
            psi: vec![0.0; nc],
            psi_target: vec![0.0; nc],
            bed_n: crate::sim::bed::is_rough(scene)
                .then(|| crate::sim::bed::roughness(scene, solids)),
            face_open,
        };
        let obstacles = any_obstacle(&f.solid, &f.sdf);
        let solver = NativeMgpcg::new(
            [params.dims[0], params.dims[1], params.dims[2]],
            &f.face_open,
        );
        NativePasses {
            params,
            lat: Lattice::new(params),
            order: Order::new(pos.len()),
            f,
            solver,
            has_obstacle_faces: solids.faces.any_closed_inside(&solids.grid),
            obstacles,
            extrapolation_pairs: extrapolation_pairs(scene.physics.cfl),
            flood: false,
            overflow: 0,
            max_speed: 0.0,
            columns: None,
            timings: None,
            whitewater: scene.whitewater.enabled.then(|| (Vec::new(), vec![0; nc])),
        }
    }

    /// Times the interval t0..t1 as `label` (when profiling).
    fn time_since(&mut self, label: &'static str, t0: Instant, t1: Instant) {
        if let Some(t) = self.timings.as_mut() {
            let e = t.entry(label).or_insert((0.0, 0));
            e.0 += (t1 - t0).as_secs_f64() * 1e9;
            e.1 += 1;
        }
    }

    fn time_pass(&mut self, label: &'static str, t0: Instant) {
        if let Some(t) = self.timings.as_mut() {
            let e = t.entry(label).or_insert((0.0, 0));
            e.0 += t0.elapsed().as_secs_f64() * 1e9;
            e.1 += 1;
        }
    }

    /// P2G scatter into the sums (`faces: false`: the cells only); returns
    /// the overflow flag.
    fn scatter(&mut self, lat: &Lattice, faces: bool) -> u32 {
        let f = &mut self.f;
        transfer::p2g_scatter(
            lat,
            &f.pos,
            &f.vel,
            self.obstacles.then_some(&f.solid[..]),
            &mut f.sums,
            &mut f.spare,
            faces,
        )
    }

    fn classify(&mut self, lat: &Lattice) -> (u32, u32) {
        let f = &mut self.f;
        let input = ClassifyIn {
            solid: &f.solid,
            count: &f.sums.count,
            rest_target: &f.psi_target,
            density_scale: &f.density_scale,
            face_open: &f.face_open,
        };
        cells::cells_classify(lat, &input, &mut f.sums.density, &mut f.cell_type)
    }

    fn ghost(&mut self, lat: &Lattice) {
        let f = &mut self.f;
        let view = Cells {
            lat,
            cell_type: &f.cell_type,
            density: &f.sums.density,
            density_scale: &f.density_scale,
        };
        cells::cells_ghost(lat, view, &f.face_open, &mut f.ghost);
    }

    /// faces_psi_gradient, then the advection (`gather`: with g2p_gather in
    /// front, at this FLIP ratio).
    fn psi_gradient_and_advect(&mut self, lat: &Lattice, gather: Option<f32>) -> f32 {
        let t0 = Instant::now();
        let f = &mut self.f;
        let view = Cells {
            lat,
            cell_type: &f.cell_type,
            density: &f.sums.density,
            density_scale: &f.density_scale,
        };
        density::faces_psi_gradient(lat, view, &f.psi, &f.face_open, &mut f.faces_tmp);
        self.time_pass("faces_psi_gradient", t0);
        let f = &mut self.f;
        let input = AdvectIn {
            faces: &f.faces,
            faces_old: &f.faces_old,
            sdf: &f.sdf,
            solid: &f.solid,
            sink: (!f.sink.is_empty()).then_some(&f.sink[..]),
            shift: &f.faces_tmp,
            gather,
            obstacles: self.obstacles,
            solid_vel: &f.solid_vel,
        };
        particles::particles_advect(lat, &input, &mut f.pos, &mut f.vel)
    }

    /// Extrapolation, then the solid condition on obstacles' closed faces.
    fn extrapolate_and_constrain(&mut self, lat: &Lattice) {
        let t0 = Instant::now();
        let f = &mut self.f;
        spans::faces_extrapolate(
            lat,
            &mut f.faces,
            &mut f.valid,
            &mut f.faces_tmp,
            &mut f.valid_tmp,
            self.extrapolation_pairs,
        );
        self.time_pass("faces_extrapolate", t0);
        if self.has_obstacle_faces {
            let t0 = Instant::now();
            let f = &mut self.f;
            faces::faces_constrain(
                lat,
                &f.faces,
                &f.face_open,
                &f.sdf,
                &f.solid_vel,
                &mut f.faces_tmp,
            );
            std::mem::swap(&mut f.faces, &mut f.faces_tmp);
            self.time_pass("faces_constrain", t0);
        }
    }

    /// Cell types, density sums (after classify) and face velocities, for
    /// tests that hold the two engines to each other.
    pub fn grids(&self) -> (&[u32], &[i32], &[f32]) {
        (&self.f.cell_type, &self.f.sums.density, &self.f.faces)
    }
}

impl Passes for NativePasses {
    fn begin(&mut self, params: &Params) -> Result<(), Error> {
        self.params = *params;
        self.lat = Lattice::new(*params);
        Ok(())
    }

    fn transfer(&mut self) -> Result<(), Error> {
        let lat = self.lat;
        let t0 = Instant::now();
        self.order.sort(&lat, &mut self.f.pos, &mut self.f.vel);
        self.time_pass("sort by cell", t0);
        let t0 = Instant::now();
        self.overflow = self.scatter(&lat, true);
        self.time_pass("p2g_scatter", t0);
        if self.flood {
            let t0 = Instant::now();
            let f = &self.f;
            self.columns = Some(flood::flood_columns(&lat, &f.pos, &f.vel, &f.sums.count));
            self.time_pass("flood_columns", t0);
        }
        let t0 = Instant::now();
        {
            let f = &mut self.f;
            transfer::p2g_normalize(&lat, &f.sums, &mut f.faces, &mut f.valid);
        }
        self.classify(&lat);
        self.ghost(&lat);
        {
            let f = &mut self.f;
            faces::boundary_enforce(&lat, &mut f.faces, &mut f.valid, &f.face_open);
        }
        self.time_pass("p2g_normalize+classify+ghost+boundary", t0);
        Ok(())
    }

    fn extrapolate(&mut self) -> Result<(), Error> {
        let lat = self.lat;
        self.extrapolate_and_constrain(&lat);
        Ok(())
    }

    fn forces(&mut self, density: bool) -> Result<(), Error> {
        let (lat, t0) = (&self.lat, Instant::now());
        let f = &mut self.f;
        f.faces_old.copy_from_slice(&f.faces);
        faces::forces_apply(lat, &mut f.faces);
        faces::boundary_enforce(lat, &mut f.faces, &mut f.valid, &f.face_open);
        if let Some(bed_n) = &f.bed_n {
            faces::bed_friction(
                lat,
                &f.cell_type,
                &f.sums.density,
                bed_n,
                &f.faces_old,
                &mut f.faces,
            );
        }
        if density {
            density::density_rhs(
                lat,
                &f.cell_type,
                &f.sums.density,
                &f.psi_target,
                &mut f.rhs,
            );
        }
        self.time_pass("forces+boundary+density_rhs", t0);
        Ok(())
    }

    fn density_solve(&mut self, tolerance: f64, max_iterations: u32) -> Result<SolveReport, Error> {
        let t0 = Instant::now();
        let f = &mut self.f;
        f.psi.fill(0.0);
        let report = self.solver.solve(
            &f.cell_type,
            &f.ghost,
            &f.rhs,
            &mut f.psi,
            tolerance,
            max_iterations,
        );
        self.time_pass("density solve (wall)", t0);
        Ok(report)
    }

    fn pressure_rhs(&mut self) -> Result<(), Error> {
        let t0 = Instant::now();
        let f = &mut self.f;
        pressure::pressure_rhs(
            &self.lat,
            &f.faces,
            &f.cell_type,
            &f.face_open,
            &f.solid_vel,
            &mut f.rhs,
        );
        self.time_pass("pressure_rhs", t0);
        Ok(())
    }

    fn pressure_solve(
        &mut self,
        tolerance: f64,
        max_iterations: u32,
    ) -> Result<SolveReport, Error> {
        let t0 = Instant::now();
        let f = &mut self.f;
        let report = self.solver.solve(
            &f.cell_type,
            &f.ghost,
            &f.rhs,
            &mut f.pressure,
            tolerance,
            max_iterations,
        );
        self.time_pass("pressure solve (wall)", t0);
        Ok(report)
    }

    fn pressure_apply(&mut self) -> Result<(), Error> {
        let (lat, t0) = (&self.lat, Instant::now());
        let f = &mut self.f;
        let view = Cells {
            lat,
            cell_type: &f.cell_type,
            density: &f.sums.density,
            density_scale: &f.density_scale,
        };
        pressure::pressure_apply(
            lat,
            view,
            &f.pressure,
            &f.face_open,
            &mut f.faces,
            &mut f.valid,
        );
        self.time_pass("pressure_apply", t0);
        Ok(())
    }

    fn advect(&mut self) -> Result<(), Error> {
        let (lat, t0) = (self.lat, Instant::now());
        self.max_speed = self.psi_gradient_and_advect(&lat, Some(self.params.flip_ratio));
        self.time_pass("g2p_gather+particles_advect", t0);
        Ok(())
    }

    fn whitewater(&mut self, w: &WhitewaterParams) -> Result<(), Error> {
        let (lat, t0) = (self.lat, Instant::now());
        let f = &self.f;
        let Some((list, counts)) = self.whitewater.as_mut() else {
            return Ok(());
        };
        let liquid = ww::Liquid {
            faces: &f.faces,
            density: &f.sums.density,
            cell_type: &f.cell_type,
            solid: &f.solid,
            sdf: &f.sdf,
            sink: (!f.sink.is_empty()).then_some(&f.sink[..]),
            solid_vel: &f.solid_vel,
            obstacles: self.obstacles,
        };
        list.truncate(w.count as usize);
        ww::whitewater_advance(&lat, w, &liquid, list);
        let t1 = Instant::now();
        let requested = ww::whitewater_potential(&lat, w, &liquid, counts);
        let t2 = Instant::now();
        ww::whitewater_emit(&lat, w, &liquid, counts, requested, list);
        self.time_since("whitewater_advance", t0, t1);
        self.time_since("whitewater_potential", t1, t2);
        self.time_pass("whitewater_emit", t2);
        Ok(())
    }

    fn end(&mut self) -> Result<StepEnd, Error> {
        Ok(StepEnd {
            max_speed: self.max_speed as f64,
            overflow: self.overflow,
            columns: self.columns.take(),
            diffuse: self.whitewater.as_ref().map_or(0, |w| w.0.len() as u32),
        })
    }

    fn relax_begin(&mut self, params: &Params) -> Result<(), Error> {
        self.begin(params)
    }

    fn relax_project(&mut self, tolerance: f64, max_iterations: u32) -> Result<(), Error> {
        let lat = self.lat;
        // (The shader's normalisation is skipped: the faces are cleared
        // before the advection reads them.)
        self.f.pressure.fill(0.0);
        self.scatter(&lat, false);
        self.classify(&lat);
        self.ghost(&lat);
        let f = &mut self.f;
        density::density_rhs(
            &lat,
            &f.cell_type,
            &f.sums.density,
            &f.psi_target,
            &mut f.rhs,
        );
        self.solver.solve(
            &f.cell_type,
            &f.ghost,
            &f.rhs,
            &mut f.pressure,
            tolerance,
            max_iterations,
        );
        f.psi.copy_from_slice(&f.pressure);
        f.faces.fill(0.0);
        f.faces_old.fill(0.0);
        self.psi_gradient_and_advect(&lat, None);
        Ok(())
    }

    fn relax_steps(&mut self, steps: u32) -> Result<(), Error> {
        let lat = self.lat;
        let mut error = Vec::new();
        for _ in 0..steps {
            self.scatter(&lat, false);
            self.classify(&lat);
            let f = &mut self.f;
            let input = RelaxIn {
                density: &f.sums.density,
                rest_target: &f.psi_target,
                solid: &f.solid,
                density_scale: &f.density_scale,
                sdf: &f.sdf,
                obstacles: self.obstacles,
            };
            particles::particles_relax(&lat, &input, &mut error, &mut f.pos);
        }
        Ok(())
    }

    fn relax_end(&mut self, params: &Params) -> Result<(), Error> {
        self.f.pressure.fill(0.0);
        self.f.psi.fill(0.0);
        self.begin(params)
    }

    /// Slots past the live count keep their own id (`Order`); below it the
    /// ids are mapped to the slots they were sorted into.
    fn write_particles(&mut self, at: u32, pos: &[Lane], vel: &[Lane]) -> Result<(), Error> {
        let live = self.params.dims[3] as usize;
        let slots = (at as usize) < live;
        let by_id = if slots {
            self.order.slots_by_id(live)
        } else {
            Vec::new()
        };
        for (j, (p, v)) in pos.iter().zip(vel).enumerate() {
            let id = at as usize + j;
            let s = if id < live && slots {
                by_id[id] as usize
            } else {
                id
            };
            self.f.pos[s] = *p;
            self.f.vel[s] = *v;
        }
        Ok(())
    }

    fn read_particles(&self, n: u32) -> Result<(Vec<Lane>, Vec<Lane>), Error> {
        let slots = self.order.slots_by_id(n as usize);
        Ok((
            slots.iter().map(|&s| self.f.pos[s as usize]).collect(),
            slots.iter().map(|&s| self.f.vel[s as usize]).collect(),
        ))
    }

    fn read_pressure(&self) -> Result<Vec<f32>, Error> {
        Ok(self.f.pressure.clone())
    }

    fn read_face_velocities(&self) -> Result<Vec<f32>, Error> {
        Ok(self.f.faces.clone())
    }

    fn read_whitewater(&self, n: u32) -> Result<Vec<Diffuse>, Error> {
        Ok(self
            .whitewater
            .as_ref()
            .map_or_else(Vec::new, |w| w.0[..(n as usize).min(w.0.len())].to_vec()))
    }

    fn write_whitewater(&mut self, d: &[Diffuse]) -> Result<(), Error> {
        if let Some(w) = self.whitewater.as_mut() {
            w.0.clear();
            w.0.extend_from_slice(d);
        }
        Ok(())
    }

    fn read_cell_types(&self) -> Result<Vec<u32>, Error> {
        Ok(self.f.cell_type.clone())
    }

    fn write_pressure(&mut self, pressure: &[f32]) -> Result<(), Error> {
        self.f.pressure.copy_from_slice(pressure);
        Ok(())
    }

    fn write_rest_target(&mut self, target: &[f32]) -> Result<(), Error> {
        self.f.psi_target.copy_from_slice(target);
        Ok(())
    }

    fn apply_solids(&mut self, r: &SolidUpdate) {
        self.f.solid.clone_from(&r.solid);
        self.f.sdf.clone_from(&r.sdf);
        self.f.face_open.clone_from(&r.face_open);
        self.f.density_scale.clone_from(&r.density_scale);
        self.f.solid_vel.clone_from(&r.velocity);
        self.has_obstacle_faces = r.obstacle_faces;
        self.obstacles = any_obstacle(&self.f.solid, &self.f.sdf);
        let d = self.params.dims;
        self.solver = NativeMgpcg::new([d[0], d[1], d[2]], &self.f.face_open);
    }

    fn read_fields(&mut self, n: u32) -> Result<PhaseFields, Error> {
        let (positions, velocities) = self.read_particles(n)?;
        let f = &self.f;
        Ok(PhaseFields {
            positions,
            velocities,
            faces: f.faces.clone(),
            faces_old: f.faces_old.clone(),
            valid: f.valid.clone(),
            cell_type: f.cell_type.clone(),
            density: f.sums.density.clone(),
            count: f.sums.count.clone(),
            ghost: f.ghost.clone(),
            rhs: f.rhs.clone(),
            pressure: f.pressure.clone(),
            psi: f.psi.clone(),
        })
    }

    /// The particles go into slots 0.. in id order (the sort starts over).
    fn write_fields(&mut self, fields: &PhaseFields) -> Result<(), Error> {
        self.order = Order::new(self.f.pos.len());
        self.write_particles(0, &fields.positions, &fields.velocities)?;
        let f = &mut self.f;
        f.faces.copy_from_slice(&fields.faces);
        f.faces_old.copy_from_slice(&fields.faces_old);
        f.valid.copy_from_slice(&fields.valid);
        f.cell_type.copy_from_slice(&fields.cell_type);
        f.sums.density.copy_from_slice(&fields.density);
        f.sums.count.copy_from_slice(&fields.count);
        f.ghost.copy_from_slice(&fields.ghost);
        f.rhs.copy_from_slice(&fields.rhs);
        f.pressure.copy_from_slice(&fields.pressure);
        f.psi.copy_from_slice(&fields.psi);
        Ok(())
    }

    fn enable_profiling(&mut self) {
        self.timings = Some(BTreeMap::new());
    }

    fn enable_flood_columns(&mut self) {
        self.flood = true;
    }

    fn pass_totals(&self) -> Option<&BTreeMap<&'static str, (f64, u64)>> {
        self.timings.as_ref()
    }

    fn is_native(&self) -> bool {
        true
    }
}
