//! Memory budget: what a scene will allocate, worked out from the scene
//! alone (before seeding a single particle or creating a buffer), checked
//! against the adapter's limits (WGSL engine) or this machine's available
//! memory (native engine). A scene that cannot fit is refused with the
//! estimate, the limit and a cell size that would fit, instead of failing
//! inside wgpu or exhausting host memory while seeding.

use crate::collision::regions::Regions;
use crate::error::{GpuError, SimError};
use crate::scene::{Aabb, Scene};
use crate::sim::params::face_counts;
use crate::sim::passes::whitewater::DIFFUSE_BYTES;
use crate::sim::state::estimate_bytes;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Upper bound on seeded particles (exact for disjoint blocks without
    /// obstacles: seeding skips overlaps and solid cells).
    pub particles: u64,
    pub cells: u64,
    pub faces: u64,
    /// Every buffer of the simulation state together.
    pub total_bytes: u64,
    /// The largest single buffer (one binding), and what it holds.
    pub largest_bytes: u64,
    pub largest: &'static str,
}

/// Particles the seeding lattice puts in the scene's fluid blocks, counted
/// the way `sim::seed` walks them. A block given as an STL mesh counts as
/// the whole domain (an upper bound: the mesh is not read here).
pub fn particle_bound(scene: &Scene) -> u64 {
    particle_bound_with(scene, None)
}

/// [`particle_bound`] with the scene's resolved regions (`SolidField::
/// regions`, same cell size): a mesh block counts its samples inside the
/// mesh instead of the whole domain, so a small mesh liquid in a large
/// domain is not refused for the domain's size.
pub fn particle_bound_with(scene: &Scene, regions: Option<&Regions>) -> u64 {
    let d = &scene.domain;
    scene
        .fluid
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let samples = regions
                .filter(|_| f.aabb.is_none())
                .and_then(|r| r.fluid.get(i)?.as_ref());
            if let Some(m) = samples {
                return m.count() as u64;
            }
            lattice_points(scene, &f.bounds(d).unwrap_or_else(|| d.aabb()))
        })
        .sum()
}

/// Sub-cell centres of the scene's seeding lattice that `b` holds (world
/// coordinates), as `sim::seed` walks a box block.
fn lattice_points(scene: &Scene, b: &Aabb) -> u64 {
    let d = &scene.domain;
    let dims = d.grid();
    let (per_axis, s) = (sub_per_axis(scene), sample_size(scene));
    (0..3)
        .map(|a| {
            let lo = (((b.min[a] - d.min[a]) / s - 0.5).ceil()).max(0.0);
            let hi =
                (((b.max[a] - d.min[a]) / s - 0.5).floor()).min(dims[a] as f64 * per_axis - 1.0);
            (hi - lo + 1.0).max(0.0) as u64
        })
        .product::<u64>()
}

fn sub_per_axis(scene: &Scene) -> f64 {
    (scene.physics.particles_per_cell as f64)
        .cbrt()
        .round()
        .max(1.0)
}

/// The seeding lattice's spacing (a sub-cell's side).
fn sample_size(scene: &Scene) -> f64 {
    scene.domain.cell_size / sub_per_axis(scene)
}

/// A mesh liquid as the budget knows it once its samples are resolved: the
/// volume they seed and the box they span (world coordinates, within the
/// domain), enough to count it again at another cell size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshLiquid {
    pub volume: f64,
    pub bounds: Aabb,
}

/// Allowance on a mesh liquid's volume when it is counted at another cell
/// size: how many samples fall inside a surface depends on where the
/// lattice cuts it (a few per cent at coarse cells).
const RESAMPLE_MARGIN: f64 = 1.05;

/// Per fluid block, its mesh as resolved in `regions` (`None`: a box, or a
/// mesh not resolved). `regions` is on the scene's own lattice.
pub fn mesh_liquids(scene: &Scene, regions: Option<&Regions>) -> Vec<Option<MeshLiquid>> {
    let (d, s) = (&scene.domain, sample_size(scene));
    scene
        .fluid
        .iter()
        .enumerate()
        .map(|(i, f)| {
            if f.bounds(d).is_some() {
                return None;
            }
            let m = regions?.fluid.get(i)?.as_ref()?;
            Some(MeshLiquid {
                volume: m.count() as f64 * s.powi(3),
                bounds: Aabb {
                    min: [0, 1, 2].map(|a| d.min[a] + m.lo[a] as f64 * s),
                    max: [0, 1, 2].map(|a| d.min[a] + (m.lo[a] + m.dims[a] as i64) as f64 * s),
                },
            })
        })
        .collect()
}

/// [`particle_bound`] of `scene` at its cell size, which may differ from
/// the one `meshes` were resolved at: a resolved mesh counts the particles
/// its seeded volume holds at this cell size (with [`RESAMPLE_MARGIN`]),
/// at most the lattice points of its bounding box; a mesh not resolved
/// counts the whole domain.
pub fn particle_bound_resampled(scene: &Scene, meshes: &[Option<MeshLiquid>]) -> u64 {
    let (d, s) = (&scene.domain, sample_size(scene));
    scene
        .fluid
        .iter()
        .enumerate()
        .map(
            |(i, f)| match (&f.bounds(d), meshes.get(i).copied().flatten()) {
                (Some(b), _) => lattice_points(scene, b),
                (None, Some(m)) => {
                    let by_volume = (RESAMPLE_MARGIN * m.volume / s.powi(3)).ceil() as u64;
                    by_volume.min(lattice_points(scene, &m.bounds))
                }
                (None, None) => lattice_points(scene, &d.aabb()),
            },
        )
        .sum()
}

pub fn estimate(scene: &Scene) -> Estimate {
    estimate_with(scene, None)
}

/// [`estimate`] with the scene's resolved regions ([`particle_bound_with`]).
pub fn estimate_with(scene: &Scene, regions: Option<&Regions>) -> Estimate {
    estimate_of(scene, particle_bound_with(scene, regions))
}

/// The estimate for `seeded` particles in the fluid blocks (plus the
/// sources' hydrograph volume).
fn estimate_of(scene: &Scene, seeded: u64) -> Estimate {
    let dims = scene.domain.grid();
    let cells = dims.iter().map(|&n| n as u64).product();
    let faces = face_counts(dims).iter().map(|&n| n as u64).sum();
    let particles = seeded + scene.source_particle_bound();
    let (mut largest_bytes, mut largest) = if particles * 16 >= faces * 4 {
        (particles * 16, "particle positions")
    } else {
        (faces * 4, "face velocities")
    };
    // The whitewater's slots (48 bytes each, `passes::whitewater::Diffuse`)
    // and its per-cell counts.
    let mut whitewater = 0;
    if scene.whitewater.enabled {
        let slots = scene.whitewater.max_particles as u64 * DIFFUSE_BYTES;
        whitewater = slots + cells * 4 + 64;
        if slots > largest_bytes {
            (largest_bytes, largest) = (slots, "whitewater particles");
        }
    }
    Estimate {
        particles,
        cells,
        faces,
        total_bytes: estimate_bytes(cells, faces, particles) + whitewater,
        largest_bytes,
        largest,
    }
}

fn mib(b: u64) -> String {
    format!("{:.1} MiB", b as f64 / 1048576.0)
}

impl Estimate {
    /// The largest buffer the adapter takes: one storage binding and one
    /// buffer at most.
    pub fn buffer_limit(limits: &wgpu::Limits) -> u64 {
        limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size)
    }

    pub fn fits(&self, limits: &wgpu::Limits) -> bool {
        self.largest_bytes <= Self::buffer_limit(limits) && self.particles <= u32::MAX as u64
    }

    /// One line for `--stats`.
    pub fn describe(&self, limits: &wgpu::Limits) -> String {
        format!(
            "GPU memory estimate {} for {} particles and {} cells; largest buffer {} ({}) of {} allowed",
            mib(self.total_bytes),
            self.particles,
            self.cells,
            mib(self.largest_bytes),
            self.largest,
            mib(Self::buffer_limit(limits))
        )
    }
}

/// The smallest cell size above the scene's that divides the domain into
/// whole cells and fits the limits, a mesh liquid counted as the whole
/// domain ([`suggest_cell_size_with`] counts its seeded volume).
pub fn suggest_cell_size(scene: &Scene, limits: &wgpu::Limits) -> Option<f64> {
    suggest_cell_size_with(scene, limits, None)
}

/// [`suggest_cell_size`] with the scene's resolved regions: a mesh liquid
/// counts the particles its seeded volume holds at each cell size tried
/// ([`particle_bound_resampled`]), not the whole domain.
pub fn suggest_cell_size_with(
    scene: &Scene,
    limits: &wgpu::Limits,
    regions: Option<&Regions>,
) -> Option<f64> {
    suggest_cell_size_where(scene, &mesh_liquids(scene, regions), |e| e.fits(limits))
}

/// The smallest cell size above the scene's that divides the domain into
/// whole cells and whose estimate (`meshes` resampled at it) `fits`.
fn suggest_cell_size_where(
    scene: &Scene,
    meshes: &[Option<MeshLiquid>],
    fits: impl Fn(&Estimate) -> bool,
) -> Option<f64> {
    let d = &scene.domain;
    let size = d.aabb().size();
    let nx = d.grid()[0];
    (2..nx).rev().find_map(|n| {
        let h = size[0] / n as f64;
        let whole = (0..3).all(|a| {
            let c = size[a] / h;
            (c - c.round()).abs() <= 1e-3 && c.round() >= 2.0
        });
        if !whole {
            return None;
        }
        let mut s = scene.clone();
        s.domain.cell_size = h;
        fits(&estimate_of(&s, particle_bound_resampled(&s, meshes))).then_some(h)
    })
}

/// Refuses a scene whose buffers the adapter cannot hold.
pub fn check(scene: &Scene, limits: &wgpu::Limits) -> Result<Estimate, GpuError> {
    check_with(scene, limits, None)
}

/// [`check`] with the scene's resolved regions ([`particle_bound_with`]);
/// the suggested cell size counts a mesh liquid's seeded volume
/// ([`suggest_cell_size_with`]).
pub fn check_with(
    scene: &Scene,
    limits: &wgpu::Limits,
    regions: Option<&Regions>,
) -> Result<Estimate, GpuError> {
    let e = estimate_with(scene, regions);
    if e.fits(limits) {
        return Ok(e);
    }
    let suggestion = match suggest_cell_size_with(scene, limits, regions) {
        Some(h) => format!("domain.cell_size = {h} (now {}) would fit", scene.domain.cell_size),
        None => "no cell size dividing this domain fits; shrink the fluid blocks or lower physics.particles_per_cell".into(),
    };
    let limit = Estimate::buffer_limit(limits);
    Err(GpuError::OverBudget {
        what: format!("{}, {} particles", e.largest, e.particles),
        needed: mib(e.largest_bytes),
        limit: mib(limit),
        total: mib(e.total_bytes),
        suggestion,
    })
}

/// Bytes the native engine holds beyond the state both engines share:
/// each extra worker thread's P2G sums (two i32 per face, an i32 and a u32
/// per cell, `sim::native::transfer::Sums`).
pub fn native_extra_bytes(e: &Estimate, threads: usize) -> u64 {
    threads.saturating_sub(1) as u64 * (e.faces * 8 + e.cells * 8)
}

/// This machine's available memory (Linux `MemAvailable`), bytes; `None`
/// where it cannot be read (the check is then skipped).
pub fn available_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Refuses a scene whose native engine would not fit in `available` bytes
/// of host memory (`available_memory()`; no check when it is unknown),
/// with `threads` worker threads. The WGSL engine's buffer limits do not
/// apply: the native engine allocates no GPU buffer.
pub fn check_host(
    scene: &Scene,
    regions: Option<&Regions>,
    available: Option<u64>,
    threads: usize,
) -> Result<Estimate, SimError> {
    let e = estimate_with(scene, regions);
    if e.particles > u32::MAX as u64 {
        return Err(SimError::TooLarge {
            what: "particles (seeded plus the sources' hydrograph volume)".into(),
            needed: format!("{} particles", e.particles),
            limit: format!("{} slots", u32::MAX),
        });
    }
    let Some(available) = available else {
        return Ok(e);
    };
    let needed = |e: &Estimate| e.total_bytes + native_extra_bytes(e, threads);
    if needed(&e) <= available {
        return Ok(e);
    }
    let meshes = mesh_liquids(scene, regions);
    let suggestion = match suggest_cell_size_where(scene, &meshes, |e| needed(e) <= available) {
        Some(h) => format!("domain.cell_size = {h} (now {}) would fit", scene.domain.cell_size),
        None => "no cell size dividing this domain fits; shrink the fluid blocks or lower physics.particles_per_cell".into(),
    };
    Err(SimError::OverMemory {
        needed: mib(needed(&e)),
        available: mib(available),
        suggestion,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn scene(h: f64, ppc: u32) -> Scene {
        let text = format!(
            r#"{{"domain":{{"min":[0,0,0],"max":[2,1,1],"cell_size":{h}}},
                "fluid":[{{"box":{{"min":[0,0,0],"max":[0.5,1,0.5]}}}}],"physics":{{"particles_per_cell":{ppc}}}}}"#
        );
        Scene::parse(&text, Path::new("t.json")).unwrap()
    }

    #[test]
    fn the_whitewater_counts_its_slots_and_cells() {
        let off = estimate(&scene(0.0625, 8));
        let mut s = scene(0.0625, 8);
        s.whitewater.enabled = true;
        s.whitewater.max_particles = 2_000_000;
        let on = estimate(&s);
        assert_eq!(
            on.total_bytes - off.total_bytes,
            2_000_000 * 48 + off.cells * 4 + 64
        );
        // 96 MB of slots is the largest buffer here.
        assert_eq!(on.largest, "whitewater particles");
        assert_eq!(on.largest_bytes, 96_000_000);
    }

    fn lavapipe() -> wgpu::Limits {
        wgpu::Limits {
            max_storage_buffer_binding_size: 128 << 20,
            max_buffer_size: (2 << 30) - 1,
            ..wgpu::Limits::downlevel_defaults()
        }
    }

    #[test]
    fn particle_bound_matches_the_seeding_lattice() {
        // 0.5 x 1 x 0.5 m at h = 0.125: 4 x 8 x 4 cells of 8 particles.
        let s = scene(0.125, 8);
        assert_eq!(particle_bound(&s), 4 * 8 * 4 * 8);
        let solids = crate::collision::build(&s, Path::new(".")).unwrap();
        assert_eq!(
            crate::sim::seed::seed_particles(&s, &solids, true)
                .positions
                .len() as u64,
            particle_bound(&s)
        );
    }

    #[test]
    fn a_mesh_liquid_counts_its_samples_once_they_are_resolved() {
        let t = tempfile::tempdir().unwrap();
        let (a, b, c, d) = (
            [0.1, 0.1, 0.1],
            [0.9, 0.1, 0.1],
            [0.1, 0.9, 0.1],
            [0.1, 0.1, 0.9],
        );
        let tetra = [[a, c, b], [a, b, d], [a, d, c], [b, c, d]];
        let stl = crate::collision::stl::to_binary_stl(&tetra);
        std::fs::write(t.path().join("w.stl"), stl).unwrap();
        let s = Scene::parse(
            r#"{"domain":{"min":[0,0,0],"max":[1,1,1],"cell_size":0.125},
                "fluid":[{"stl":"w.stl"}]}"#,
            Path::new("s.json"),
        )
        .unwrap();
        let solids = crate::collision::build(&s, t.path()).unwrap();
        let seeded = crate::sim::seed::seed_particles(&s, &solids, true)
            .positions
            .len() as u64;
        let bound = particle_bound_with(&s, Some(&solids.regions));
        assert_eq!(
            particle_bound(&s),
            8 * 8 * 8 * 8,
            "unresolved: the whole domain"
        );
        assert!(seeded > 0 && seeded <= bound && bound < particle_bound(&s) / 4);
    }

    /// The 12 triangles of an axis-aligned box, outward.
    fn cuboid(lo: [f64; 3], hi: [f64; 3]) -> Vec<crate::collision::stl::Triangle> {
        let p = |i: usize| [0, 1, 2].map(|a| if (i >> a) & 1 == 1 { hi[a] } else { lo[a] });
        // Each face as a quad of corner indices, counter-clockwise seen from outside.
        let quads = [
            [0, 2, 3, 1], // z min
            [4, 5, 7, 6], // z max
            [0, 1, 5, 4], // y min
            [2, 6, 7, 3], // y max
            [0, 4, 6, 2], // x min
            [1, 3, 7, 5], // x max
        ];
        quads
            .iter()
            .flat_map(|q| [[p(q[0]), p(q[1]), p(q[2])], [p(q[0]), p(q[2]), p(q[3])]])
            .collect()
    }

    #[test]
    fn the_suggestion_counts_a_mesh_liquid_by_its_seeded_volume() {
        // A 1 x 1 x 0.5 m mesh of water in a 2 x 1 x 1 m domain at h = 1/32:
        // 131,072 particles (2 MiB of positions) against a 1 MiB buffer.
        let t = tempfile::tempdir().unwrap();
        let stl = crate::collision::stl::to_binary_stl(&cuboid([0.0; 3], [1.0, 1.0, 0.5]));
        std::fs::write(t.path().join("w.stl"), stl).unwrap();
        let at = |h: f64| {
            let s = Scene::parse(
                &format!(
                    r#"{{"domain":{{"min":[0,0,0],"max":[2,1,1],"cell_size":{h}}},
                        "fluid":[{{"stl":"w.stl"}}]}}"#
                ),
                Path::new("s.json"),
            )
            .unwrap();
            let solids = crate::collision::build(&s, t.path()).unwrap();
            (s, solids)
        };
        let limits = wgpu::Limits {
            max_storage_buffer_binding_size: 1 << 20,
            ..lavapipe()
        };
        let (s, solids) = at(1.0 / 32.0);
        let regions = Some(&solids.regions);
        assert_eq!(particle_bound_with(&s, regions), 64 * 64 * 32);
        let e = check_with(&s, &limits, regions).unwrap_err().to_string();
        // Counted as the whole domain: at most 65,536 particles of 2 m^3
        // needs h = 1/16 (64 x 32 x 32 sub-cells).
        assert_eq!(suggest_cell_size(&s, &limits), Some(0.0625));
        // Counted by its volume: h = 2/50 (a 50 x 50 x 25 lattice in the mesh).
        let h = suggest_cell_size_with(&s, &limits, regions).unwrap();
        assert_eq!(h, 0.04);
        assert!(e.contains("domain.cell_size = 0.04 "), "{e}");
        // At the suggestion, with the mesh resolved again, it fits.
        let (s2, solids2) = at(h);
        let fits = check_with(&s2, &limits, Some(&solids2.regions)).unwrap();
        assert_eq!(fits.particles, 50 * 50 * 25);
        let seeded = crate::sim::seed::seed_particles(&s2, &solids2, true);
        assert_eq!(seeded.positions.len() as u64, fits.particles);
        // The host-memory check suggests the same way.
        let need = estimate_with(&s2, Some(&solids2.regions));
        let avail = need.total_bytes + native_extra_bytes(&need, 1);
        let err = check_host(&s, regions, Some(avail), 1)
            .unwrap_err()
            .to_string();
        assert!(err.contains("domain.cell_size = 0.04 "), "{err}");
        // The resampled count of a resolved mesh is its volume's, capped
        // by its bounding box: exact here at the scene's own cell size.
        let m = mesh_liquids(&s, regions);
        assert_eq!(particle_bound_resampled(&s, &m), 64 * 64 * 32);
    }

    #[test]
    fn too_large_is_refused_with_a_cell_size_that_fits() {
        let limits = lavapipe();
        assert!(check(&scene(0.03125, 8), &limits).is_ok());
        // 1/256 m cells, 64 per cell: 128 x 256 x 128 x 64 = 268M particles, 4 GiB of positions.
        let big = scene(1.0 / 256.0, 64);
        let e = check(&big, &limits).unwrap_err().to_string();
        assert!(
            e.contains("MiB") && e.contains("128.0 MiB") && e.contains("domain.cell_size = "),
            "{e}"
        );
        let h = suggest_cell_size(&big, &limits).unwrap();
        let mut fixed = big.clone();
        fixed.domain.cell_size = h;
        assert!(
            fixed.validate(Path::new("t")).is_ok(),
            "suggested {h} is not a valid cell size"
        );
        assert!(estimate(&fixed).fits(&limits));
        // The next finer whole-cell size along x would not fit.
        let mut finer = big.clone();
        finer.domain.cell_size = 2.0 / (2.0 / h + 1.0).round();
        assert!(!estimate(&finer).fits(&limits) || finer.validate(Path::new("t")).is_err());
    }

    #[test]
    fn host_memory_refuses_what_does_not_fit_and_ignores_gpu_limits() {
        // 1/256 m cells at 64 per cell: over lavapipe's buffer limit, but
        // the native engine only asks whether the host has the memory.
        let big = scene(1.0 / 256.0, 64);
        let e = estimate(&big);
        assert!(!e.fits(&lavapipe()));
        let plenty = e.total_bytes + native_extra_bytes(&e, 2);
        assert!(check_host(&big, None, Some(plenty), 2).is_ok());
        let err = check_host(&big, None, Some(plenty / 4), 2)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("memory") && err.contains("domain.cell_size = "),
            "{err}"
        );
        assert!(check_host(&big, None, None, 2).is_ok());
    }
}
