//! The FLIP simulation. One substep (`substep`), written once over the
//! phases both engines implement, over the passes of `passes` (one folder
//! per group: its WGSL, its GPU binding, its native rule): the kernels on
//! an adapter (`wgsl`: state and the encoders they are recorded into) and
//! the same passes in native code on the pool (`native`). `world` puts the host's bookkeeping
//! (`host`) and an engine's passes together; `engine` picks the engine;
//! `contract` holds the constants both sides read.

pub mod bed;
pub mod contract;
pub mod engine;
pub(crate) mod host;
pub mod native;
pub mod params;
pub mod passes;
pub mod seed;
pub mod shaders;
pub mod sources;
pub mod state;
pub mod substep;
pub mod timestep;
pub mod wgsl;
pub mod whitewater;
pub mod world;

pub use engine::{open_adapter, Device, Engine};
pub use passes::pressure;
pub use substep::{ColumnSample, Passes, PhaseFields, Snapshot, StepStats, Tally};
pub use world::{FlipWorld, NativeWorld, World};
