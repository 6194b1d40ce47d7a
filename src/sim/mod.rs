//! The FLIP simulation: on the GPU, state (buffers), kernels (pipelines) and
//! the world that records the passes of a step in order; the same passes in
//! native code (`native`); the engine that picks one.

pub mod engine;
pub mod kernels;
pub mod native;
pub mod params;
pub mod pressure;
pub mod seed;
pub mod sources;
pub mod state;
pub mod timestep;
pub mod world;

pub use engine::Engine;
pub use native::NativeWorld;
pub use world::{ColumnSample, FlipWorld, Snapshot, StepStats, Tally};
