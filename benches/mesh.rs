//! Meshing speed on a dam-break-sized frame (about 1.05 M particles), against
//! the splashsurf CLI when one is installed (`SPLASHSURF=/path/to/splashsurf`,
//! or `splashsurf` on PATH). Prints figures; asserts nothing.
//!
//!   cargo bench --bench mesh
//!
//! Both sides are timed end to end (read the PLY, mesh, write the PLY), at the
//! same kernel radius (4 particle radii), iso level (0.5 of rest density) and
//! marching-cubes cell (cube size = cell_size / resolution).

use flip::cache::{ply, MeshFrame, PointFrame};
use flip::grid::Grid;
use flip::mesh::{mesh_points_with_stats, MeshContext, MeshSettings};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// A resting dam-break column: 64 x 64 x 32 cells at 8 particles per cell in
/// the corner of a 128 x 64 x 64 tank, the particles jittered by up to a
/// tenth of their spacing as a simulation would leave them.
fn dam_block() -> (PointFrame, Grid, f64) {
    let h = 1.0 / 32.0;
    let grid = Grid {
        origin: [0.0; 3],
        cell_size: h,
        dims: [128, 64, 64],
    };
    let r = 0.25 * h;
    let dx = 2.0 * r;
    let n = [128usize, 128, 64];
    let mut f = PointFrame::default();
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut jitter = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.2 * dx
    };
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                let p = [i, j, k].map(|c| (c as f64 + 0.5) * dx);
                f.positions.push([
                    (p[0] + jitter()) as f32,
                    (p[1] + jitter()) as f32,
                    (p[2] + jitter()) as f32,
                ]);
                f.velocities.push([0.0; 3]);
                f.ids.push(f.ids.len() as u32);
            }
        }
    }
    (f, grid, r)
}

fn splashsurf() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("SPLASHSURF") {
        return Some(PathBuf::from(p));
    }
    let ok = Command::new("splashsurf")
        .arg("--version")
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    ok.then(|| PathBuf::from("splashsurf"))
}

/// CPU seconds used so far by this process and by its waited-for children
/// (Linux `/proc/self/stat`, 100 ticks a second); zeros elsewhere. Reported
/// beside wall time because the machine may be shared.
fn cpu_seconds() -> (f64, f64) {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let after = stat.rsplit_once(')').map(|(_, r)| r).unwrap_or("");
    let f: Vec<f64> = after
        .split_whitespace()
        .map(|x| x.parse().unwrap_or(0.0))
        .collect();
    let get = |i: usize| f.get(i).copied().unwrap_or(0.0) / 100.0;
    // Fields 14-17 of stat are utime, stime, cutime, cstime; `after` starts at field 3.
    (get(11) + get(12), get(13) + get(14))
}

/// Volume enclosed by a closed, outward-wound mesh (divergence theorem).
fn volume(m: &MeshFrame) -> f64 {
    m.triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| m.positions[i as usize].map(f64::from));
            (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                + a[2] * (b[0] * c[1] - b[1] * c[0]))
                / 6.0
        })
        .sum()
}

/// Edges that break "closed, edge-manifold, consistently wound": a directed
/// edge used twice, or one whose reverse is missing.
fn bad_edges(m: &MeshFrame) -> usize {
    let mut d: Vec<u64> = m
        .triangles
        .iter()
        .flat_map(|t| (0..3).map(move |k| (t[k] as u64) << 32 | t[(k + 1) % 3] as u64))
        .collect();
    d.sort_unstable();
    let dup = d.windows(2).filter(|w| w[0] == w[1]).count();
    let lonely = d
        .iter()
        .filter(|&&e| d.binary_search(&e.rotate_left(32)).is_err())
        .count();
    dup + lonely
}

/// Triangle count from a PLY header.
fn faces_in(path: &Path) -> Option<u64> {
    let bytes = std::fs::read(path).ok()?;
    let head = String::from_utf8_lossy(&bytes[..bytes.len().min(4096)]).into_owned();
    head.lines().find_map(|l| {
        l.strip_prefix("element face ")
            .and_then(|n| n.trim().parse().ok())
    })
}

/// Mid-collapse: the same column sheared into a wedge running down the tank,
/// with about 5% of the particles thrown ahead as droplets (small jittered
/// clusters: a lone particle is below the iso level and shows nothing).
fn collapse(block: &PointFrame) -> PointFrame {
    let mut f = PointFrame::default();
    let mut seed = 0x1234_5678_9abc_def1u64;
    let mut rnd = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let keep = block.len() * 95 / 100;
    for (i, p) in block.positions.iter().take(keep).enumerate() {
        let (x, y, z) = (p[0] as f64, p[1] as f64, p[2] as f64);
        // Shear: height 1 -> a wedge 3 m long, 0.05 m deep at its tip.
        let s = (1.0 - z).clamp(0.0, 1.0);
        let nx = x * (1.0 + 0.5 * s) + s * s * 1.2;
        f.positions
            .push([nx.min(3.99) as f32, y as f32, (z * 0.6) as f32]);
        f.velocities.push([s as f32 * 2.0, 0.0, -0.5]);
        f.ids.push(i as u32);
    }
    let dx = 2.0 * 0.25 / 32.0;
    while f.len() < block.len() {
        let c = [2.0 + 1.9 * rnd(), 0.05 + 1.9 * rnd(), 0.3 + 1.2 * rnd()];
        for k in 0..27 {
            let o = [k % 3, k / 3 % 3, k / 9].map(|n| (n as f64 - 1.0) * dx);
            let j = [rnd(), rnd(), rnd()].map(|u| (u - 0.5) * 0.2 * dx);
            f.ids.push(f.len() as u32);
            f.positions
                .push([0, 1, 2].map(|a| (c[a] + o[a] + j[a]) as f32));
            f.velocities.push([3.0, 0.0, 1.0]);
        }
    }
    f
}

fn main() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("target")
        .join("mesh-bench");
    std::fs::create_dir_all(&dir).expect("bench folder");
    let (block, grid, r) = dam_block();
    let liquid = 64.0 * 64.0 * 32.0 * grid.cell_size.powi(3);
    let splash = splashsurf();
    println!(
        "grid {:?}, cell {} m, particle radius {} m, {} threads",
        grid.dims,
        grid.cell_size,
        r,
        rayon::current_num_threads()
    );
    if splash.is_none() {
        println!("splashsurf: not found (set SPLASHSURF or put it on PATH); only our figures are printed");
    }
    let spray = collapse(&block);
    for (name, frame, resolutions) in [
        ("dam_block", &block, &[2.0, 4.0][..]),
        ("collapse", &spray, &[2.0][..]),
    ] {
        let input = dir.join(format!("{name}.ply"));
        let mut bytes = Vec::new();
        ply::write_points(&mut bytes, frame, "mesh bench").expect("serialise");
        std::fs::write(&input, &bytes).expect("write input");
        println!(
            "== {name}: {} particles (liquid volume {liquid} m^3)",
            frame.len()
        );
        run_case(
            name,
            &input,
            grid,
            r,
            liquid,
            resolutions,
            splash.as_deref(),
            &dir,
        );
    }
}

#[allow(clippy::too_many_arguments)]
fn run_case(
    name: &str,
    input: &Path,
    grid: Grid,
    r: f64,
    liquid: f64,
    resolutions: &[f64],
    splash: Option<&Path>,
    dir: &Path,
) {
    for &resolution in resolutions {
        let settings = MeshSettings {
            resolution,
            ..MeshSettings::default()
        };
        let cube = grid.cell_size / resolution;
        let out = dir.join(format!("{name}_ours_res{resolution}.ply"));
        let cpu0 = cpu_seconds().0;
        let t = Instant::now();
        let points = ply::read_points(input).expect("read");
        let t_read = t.elapsed().as_secs_f64();
        let ctx = MeshContext {
            grid,
            solid: None,
            particle_radius: r,
        };
        let tm = Instant::now();
        let (mesh, st) = mesh_points_with_stats(&points, &settings, &ctx);
        let t_mesh = tm.elapsed().as_secs_f64();
        let tw = Instant::now();
        let mut buf = Vec::new();
        ply::write_mesh(&mut buf, &mesh).expect("serialise mesh");
        std::fs::write(&out, &buf).expect("write mesh");
        let t_write = tw.elapsed().as_secs_f64();
        let ours = t.elapsed().as_secs_f64();
        let ours_cpu = cpu_seconds().0 - cpu0;
        println!(
            "ours  resolution {resolution} (cube {cube:.5} m = {:.1} r): {ours:.2} s end to end, {ours_cpu:.2} CPU s (read {t_read:.2}, mesh {t_mesh:.2} [field+march {:.2} (thread s: field {:.2}, march {:.2}), assemble {:.2}, smooth+normals {:.2}, velocity {:.2}], write {t_write:.2}); {} triangles, {} vertices, {} bad edges, volume {:.4} of the liquid's, {} mirrored particles, {} blocks",
            cube / r,
            st.field_s,
            st.field_thread_s,
            st.march_thread_s,
            st.merge_s,
            st.smooth_s,
            st.velocity_s,
            mesh.triangles.len(),
            mesh.positions.len(),
            bad_edges(&mesh),
            volume(&mesh) / liquid,
            st.mirrored,
            st.blocks
        );
        if let Some(bin) = splash {
            let sout = dir.join(format!("{name}_splashsurf_res{resolution}.ply"));
            let child0 = cpu_seconds().1;
            let t = Instant::now();
            let status = Command::new(bin)
                .arg("reconstruct")
                .arg(input)
                .arg("-o")
                .arg(&sout)
                .arg(format!("--particle-radius={r}"))
                .arg("--smoothing-length=2.0")
                .arg(format!("--cube-size={}", cube / r))
                .arg(format!("--surface-threshold={}", settings.iso))
                .arg("--normals=on")
                .arg("-q")
                .status();
            let secs = t.elapsed().as_secs_f64();
            let cpu = cpu_seconds().1 - child0;
            match status {
                Ok(s) if s.success() => {
                    let tris = faces_in(&sout).unwrap_or(0);
                    let vol = ply::read_mesh(&sout)
                        .map(|m| volume(&m) / liquid)
                        .unwrap_or(f64::NAN);
                    println!(
                        "splashsurf same settings: {secs:.2} s, {cpu:.2} CPU s, {tris} triangles, volume {vol:.4} of the liquid's; ours/splashsurf: wall {:.2}, CPU {:.2}, triangles {:.2}",
                        ours / secs,
                        ours_cpu / cpu.max(1e-9),
                        mesh.triangles.len() as f64 / tris.max(1) as f64
                    );
                }
                other => println!("splashsurf failed: {other:?}"),
            }
        }
    }
}
