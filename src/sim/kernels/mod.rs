//! One type per GPU pass, each pairing with `shaders/<name>.wgsl`: it owns its
//! pipeline, layout and (built once) bind groups, and records its dispatch.

mod advect;
mod boundary;
mod classify;
mod extrapolate;
mod flood;
mod forces;
mod g2p;
mod p2g;
mod pressure_apply;

pub use advect::{FacesPsiGradient, ParticlesAdvect};
pub use boundary::BoundaryEnforce;
pub use classify::{CellsClassify, CellsGhost};
pub use extrapolate::FacesExtrapolate;
pub use flood::FloodColumns;
pub use forces::ForcesApply;
pub use g2p::G2pGather;
pub use p2g::{P2gNormalize, P2gScatter};
pub use pressure_apply::PressureApply;
