//! The pressure projection's linear solve. The right-hand side is built by
//! `kernels::single::pressure_rhs` (and `density_rhs`); a solver then brings `state.pressure` to A q = b. Jacobi is
//! the seed's method; CG is the unpreconditioned baseline; MGPCG (CG with a
//! multigrid V-cycle preconditioner) is the default, converging in a number
//! of iterations that does not grow with the resolution (docs/pressure.md).

mod cg;
mod jacobi;
mod mgpcg;
mod multigrid;
mod native;
mod reduce;

pub use cg::CgSolver;
pub use jacobi::JacobiSolver;
pub use multigrid::level_dims;
pub use native::NativeMgpcg;

use super::params::Params;
use super::state::SimState;
use crate::error::GpuError;
use crate::scene::Solver;

/// Cells `[first, count]` of a grid of `dims` that the solver kernels work on
/// (`Params::solver_cells`): the z-slab from the lowest to the highest layer of
/// `layers` (inclusive; `None`: no fluid cell), widened by two layers each
/// side, because the multigrid's restriction reads the residual two fine
/// layers beyond a fluid coarse cell. Cells are stored z-slowest, so a slab
/// is one contiguous range: the dispatches shrink with no index remapping.
/// Measured (docs/performance.md): the dam-break column fills half the
/// domain's height at first.
pub fn slab(dims: [u32; 3], layers: Option<(u32, u32)>) -> [u32; 2] {
    let plane = dims[0] * dims[1];
    match layers {
        None => [0, 0],
        Some((lo, hi)) => {
            let lo = lo.saturating_sub(2).min(dims[2]);
            let hi = (hi + 3).min(dims[2]).max(lo);
            [lo * plane, (hi - lo) * plane]
        }
    }
}

/// What a solve achieved, reported per step in the manifest.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SolveReport {
    pub iterations: u32,
    /// max |b - A q| / max |b| (0 when b = 0).
    pub residual: f64,
}

/// The solver a scene asked for (`pressure.solver`).
pub enum PressureSolver {
    Jacobi(JacobiSolver),
    Cg(CgSolver),
    Mgpcg(CgSolver),
}

impl PressureSolver {
    pub fn new(
        device: &wgpu::Device,
        params: &Params,
        s: &SimState,
        kind: Solver,
    ) -> PressureSolver {
        match kind {
            Solver::Jacobi => PressureSolver::Jacobi(JacobiSolver::new(device, s)),
            Solver::Cg => PressureSolver::Cg(CgSolver::new(device, params, s, false)),
            Solver::Mgpcg => PressureSolver::Mgpcg(CgSolver::new(device, params, s, true)),
        }
    }

    /// Restricts the solver kernels to the slab of `layers` (see [`slab`]);
    /// the caller writes the same slab into the state's `Params::solver_cells`.
    /// Until called, solves run over the whole grid.
    pub fn set_layers(&self, queue: &wgpu::Queue, layers: Option<(u32, u32)>) {
        match self {
            PressureSolver::Jacobi(_) => {}
            PressureSolver::Cg(c) | PressureSolver::Mgpcg(c) => c.set_layers(queue, layers),
        }
    }

    /// Brings `s.pressure` (the warm start) to A q = `s.rhs`. Needs the
    /// `reduce` buffer's MAX_RHS slot to hold max|b| (pressure_rhs.wgsl sets it).
    pub fn solve(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        s: &SimState,
        tolerance: f64,
        max_iterations: u32,
    ) -> Result<SolveReport, GpuError> {
        match self {
            PressureSolver::Jacobi(j) => j.solve(device, queue, s, tolerance, max_iterations),
            PressureSolver::Cg(c) | PressureSolver::Mgpcg(c) => {
                c.solve(device, queue, s, tolerance, max_iterations)
            }
        }
    }
}
