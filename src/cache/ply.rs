//! Binary little-endian PLY for particle frames and surface meshes.
//!
//! Written by hand rather than through ply-rs: frames hold millions of points
//! and ply-rs builds a map per vertex. The reader parses the header properly
//! (properties located by name, comments skipped) and never trusts a count
//! that the file size cannot back, so a lying header cannot make it allocate.

use crate::error::CacheError;
pub use crate::frame::{MeshFrame, PointFrame};
use std::io::Write;
use std::path::Path;

const POINT_PROPS: [&str; 7] = ["x", "y", "z", "vx", "vy", "vz", "id"];

fn points_header(n: usize, comment: &str) -> String {
    let mut h = String::from("ply\nformat binary_little_endian 1.0\n");
    for line in comment.lines() {
        h.push_str("comment ");
        h.push_str(line);
        h.push('\n');
    }
    h.push_str(&format!("element vertex {n}\n"));
    for p in &POINT_PROPS[..6] {
        h.push_str(&format!("property float {p}\n"));
    }
    h.push_str("property uint id\nend_header\n");
    h
}

/// Serialises a particle frame (28 bytes per point after the header).
pub fn write_points(w: &mut impl Write, frame: &PointFrame, comment: &str) -> std::io::Result<()> {
    write_points_with(w, frame, None, comment)
}

/// [`write_points`] with the render attributes after `id` (float speed,
/// float vorticity, float age, uint source: 44 bytes per point; the source
/// a uint, not a ushort, so readers that know only the common 32-bit types
/// read it).
pub fn write_points_with(
    w: &mut impl Write,
    frame: &PointFrame,
    attrs: Option<&crate::frame::PointAttributes>,
    comment: &str,
) -> std::io::Result<()> {
    let n = frame.len();
    assert!(
        frame.velocities.len() == n && frame.ids.len() == n,
        "PointFrame arrays differ in length"
    );
    let mut header = points_header(n, comment);
    if let Some(a) = attrs {
        assert!(
            a.speed.len() == n && a.vorticity.len() == n && a.age.len() == n && a.source.len() == n,
            "PointAttributes and PointFrame differ in length"
        );
        let at = header.len() - "end_header\n".len();
        header.insert_str(
            at,
            "property float speed\nproperty float vorticity\nproperty float age\nproperty uint source\n",
        );
    }
    w.write_all(header.as_bytes())?;
    let mut buf = Vec::with_capacity(44 * 4096);
    for chunk in 0..n.div_ceil(4096) {
        buf.clear();
        for i in chunk * 4096..((chunk + 1) * 4096).min(n) {
            for v in frame.positions[i].iter().chain(frame.velocities[i].iter()) {
                buf.extend_from_slice(&v.to_le_bytes());
            }
            buf.extend_from_slice(&frame.ids[i].to_le_bytes());
            if let Some(a) = attrs {
                for v in [a.speed[i], a.vorticity[i], a.age[i]] {
                    buf.extend_from_slice(&v.to_le_bytes());
                }
                buf.extend_from_slice(&(a.source[i] as u32).to_le_bytes());
            }
        }
        w.write_all(&buf)?;
    }
    Ok(())
}

/// Reads the render attributes of a particle file written with them
/// (`None` for a file without).
pub fn read_point_attributes(
    path: &Path,
) -> Result<Option<crate::frame::PointAttributes>, CacheError> {
    let bytes = read_file(path)?;
    let Ok(v) = Vertices::parse(&bytes, path, &["speed", "vorticity", "age", "source"]) else {
        return Ok(None);
    };
    let mut a = crate::frame::PointAttributes::default();
    for i in 0..v.count {
        a.speed.push(v.get(i, 0) as f32);
        a.vorticity.push(v.get(i, 1) as f32);
        a.age.push(v.get(i, 2) as f32);
        a.source.push(v.get(i, 3) as u16);
    }
    Ok(Some(a))
}

/// Serialises a mesh: vertices (x y z nx ny nz vx vy vz) then triangles.
pub fn write_mesh(w: &mut impl Write, mesh: &MeshFrame) -> std::io::Result<()> {
    let n = mesh.positions.len();
    let mut h = String::from("ply\nformat binary_little_endian 1.0\ncomment flip-cache surface\n");
    h.push_str(&format!("element vertex {n}\n"));
    // speed: |velocity|, for shaders (the render attribute of the points).
    for p in ["x", "y", "z", "nx", "ny", "nz", "vx", "vy", "vz", "speed"] {
        h.push_str(&format!("property float {p}\n"));
    }
    h.push_str(&format!(
        "element face {}\nproperty list uchar uint vertex_indices\nend_header\n",
        mesh.triangles.len()
    ));
    w.write_all(h.as_bytes())?;
    let mut buf = Vec::with_capacity(40 * 4096);
    for i in 0..n {
        let nrm = mesh.normals.get(i).copied().unwrap_or([0.0; 3]);
        let vel = mesh.velocities.get(i).copied().unwrap_or([0.0; 3]);
        let speed = (vel[0] * vel[0] + vel[1] * vel[1] + vel[2] * vel[2]).sqrt();
        for v in mesh.positions[i].iter().chain(nrm.iter()).chain(vel.iter()) {
            buf.extend_from_slice(&v.to_le_bytes());
        }
        buf.extend_from_slice(&speed.to_le_bytes());
        if buf.len() >= 36 * 4096 {
            w.write_all(&buf)?;
            buf.clear();
        }
    }
    for t in &mesh.triangles {
        buf.push(3u8);
        for i in t {
            buf.extend_from_slice(&i.to_le_bytes());
        }
        if buf.len() >= 36 * 4096 {
            w.write_all(&buf)?;
            buf.clear();
        }
    }
    w.write_all(&buf)
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(s: &str) -> Option<Scalar> {
        Some(match s {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }
    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
    fn read(self, b: &[u8]) -> f64 {
        match self {
            Scalar::I8 => b[0] as i8 as f64,
            Scalar::U8 => b[0] as f64,
            Scalar::I16 => i16::from_le_bytes([b[0], b[1]]) as f64,
            Scalar::U16 => u16::from_le_bytes([b[0], b[1]]) as f64,
            Scalar::I32 => i32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Scalar::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Scalar::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Scalar::F64 => f64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]),
        }
    }
}

#[derive(Debug, Clone)]
struct Property {
    name: String,
    kind: Scalar,
    /// `Some(count type)` for list properties.
    list: Option<Scalar>,
}

#[derive(Debug, Clone)]
struct Element {
    name: String,
    count: u64,
    props: Vec<Property>,
}

impl Element {
    fn fixed_stride(&self) -> Option<usize> {
        self.props
            .iter()
            .map(|p| {
                if p.list.is_some() {
                    None
                } else {
                    Some(p.kind.size())
                }
            })
            .sum()
    }
    fn offset_of(&self, name: &str) -> Option<(usize, Scalar)> {
        let mut off = 0;
        for p in &self.props {
            if p.name == name {
                return Some((off, p.kind));
            }
            off += p.kind.size();
        }
        None
    }
}

/// Parses the header; returns the elements and the byte offset of the body.
fn parse_header(bytes: &[u8], path: &Path) -> Result<(Vec<Element>, usize), CacheError> {
    let bad = |m: String| CacheError::format(path, m);
    const END: &[u8] = b"end_header\n";
    let limit = bytes.len().min(64 * 1024);
    let end = bytes[..limit]
        .windows(END.len())
        .position(|w| w == END)
        .ok_or_else(|| bad("not a PLY file or header truncated (no end_header)".into()))?;
    let header =
        std::str::from_utf8(&bytes[..end]).map_err(|_| bad("PLY header is not text".into()))?;
    let mut lines = header.lines();
    if lines.next().map(str::trim) != Some("ply") {
        return Err(bad("missing 'ply' magic line".into()));
    }
    let mut format_ok = false;
    let mut elements: Vec<Element> = Vec::new();
    for (no, line) in lines.enumerate() {
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.as_slice() {
            [] => {}
            ["comment", ..] | ["obj_info", ..] => {}
            ["format", f, v] => {
                if *f != "binary_little_endian" || *v != "1.0" {
                    return Err(bad(format!(
                        "unsupported PLY format '{f} {v}' (binary_little_endian 1.0 expected)"
                    )));
                }
                format_ok = true;
            }
            ["element", name, count] => {
                let count = count.parse::<u64>().map_err(|_| {
                    bad(format!(
                        "header line {}: bad element count '{count}'",
                        no + 2
                    ))
                })?;
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    props: Vec::new(),
                });
            }
            ["property", "list", ct, it, name] => {
                let el = elements
                    .last_mut()
                    .ok_or_else(|| bad("property before any element".into()))?;
                let (c, i) = (Scalar::parse(ct), Scalar::parse(it));
                match (c, i) {
                    (Some(c), Some(i)) => el.props.push(Property {
                        name: name.to_string(),
                        kind: i,
                        list: Some(c),
                    }),
                    _ => return Err(bad(format!("header line {}: unknown list type", no + 2))),
                }
            }
            ["property", ty, name] => {
                let el = elements
                    .last_mut()
                    .ok_or_else(|| bad("property before any element".into()))?;
                let kind = Scalar::parse(ty)
                    .ok_or_else(|| bad(format!("header line {}: unknown type '{ty}'", no + 2)))?;
                el.props.push(Property {
                    name: name.to_string(),
                    kind,
                    list: None,
                });
            }
            _ => {
                return Err(bad(format!(
                    "header line {}: cannot parse '{line}'",
                    no + 2
                )))
            }
        }
    }
    if !format_ok {
        return Err(bad("missing 'format' line".into()));
    }
    Ok((elements, end + END.len()))
}

fn read_file(path: &Path) -> Result<Vec<u8>, CacheError> {
    std::fs::read(path).map_err(|e| CacheError::io(path, e))
}

/// Reads a particle frame written by [`write_points`] (or any binary PLY with
/// float x y z vx vy vz and an integer id, in any property order).
pub fn read_points(path: &Path) -> Result<PointFrame, CacheError> {
    points_from_bytes(&read_file(path)?, path)
}

pub fn points_from_bytes(bytes: &[u8], path: &Path) -> Result<PointFrame, CacheError> {
    let v = Vertices::parse(bytes, path, &POINT_PROPS)?;
    let mut f = PointFrame {
        positions: Vec::with_capacity(v.count),
        velocities: Vec::with_capacity(v.count),
        ids: Vec::with_capacity(v.count),
    };
    for i in 0..v.count {
        let g = |k: usize| v.get(i, k);
        f.positions.push([g(0) as f32, g(1) as f32, g(2) as f32]);
        f.velocities.push([g(3) as f32, g(4) as f32, g(5) as f32]);
        f.ids.push(g(6) as u32);
    }
    Ok(f)
}

/// The vertex element of a PLY: its records and where the named
/// properties lie in each.
struct Vertices<'b> {
    data: &'b [u8],
    stride: usize,
    count: usize,
    offs: Vec<(usize, Scalar)>,
}

impl<'b> Vertices<'b> {
    /// Refuses a file without a first `vertex` element of fixed size, one
    /// missing a named property, a body shorter than its count or (for a
    /// file of one element) longer.
    fn parse(bytes: &'b [u8], path: &Path, names: &[&str]) -> Result<Vertices<'b>, CacheError> {
        let bad = |m: String| CacheError::format(path, m);
        let (elements, body) = parse_header(bytes, path)?;
        let el = elements
            .iter()
            .find(|e| e.name == "vertex")
            .ok_or_else(|| bad("no 'vertex' element".into()))?;
        if elements[0].name != "vertex" {
            return Err(bad("'vertex' must be the first element".into()));
        }
        let stride = el
            .fixed_stride()
            .ok_or_else(|| bad("vertex element has list properties".into()))?;
        let need = (el.count as u128) * stride as u128;
        let have = (bytes.len() - body) as u128;
        if need > have {
            return Err(bad(format!(
                "truncated: header says {} vertices ({} bytes) but only {} bytes follow",
                el.count, need, have
            )));
        }
        if elements.len() == 1 && need != have {
            return Err(bad(format!(
                "{} bytes of trailing data after {} vertices",
                have - need,
                el.count
            )));
        }
        let mut offs = Vec::with_capacity(names.len());
        for name in names {
            let o = el
                .offset_of(name)
                .ok_or_else(|| bad(format!("vertex property '{name}' missing")))?;
            offs.push(o);
        }
        Ok(Vertices {
            data: &bytes[body..],
            stride,
            count: el.count as usize,
            offs,
        })
    }

    /// Property `k` (of the names asked for) of vertex `i`.
    fn get(&self, i: usize, k: usize) -> f64 {
        let rec = &self.data[i * self.stride..(i + 1) * self.stride];
        self.offs[k].1.read(&rec[self.offs[k].0..])
    }
}

/// The whitewater PLY's vertex properties, in the order written.
const DIFFUSE_PROPS: [&str; 9] = ["x", "y", "z", "vx", "vy", "vz", "id", "type", "life"];

/// Serialises a frame's diffuse particles (33 bytes per point after the
/// header: x y z vx vy vz, uint id, uchar type, float life).
pub fn write_diffuse(
    w: &mut impl Write,
    frame: &crate::frame::DiffuseFrame,
    comment: &str,
) -> std::io::Result<()> {
    let n = frame.len();
    assert!(
        frame.velocities.len() == n
            && frame.ids.len() == n
            && frame.kinds.len() == n
            && frame.life.len() == n,
        "DiffuseFrame arrays differ in length"
    );
    let mut h = String::from("ply\nformat binary_little_endian 1.0\n");
    for line in comment.lines() {
        h.push_str(&format!("comment {line}\n"));
    }
    h.push_str(&format!("element vertex {n}\n"));
    for p in &DIFFUSE_PROPS[..6] {
        h.push_str(&format!("property float {p}\n"));
    }
    h.push_str("property uint id\nproperty uchar type\nproperty float life\nend_header\n");
    w.write_all(h.as_bytes())?;
    let mut buf = Vec::with_capacity(33 * 4096);
    for chunk in 0..n.div_ceil(4096) {
        buf.clear();
        for i in chunk * 4096..((chunk + 1) * 4096).min(n) {
            for v in frame.positions[i].iter().chain(frame.velocities[i].iter()) {
                buf.extend_from_slice(&v.to_le_bytes());
            }
            buf.extend_from_slice(&frame.ids[i].to_le_bytes());
            buf.push(frame.kinds[i]);
            buf.extend_from_slice(&frame.life[i].to_le_bytes());
        }
        w.write_all(&buf)?;
    }
    Ok(())
}

/// Reads a whitewater frame written by [`write_diffuse`] (properties by
/// name, in any order).
pub fn read_diffuse(path: &Path) -> Result<crate::frame::DiffuseFrame, CacheError> {
    let bytes = read_file(path)?;
    let v = Vertices::parse(&bytes, path, &DIFFUSE_PROPS)?;
    let mut f = crate::frame::DiffuseFrame::default();
    for i in 0..v.count {
        let g = |k: usize| v.get(i, k);
        f.positions.push([g(0) as f32, g(1) as f32, g(2) as f32]);
        f.velocities.push([g(3) as f32, g(4) as f32, g(5) as f32]);
        f.ids.push(g(6) as u32);
        f.kinds.push(g(7) as u8);
        f.life.push(g(8) as f32);
    }
    Ok(f)
}

/// Reads a surface mesh written by [`write_mesh`].
pub fn read_mesh(path: &Path) -> Result<MeshFrame, CacheError> {
    mesh_from_bytes(&read_file(path)?, path)
}

/// [`read_mesh`] on bytes already in memory (`path` only names them in errors).
pub fn mesh_from_bytes(bytes: &[u8], path: &Path) -> Result<MeshFrame, CacheError> {
    let bad = |m: String| CacheError::format(path, m);
    let (elements, body) = parse_header(bytes, path)?;
    let (vi, fi) = match (
        elements.iter().position(|e| e.name == "vertex"),
        elements.iter().position(|e| e.name == "face"),
    ) {
        (Some(v), Some(f)) if v < f => (v, f),
        _ => {
            return Err(bad(
                "a mesh needs a 'vertex' element followed by a 'face' element".into(),
            ))
        }
    };
    if vi != 0 {
        return Err(bad("'vertex' must be the first element".into()));
    }
    let ve = &elements[vi];
    let stride = ve
        .fixed_stride()
        .ok_or_else(|| bad("vertex element has list properties".into()))?;
    let need = (ve.count as u128) * stride as u128;
    if need > (bytes.len() - body) as u128 {
        return Err(bad(format!(
            "truncated: {} vertices do not fit in the file",
            ve.count
        )));
    }
    let n = ve.count as usize;
    let find = |name: &str| ve.offset_of(name);
    let pos = [find("x"), find("y"), find("z")];
    if pos.iter().any(Option::is_none) {
        return Err(bad("vertex properties x y z missing".into()));
    }
    let nrm = [find("nx"), find("ny"), find("nz")];
    let vel = [find("vx"), find("vy"), find("vz")];
    let mut m = MeshFrame::default();
    let data = &bytes[body..];
    let get3 = |rec: &[u8], o: &[Option<(usize, Scalar)>; 3]| -> Option<[f32; 3]> {
        let mut r = [0f32; 3];
        for k in 0..3 {
            let (off, s) = o[k]?;
            r[k] = s.read(&rec[off..]) as f32;
        }
        Some(r)
    };
    for i in 0..n {
        let rec = &data[i * stride..(i + 1) * stride];
        m.positions.push(get3(rec, &pos).unwrap_or_default());
        if let Some(v) = get3(rec, &nrm) {
            m.normals.push(v);
        }
        if let Some(v) = get3(rec, &vel) {
            m.velocities.push(v);
        }
    }
    let fe = &elements[fi];
    let (count_ty, idx_ty) = match fe.props.as_slice() {
        [p] if p.list.is_some() && (p.name == "vertex_indices" || p.name == "vertex_index") => {
            (p.list.unwrap_or(Scalar::U8), p.kind)
        }
        _ => {
            return Err(bad(
                "face element must hold exactly one list property vertex_indices".into(),
            ))
        }
    };
    let mut at = stride * n;
    let remaining = data.len() - at;
    if (fe.count as u128) * (count_ty.size() as u128 + 3 * idx_ty.size() as u128)
        > remaining as u128
    {
        return Err(bad(format!(
            "truncated: {} faces do not fit in the file",
            fe.count
        )));
    }
    m.triangles.reserve(fe.count as usize);
    for f in 0..fe.count {
        let c = data
            .get(at..at + count_ty.size())
            .ok_or_else(|| bad(format!("truncated at face {f}")))?;
        let c = count_ty.read(c) as usize;
        at += count_ty.size();
        if c != 3 {
            return Err(bad(format!(
                "face {f} has {c} vertices (only triangles are allowed)"
            )));
        }
        let mut t = [0u32; 3];
        for k in t.iter_mut() {
            let b = data
                .get(at..at + idx_ty.size())
                .ok_or_else(|| bad(format!("truncated at face {f}")))?;
            let v = idx_ty.read(b);
            if v < 0.0 || v >= n as f64 {
                return Err(bad(format!(
                    "face {f} refers to vertex {v}, out of range (0..{n})"
                )));
            }
            *k = v as u32;
            at += idx_ty.size();
        }
        m.triangles.push(t);
    }
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_round_trip() {
        let f = PointFrame {
            positions: vec![[1.0, 2.0, 3.0], [-1.5, 0.25, 9.0]],
            velocities: vec![[0.1, 0.2, 0.3], [4.0, 5.0, 6.0]],
            ids: vec![0, 7],
        };
        let mut b = Vec::new();
        write_points(&mut b, &f, "frame 1").unwrap();
        assert_eq!(points_from_bytes(&b, Path::new("x.ply")).unwrap(), f);
        let e = points_from_bytes(&b[..b.len() - 3], Path::new("x.ply"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("truncated") && e.contains("x.ply"), "{e}");
    }

    #[test]
    fn lying_count_is_refused_without_allocating() {
        let f = PointFrame {
            positions: vec![[0.0; 3]],
            velocities: vec![[0.0; 3]],
            ids: vec![0],
        };
        let mut b = Vec::new();
        write_points(&mut b, &f, "").unwrap();
        let s =
            String::from_utf8_lossy(&b).replace("element vertex 1", "element vertex 99999999999");
        assert!(points_from_bytes(s.as_bytes(), Path::new("l.ply")).is_err());
    }

    #[test]
    fn mesh_round_trip() {
        let m = MeshFrame {
            positions: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            normals: vec![[0.0, 0.0, 1.0]; 3],
            velocities: vec![[0.5; 3]; 3],
            triangles: vec![[0, 1, 2]],
        };
        let dir = std::env::temp_dir().join(format!("flip-ply-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("m.ply");
        let mut b = Vec::new();
        write_mesh(&mut b, &m).unwrap();
        std::fs::write(&p, &b).unwrap();
        assert_eq!(read_mesh(&p).unwrap(), m);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
