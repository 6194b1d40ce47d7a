//! Checks a cache against its own contract (docs/cache-format.md): each
//! problem names the frame it is in, so a broken bake can be traced.

use super::stats::Measured;
use crate::cache::{FrameEntry, Manifest, PointFrame};
use crate::grid::Grid;
use serde::Serialize;
use std::path::Path;

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Problem {
    /// The frame the problem is in; `None` for the cache as a whole.
    pub frame: Option<u32>,
    pub message: String,
}

impl std::fmt::Display for Problem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.frame {
            Some(n) => write!(f, "frame {n}: {}", self.message),
            None => write!(f, "cache: {}", self.message),
        }
    }
}

fn cache_problem(message: String) -> Problem {
    Problem {
        frame: None,
        message,
    }
}

/// Frame numbering, times and the `complete` flag.
pub fn check_manifest(m: &Manifest) -> Vec<Problem> {
    let mut out = Vec::new();
    for w in m.frames.windows(2) {
        if w[1].frame <= w[0].frame {
            out.push(cache_problem(format!(
                "frames are not ascending: {} follows {}",
                w[1].frame, w[0].frame
            )));
        }
    }
    for f in &m.frames {
        let p = |message: String| Problem {
            frame: Some(f.frame),
            message,
        };
        if f.frame < 1 || f.frame > m.frame_end {
            out.push(p(format!("frame number outside 1..={}", m.frame_end)));
        }
        let expected = (f.frame as f64 - 1.0) / m.fps;
        if !(f.time - expected)
            .abs()
            .le(&(1e-6 * expected.abs().max(1.0)))
        {
            out.push(p(format!(
                "time {} s is not (frame - 1) / fps = {expected} s",
                f.time
            )));
        }
    }
    if m.complete && (m.frames.len() as u32) < m.frame_end {
        out.push(cache_problem(format!(
            "marked complete but lists {} of {} frames",
            m.frames.len(),
            m.frame_end
        )));
    }
    out
}

/// Reads the frame's particle file: the frame's problems, and the particles
/// when the file could be read at all.
pub fn read_frame(dir: &Path, e: &FrameEntry) -> (Option<PointFrame>, Vec<Problem>) {
    let p = |message: String| Problem {
        frame: Some(e.frame),
        message,
    };
    let path = dir.join(&e.points);
    if !path.is_file() {
        return (
            None,
            vec![p(format!("listed file {} is missing", e.points))],
        );
    }
    match crate::cache::ply::read_points(&path) {
        Ok(f) => {
            let problems = record_size(&path, f.len())
                .err()
                .map(p)
                .into_iter()
                .collect();
            (Some(f), problems)
        }
        Err(err) => (None, vec![p(format!("unreadable: {err}"))]),
    }
}

/// Bytes per particle the cache format fixes: six f32 and one u32, and
/// with the render attributes three f32 and a u32 more.
pub const RECORD_BYTES: u64 = 28;
pub const RECORD_BYTES_WITH_ATTRIBUTES: u64 = 44;

/// The reader accepts any binary PLY with the right properties; the cache
/// format is stricter: 28-byte records right after the header (44 with the
/// render attributes).
fn record_size(path: &Path, count: usize) -> Result<(), String> {
    use std::io::Read;
    let mut head = Vec::with_capacity(4096);
    let file = std::fs::File::open(path).map_err(|e| format!("cannot reopen: {e}"))?;
    file.take(64 * 1024)
        .read_to_end(&mut head)
        .map_err(|e| format!("cannot reopen: {e}"))?;
    let end = head
        .windows(11)
        .position(|w| w == b"end_header\n")
        .map(|i| i + 11)
        .ok_or("no end_header line")?;
    let len = std::fs::metadata(path)
        .map_err(|e| format!("cannot stat: {e}"))?
        .len();
    let body = len.saturating_sub(end as u64);
    let header = String::from_utf8_lossy(&head[..end]);
    let (record, layout) = if header.contains("property float speed\n") {
        (
            RECORD_BYTES_WITH_ATTRIBUTES,
            "float x y z vx vy vz, uint id, float speed vorticity age, uint source",
        )
    } else {
        (RECORD_BYTES, "float x y z vx vy vz, uint id")
    };
    if count > 0 && body != record * count as u64 {
        return Err(format!(
            "{body} bytes for {count} particles: records must be {record} bytes ({layout})"
        ));
    }
    Ok(())
}

/// Checks readable particles against the manifest entry and the domain.
pub fn check_points(f: &PointFrame, e: &FrameEntry, grid: &Grid) -> Vec<Problem> {
    let mut out = Vec::new();
    let mut p = |message: String| {
        out.push(Problem {
            frame: Some(e.frame),
            message,
        })
    };
    if f.len() as u64 != e.count {
        p(format!(
            "file holds {} particles but the manifest says {}",
            f.len(),
            e.count
        ));
    }
    let bad: Vec<usize> = (0..f.len())
        .filter(|&i| {
            !f.positions[i]
                .iter()
                .chain(f.velocities[i].iter())
                .all(|x| x.is_finite())
        })
        .collect();
    if let Some(&i) = bad.first() {
        p(format!(
            "{} particles have NaN or infinite values (first: id {})",
            bad.len(),
            f.ids[i]
        ));
    }
    // Positions are f32: allow their rounding at the walls.
    let (lo, hi) = (grid.origin, grid.max());
    let tol: [f64; 3] =
        [0, 1, 2].map(|a| 1e-4 * grid.cell_size + 1e-6 * lo[a].abs().max(hi[a].abs()));
    let outside: Vec<usize> = (0..f.len())
        .filter(|&i| {
            let q = f.positions[i];
            (0..3).any(|a| (q[a] as f64) < lo[a] - tol[a] || (q[a] as f64) > hi[a] + tol[a])
        })
        .collect();
    if let Some(&i) = outside.first() {
        let q = f.positions[i];
        p(format!(
            "{} particles outside the domain (first: id {} at ({}, {}, {}))",
            outside.len(),
            f.ids[i],
            q[0],
            q[1],
            q[2]
        ));
    }
    // Ids increase strictly (slots: seeded, then emitted by sources; the
    // ids of particles removed through open faces are not reused, so there
    // may be gaps, docs/cache-format.md).
    if let Some(i) = f.ids.windows(2).position(|w| w[1] <= w[0]) {
        p(format!(
            "particle ids must increase strictly; position {} holds id {} after {}",
            i + 1,
            f.ids[i + 1],
            f.ids[i]
        ));
    }
    out
}

/// Manifest figures that disagree with what the particles measure.
pub fn check_summary(m: &Measured, e: &FrameEntry) -> Vec<Problem> {
    let mut out = Vec::new();
    if let (Some(lo), Some(hi)) = (m.bbox_min, m.bbox_max) {
        let off = (0..3)
            .any(|a| (lo[a] - e.bbox.min[a]).abs() > 1e-4 || (hi[a] - e.bbox.max[a]).abs() > 1e-4);
        if off {
            out.push(Problem {
                frame: Some(e.frame),
                message: format!(
                    "manifest bbox {:?}..{:?} differs from the particles' {lo:?}..{hi:?}",
                    e.bbox.min, e.bbox.max
                ),
            });
        }
    }
    out
}

/// The frame's surface mesh, when the manifest lists one: it must exist,
/// parse, hold the listed number of triangles and finite vertices.
pub fn check_mesh(dir: &Path, e: &FrameEntry) -> Vec<Problem> {
    let Some(rel) = &e.mesh else {
        return Vec::new();
    };
    let p = |message: String| {
        vec![Problem {
            frame: Some(e.frame),
            message,
        }]
    };
    let path = dir.join(rel);
    if !path.is_file() {
        return p(format!("listed mesh {rel} is missing"));
    }
    match crate::cache::ply::read_mesh(&path) {
        Err(err) => p(format!("mesh unreadable: {err}")),
        Ok(mesh) => {
            if let Some(t) = e.triangles.filter(|&t| t != mesh.triangles.len() as u64) {
                return p(format!(
                    "mesh holds {} triangles but the manifest says {t}",
                    mesh.triangles.len()
                ));
            }
            let finite = mesh
                .positions
                .iter()
                .chain(&mesh.normals)
                .chain(&mesh.velocities)
                .flatten()
                .all(|x| x.is_finite());
            if finite {
                Vec::new()
            } else {
                p(format!("mesh {rel} has NaN or infinite values"))
            }
        }
    }
}

/// The frame's whitewater, when the manifest lists it: it must exist,
/// parse, hold the listed count of each kind (`whitewater_count`), only
/// kinds 0-2, finite values and ids rising along the file.
pub fn check_whitewater(dir: &Path, e: &FrameEntry) -> Vec<Problem> {
    let Some(rel) = e.extra.get("whitewater").and_then(|v| v.as_str()) else {
        return Vec::new();
    };
    let p = |message: String| {
        vec![Problem {
            frame: Some(e.frame),
            message,
        }]
    };
    let path = dir.join(rel);
    if !path.is_file() {
        return p(format!("listed whitewater {rel} is missing"));
    }
    let d = match crate::cache::ply::read_diffuse(&path) {
        Err(err) => return p(format!("whitewater unreadable: {err}")),
        Ok(d) => d,
    };
    if let Some(listed) = e.extra.get("whitewater_count") {
        let counts = d.counts();
        if *listed != serde_json::json!(counts) {
            return p(format!(
                "whitewater holds [spray, foam, bubble] = {counts:?} but the manifest says {listed}"
            ));
        }
    }
    if d.kinds.iter().any(|&k| k > 2) {
        return p(format!("whitewater {rel} has a type other than 0, 1, 2"));
    }
    let finite = d
        .positions
        .iter()
        .chain(&d.velocities)
        .flatten()
        .chain(&d.life)
        .all(|x| x.is_finite());
    if !finite {
        return p(format!("whitewater {rel} has NaN or infinite values"));
    }
    if d.ids.windows(2).any(|w| w[0] >= w[1]) {
        return p(format!("whitewater {rel}: ids do not rise along the file"));
    }
    Vec::new()
}

/// Flood products and the scene bundle the manifest names must exist.
pub fn check_listed_files(dir: &Path, m: &Manifest) -> Vec<Problem> {
    use crate::cache::{bundle, manifest};
    let mut out = Vec::new();
    let text = |key: &str| m.extra.get(key).and_then(|v| v.as_str());
    if let Some(rel) = text(manifest::SCENE_FILE_KEY) {
        if !dir.join(rel).is_file() {
            out.push(cache_problem(format!("bundled scene {rel} is missing")));
        }
    }
    if let Some(root) = text(manifest::SCENE_DIR_KEY).filter(|d| Path::new(d).is_relative()) {
        let obstacles = m.scene.get("obstacles").and_then(|o| o.as_array());
        for stl in obstacles
            .into_iter()
            .flatten()
            .filter_map(|o| o.get("stl")?.as_str())
        {
            let rel = Path::new(root).join(bundle::bundled_name(Path::new(stl)));
            if !dir.join(&rel).is_file() {
                out.push(cache_problem(format!(
                    "bundled scene file {} (for {stl}) is missing",
                    rel.display()
                )));
            }
        }
    }
    if let Some(flood) = m.extra.get(crate::cache::manifest::FLOOD_KEY) {
        let mut rels = Vec::new();
        collect_strings(flood, &mut rels);
        for rel in rels {
            if !dir.join(&rel).is_file() {
                out.push(cache_problem(format!(
                    "listed flood product {rel} is missing"
                )));
            }
        }
    }
    out
}

fn collect_strings(v: &serde_json::Value, out: &mut Vec<String>) {
    match v {
        serde_json::Value::String(s) => out.push(s.clone()),
        serde_json::Value::Object(m) => m.values().for_each(|x| collect_strings(x, out)),
        serde_json::Value::Array(a) => a.iter().for_each(|x| collect_strings(x, out)),
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cache::manifest::Bounds;

    fn entry(frame: u32, count: u64) -> FrameEntry {
        FrameEntry {
            frame,
            time: (frame - 1) as f64 / 10.0,
            points: format!("points/{}", crate::cache::frame_file_name(frame)),
            count,
            bbox: Bounds::default(),
            max_speed: 0.0,
            substeps: 0,
            pressure_iterations: 0,
            pressure_residual: 0.0,
            fluid_volume: 0.0,
            spray_volume: 0.0,
            kinetic_energy: 0.0,
            potential_energy: 0.0,
            mesh: None,
            triangles: None,
            extra: Default::default(),
        }
    }

    #[test]
    fn point_problems_are_named() {
        let g = Grid {
            origin: [0.0; 3],
            cell_size: 0.1,
            dims: [4, 4, 4],
        };
        let f = PointFrame {
            positions: vec![[0.1, 0.1, 0.1], [0.1, f32::INFINITY, 0.1], [0.1, 0.1, 0.5]],
            velocities: vec![[0.0; 3]; 3],
            ids: vec![0, 5, 5],
        };
        let msgs: Vec<String> = check_points(&f, &entry(3, 4), &g)
            .iter()
            .map(|p| p.to_string())
            .collect();
        assert_eq!(msgs.len(), 4, "{msgs:?}");
        assert!(msgs.iter().all(|m| m.starts_with("frame 3: ")), "{msgs:?}");
        assert!(msgs[0].contains("3 particles but the manifest says 4"));
        assert!(msgs[1].contains("NaN or infinite") && msgs[1].contains("id 5"));
        assert!(
            msgs[2].contains("outside the domain") && msgs[2].contains("id 5"),
            "{}",
            msgs[2]
        );
        assert!(
            msgs[3].contains("position 2 holds id 5 after 5"),
            "{}",
            msgs[3]
        );
        // Gaps (particles removed through open faces) are fine.
        let gaps = PointFrame {
            positions: vec![[0.1, 0.1, 0.1], [0.2, 0.1, 0.1]],
            velocities: vec![[0.0; 3]; 2],
            ids: vec![3, 17],
        };
        assert!(check_points(&gaps, &entry(2, 2), &g).is_empty());
        let ok = PointFrame {
            positions: vec![[0.4, 0.0, 0.2]],
            velocities: vec![[1.0; 3]],
            ids: vec![0],
        };
        assert!(check_points(&ok, &entry(1, 1), &g).is_empty());
    }
}
