//! GPU FLIP fluid engine. The pipeline, in module order:
//! scene -> collision -> sim (GPU passes) -> cache -> mesh -> inspect / flood.

pub mod cache;
pub mod cli;
pub mod collision;
pub mod error;
pub mod grid;
pub mod mesh;
pub mod scene;

pub use error::{Error, Result};
