//! The pressure projection's linear solve. The right-hand side is built by
//! `PressureRhs`; a solver then brings `state.pressure` to A q = b. Jacobi is
//! the seed's method; faster solvers plug in beside it.

mod jacobi;
mod rhs;

pub use jacobi::JacobiSolver;
pub use rhs::PressureRhs;

/// What a solve achieved, reported per step in the manifest.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SolveReport {
    pub iterations: u32,
    /// max |b - A q| / max |b| (0 when b = 0).
    pub residual: f64,
}
