//! GPU FLIP fluid engine. The pipeline, in module order:
//! scene -> collision -> sim (GPU passes) -> cache -> mesh -> inspect / flood.

pub mod bake;
pub mod budget;
pub mod cache;
pub mod cli;
pub mod collision;
pub mod error;
pub mod flood;
pub mod gpu;
pub mod grid;
pub mod inspect;
pub mod mesh;
pub mod metrics;
pub mod scene;
pub mod sim;

pub use error::{Error, Result};
