//! The FLIP simulation on the GPU: state (buffers), kernels (pipelines) and
//! the world that records the passes of a step in order.

pub mod kernels;
pub mod params;
pub mod pressure;
pub mod seed;
pub mod sources;
pub mod state;
pub mod timestep;
pub mod world;

pub use world::{ColumnSample, FlipWorld, StepStats, Tally};
