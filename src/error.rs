//! Errors of each pipeline stage, combined into [`Error`] with `#[from]`.
//! The library returns these; the CLI adds context with `anyhow` and maps
//! them to exit code 1. `SceneError` lives beside the scene (re-exported
//! here) so that `scene` depends on nothing of ours.

use std::path::PathBuf;

/// Beside the scene it describes (the scene depends on nothing of ours).
pub use crate::scene::SceneError;

/// An STL obstacle that cannot be loaded or voxelised.
#[derive(Debug, thiserror::Error)]
pub enum StlError {
    #[error("cannot read STL file {path}: {source}")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("STL file {path}: {message}")]
    Invalid { path: PathBuf, message: String },
}

/// A terrain raster (DEM) that cannot be read or used; names the file and
/// the header field, line or scene field at fault.
#[derive(Debug, thiserror::Error)]
pub enum DemError {
    #[error("cannot read DEM file {path}: {source}")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("DEM file {path}: {field}: {message}")]
    Invalid {
        path: PathBuf,
        field: String,
        message: String,
    },
}

impl DemError {
    pub fn invalid(
        path: &std::path::Path,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        DemError::Invalid {
            path: path.to_owned(),
            field: field.into(),
            message: message.into(),
        }
    }
}

/// A cache folder or file that cannot be written or read back.
#[derive(Debug, thiserror::Error)]
pub enum CacheError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: {message}")]
    Format { path: PathBuf, message: String },
    #[error("{path}: {message}")]
    Refused { path: PathBuf, message: String },
}

impl CacheError {
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        CacheError::Io {
            path: path.into(),
            source,
        }
    }
    pub fn format(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        CacheError::Format {
            path: path.into(),
            message: message.into(),
        }
    }
}

/// GPU set-up or simulation failures.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error(
        "no GPU adapter found ({0}).\n  On a machine without a GPU install Mesa's software Vulkan driver:\n    sudo apt-get install mesa-vulkan-drivers libvulkan1   (Debian/Ubuntu)\n  On a machine with a GPU, install its vendor's Vulkan (or Metal/DX12) driver.\n  WGPU_BACKEND=vulkan|gl|metal|dx12 picks a backend."
    )]
    NoAdapter(#[source] wgpu::RequestAdapterError),
    #[error("cannot create the GPU device on {adapter}: {source}")]
    RequestDevice {
        adapter: String,
        #[source]
        source: wgpu::RequestDeviceError,
    },
    /// A device-side state that does not match what the caller holds.
    #[error("GPU state on {adapter}: {message}")]
    Device { adapter: String, message: String },
    #[error("scene needs {needed} on the GPU but the adapter allows {limit} ({what}); try a larger domain.cell_size (memory grows as 1/cell_size^3)")]
    TooLarge {
        what: String,
        needed: String,
        limit: String,
    },
    /// Refused before any allocation (see `budget`).
    #[error("scene does not fit the GPU: its {what} need {needed} in one buffer but the adapter allows {limit} (all buffers: {total}); {suggestion}")]
    OverBudget {
        what: String,
        needed: String,
        limit: String,
        total: String,
        suggestion: String,
    },
    #[error("GPU readback failed: {0}")]
    Readback(#[source] Box<dyn std::error::Error + Send + Sync>),
}

/// The simulation itself failing (not the GPU under it), on either engine.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error("simulation blew up at frame {frame}, t = {time:.4} s: {cause}")]
    BlowUp {
        frame: u32,
        time: f64,
        cause: String,
    },
    /// More particle slots than the engine can address.
    #[error("scene needs {needed} but the engine holds at most {limit} ({what})")]
    TooLarge {
        what: String,
        needed: String,
        limit: String,
    },
    /// Refused before any allocation (`budget::check_host`): the native
    /// engine's fields would not fit this machine's available memory.
    #[error("scene does not fit this machine's memory: the native engine needs about {needed} but {available} is available; {suggestion}")]
    OverMemory {
        needed: String,
        available: String,
        suggestion: String,
    },
    /// A snapshot (checkpoint) that does not match the scene's grid.
    #[error("snapshot does not match the scene: {0}")]
    Snapshot(String),
}

/// An ensemble (`flip ensemble`) that cannot be planned or reduced.
#[derive(Debug, thiserror::Error)]
pub enum EnsembleError {
    #[error("cannot read {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The spec file, its field and what is wrong with it.
    #[error("ensemble spec {path}: {field}: {message}")]
    Spec {
        path: PathBuf,
        field: String,
        message: String,
    },
    /// A member's scene that the scene format refuses, with the member's
    /// parameters (the draw that made it).
    #[error("member {member} ({parameters}): {source}")]
    Member {
        member: usize,
        parameters: String,
        #[source]
        source: SceneError,
    },
    /// Members whose rasters cannot be reduced together.
    #[error("{path}: {message}")]
    Raster { path: PathBuf, message: String },
    #[error(transparent)]
    Cache(#[from] CacheError),
}

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Scene(#[from] SceneError),
    #[error(transparent)]
    Stl(#[from] StlError),
    #[error(transparent)]
    Dem(#[from] DemError),
    #[error(transparent)]
    Cache(#[from] CacheError),
    #[error(transparent)]
    Gpu(#[from] GpuError),
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error(transparent)]
    Ensemble(#[from] EnsembleError),
    #[error("interrupted")]
    Interrupted,
    /// Meshing settings out of range; `field` is relative to the `mesh` section.
    #[error("mesh.{field}: {message}")]
    MeshSettings { field: String, message: String },
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
