//! GPU FLIP fluid engine. The pipeline, in module order:
//! scene -> collision -> sim (GPU passes) -> cache -> mesh -> inspect / flood,
//! with `bake` driving it. Layers only point down (tests/architecture.rs):
//! `scene`, `grid` and `frame` depend on nothing of ours, `error` only on `scene`;
//! `metrics` and `plot` serve the tools above. The command line is not here: it
//! is the binary's (`src/cli`).

pub mod bake;
pub mod budget;
pub mod cache;
pub mod collision;
pub mod coupled;
pub mod ensemble;
pub mod error;
pub mod fault;
pub mod flood;
pub mod frame;
pub mod gpu;
pub mod grid;
pub mod inspect;
pub mod mesh;
pub mod metrics;
pub mod plot;
pub mod scene;
pub mod shallow;
pub mod sim;

pub use error::{Error, Result};
