//! Voxelisation speed: a 1.3M-triangle sphere (solid and shell) and a
//! 1M-triangle terrain (below) into a 256^3 grid, phase by phase.
//!
//!     cargo bench --bench voxelize            (256^3)
//!     cargo bench --bench voxelize -- 128     (another grid size)

#[path = "../tests/common/shapes.rs"]
mod shapes;

use flip::collision::{sdf, voxelize};
use flip::grid::Grid;
use flip::scene::Fill;
use std::time::Instant;

fn main() {
    let n: u32 = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(256);
    let threads = rayon::current_num_threads();
    let grid = Grid {
        origin: [0.0; 3],
        cell_size: 1.0 / n as f64,
        dims: [n; 3],
    };
    println!(
        "grid {n}^3 ({} cells), {threads} threads, {}",
        grid.cell_count(),
        load()
    );

    let t = Instant::now();
    let sphere = shapes::icosphere([0.5, 0.5, 0.5], 0.4, 8);
    let terrain = shapes::heightfield(
        |x, y| 0.4 + 0.1 * (9.0 * x).sin() * (7.0 * y).cos() + 0.03 * (41.0 * x + 13.0 * y).sin(),
        [-0.01, 1.01],
        [-0.01, 1.01],
        708,
        708,
    );
    println!("meshes built in {:.2} s", t.elapsed().as_secs_f64());

    for (name, tris, fill) in [
        ("sphere", &sphere, Fill::Solid),
        ("sphere", &sphere, Fill::Shell),
        ("terrain", &terrain, Fill::Below),
    ] {
        let t = Instant::now();
        let inside = match fill {
            Fill::Solid => Some(voxelize::classify_solid(&grid, tris)),
            Fill::Below => Some(voxelize::classify_below(&grid, tris)),
            Fill::Shell => None,
        };
        let t_inside = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let dist = sdf::surface_distance(&grid, tris);
        let t_dist = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let v = voxelize::voxelize(&grid, tris, fill);
        let t_all = t.elapsed().as_secs_f64();
        let solid = v.solid.iter().filter(|&&s| s != 0).count();
        println!(
            "{name:8} {fill:?}: {} triangles, {n}^3: voxelize {t_all:.2} s (inside test {t_inside:.2} s, distance field {t_dist:.2} s), {solid} solid cells",
            tris.len(),
            fill = fill
        );
        drop((inside, dist));
    }
    println!("{}", load());
}

/// The machine's load average (Linux), to read the timings against: on a
/// shared machine a load above the thread count slows every phase.
fn load() -> String {
    match std::fs::read_to_string("/proc/loadavg") {
        Ok(s) => format!(
            "load average {}",
            s.split_whitespace().take(3).collect::<Vec<_>>().join(" ")
        ),
        Err(_) => "load average unknown".into(),
    }
}
