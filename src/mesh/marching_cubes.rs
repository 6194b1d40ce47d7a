//! Marching cubes that always gives a closed, edge-manifold, consistently
//! oriented surface.
//!
//! Instead of the classic 256-case triangle table (whose ambiguous faces can
//! be split differently by the two cubes sharing them, which leaves holes),
//! each cube's polygons are traced from its six faces: on every face the sign
//! changes are joined by segments, and an ambiguous face (two inside corners
//! on a diagonal) is decided from its four corner values alone, by the
//! asymptotic decider. Both cubes that share a face therefore cut it the same
//! way, every surface edge belongs to exactly two triangles, and vertices are
//! shared across cubes by naming them after the lattice edge they lie on.
//!
//! Corner `c` of a cube is at offset `(c & 1, c >> 1 & 1, c >> 2 & 1)`; edge
//! `e` runs along axis `e / 4` from the corner whose other two coordinates
//! are the bits of `e % 4`.

use super::levelset::{BlockField, Clip, Lattice};

/// The six faces, corners listed counter-clockwise seen from outside the cube.
pub const FACES: [[u8; 4]; 6] = [
    [1, 3, 7, 5], // +x
    [0, 4, 6, 2], // -x
    [2, 6, 7, 3], // +y
    [0, 1, 5, 4], // -y
    [4, 5, 7, 6], // +z
    [0, 2, 3, 1], // -z
];

/// Edge joining two adjacent corners.
pub fn edge_of(a: u8, b: u8) -> u8 {
    let (lo, diff) = (a.min(b), a ^ b);
    let axis = diff.trailing_zeros() as u8;
    let others = match axis {
        0 => (lo >> 1) & 3,
        1 => (lo & 1) | ((lo >> 2) & 1) << 1,
        _ => lo & 3,
    };
    axis * 4 + others
}

/// Lower corner of edge `e`.
pub const fn edge_corner(e: u8) -> u8 {
    let (axis, o) = (e / 4, e % 4);
    match axis {
        0 => o << 1,
        1 => (o & 1) | (o >> 1) << 2,
        _ => o,
    }
}

/// Bit `f` set when edge `e` lies on face `f`.
const EDGE_FACES: [u8; 12] = {
    let mut t = [0u8; 12];
    let mut e = 0;
    while e < 12 {
        let a = edge_corner(e as u8);
        let b = a | 1 << (e / 4);
        let mut f = 0;
        while f < 6 {
            let (mut has_a, mut has_b, mut k) = (false, false, 0);
            while k < 4 {
                has_a |= FACES[f][k] == a;
                has_b |= FACES[f][k] == b;
                k += 1;
            }
            if has_a && has_b {
                t[e] |= 1 << f;
            }
            f += 1;
        }
        e += 1;
    }
    t
};

/// The surface's loops in one cube: `edges[..lens[0]]` is the first loop,
/// the next `lens[1]` edges the second, and so on. Each loop runs counter-
/// clockwise around the normal that points out of the liquid.
#[derive(Debug, Clone, Copy, Default)]
pub struct Rings {
    pub edges: [u8; 12],
    pub lens: [u8; 4],
    pub count: usize,
}

impl Rings {
    pub fn iter(&self) -> impl Iterator<Item = &[u8]> {
        let mut at = 0;
        self.lens[..self.count].iter().map(move |&l| {
            let r = &self.edges[at..at + l as usize];
            at += l as usize;
            r
        })
    }
}

/// A loop's own centre vertex, in [`triangulate`]'s output.
pub const CENTRE: u8 = 12;

/// Triangles of one loop, over its edges (and [`CENTRE`]), wound like the
/// loop. A fan from one of the loop's own vertices is used when none of its
/// diagonals joins two edges of one cube face: such a diagonal could also be
/// drawn by the neighbouring cube, and the edge would then belong to four
/// triangles. When every fan has one (loops crossing an ambiguous face
/// twice), the loop is fanned around a centre vertex instead.
pub fn triangulate(ring: &[u8], mut emit: impl FnMut([u8; 3])) {
    let n = ring.len();
    let start = (0..n).find(|&s| {
        (2..n - 1)
            .all(|i| EDGE_FACES[ring[s] as usize] & EDGE_FACES[ring[(s + i) % n] as usize] == 0)
    });
    match start {
        Some(s) => {
            for i in 1..n - 1 {
                emit([ring[s], ring[(s + i) % n], ring[(s + i + 1) % n]]);
            }
        }
        None => {
            for i in 0..n {
                emit([ring[i], ring[(i + 1) % n], CENTRE]);
            }
        }
    }
}

/// The surface's loops in one cube. Inside is `value < 0`.
pub fn rings(v: &[f32; 8]) -> Rings {
    let mut out = Rings::default();
    let inside = |c: u8| v[c as usize] < 0.0;
    let mask = (0..8).filter(|&c| inside(c)).count();
    if mask == 0 || mask == 8 {
        return out;
    }
    // next[e]: the surface's boundary runs from edge e to edge next[e].
    let mut next = [u8::MAX; 12];
    for f in &FACES {
        // Crossings in walk order: (edge, entering the inside?)
        let mut xs = [(0u8, false); 4];
        let mut n = 0;
        for k in 0..4 {
            let (a, b) = (f[k], f[(k + 1) % 4]);
            if inside(a) != inside(b) {
                xs[n] = (edge_of(a, b), inside(b));
                n += 1;
            }
        }
        match n {
            2 => {
                let (s, e) = if xs[0].1 {
                    (xs[0].0, xs[1].0)
                } else {
                    (xs[1].0, xs[0].0)
                };
                next[s as usize] = e;
            }
            4 => {
                let s = if xs[0].1 { 0 } else { 1 };
                let x = |i: usize| xs[(s + i) % 4].0 as usize;
                // Products are exact in f64, and each side of the face sees the
                // same two products, so both cubes decide alike.
                let (mut pin, mut pout) = (1f64, 1f64);
                for &c in f {
                    if inside(c) {
                        pin *= f64::from(v[c as usize]);
                    } else {
                        pout *= f64::from(v[c as usize]);
                    }
                }
                if pin.abs() > pout.abs() {
                    // The saddle is inside: the inside corners are joined.
                    next[x(0)] = x(3) as u8;
                    next[x(2)] = x(1) as u8;
                } else {
                    next[x(0)] = x(1) as u8;
                    next[x(2)] = x(3) as u8;
                }
            }
            _ => {}
        }
    }
    let mut seen = [false; 12];
    let mut at = 0;
    for start in 0..12 {
        if next[start] == u8::MAX || seen[start] || out.count == 4 {
            continue;
        }
        let mut len = 0;
        let mut e = start;
        while e < 12 && !seen[e] {
            seen[e] = true;
            out.edges[at + len] = e as u8;
            len += 1;
            e = next[e] as usize;
        }
        out.lens[out.count] = len as u8;
        out.count += 1;
        at += len;
    }
    out
}

/// A block's share of the surface: vertices named by lattice edge
/// (`node index * 3 + axis`), and triangles over those names.
#[derive(Default)]
pub struct BlockMesh {
    pub verts: Vec<(u64, [f32; 3])>,
    pub tris: Vec<[u64; 3]>,
}

/// Vertices never sit closer than this fraction of a sample to a node, so no
/// triangle collapses to zero area.
const T_MIN: f64 = 0.01;

pub fn march_block(lat: &Lattice, f: &BlockField, clip: &Clip) -> BlockMesh {
    let mut out = BlockMesh::default();
    let cells = f.size.map(|s| s - 1);
    let mut vals = [0f32; 8];
    for z in 0..cells[2] {
        for y in 0..cells[1] {
            for x in 0..cells[0] {
                let mut any_in = false;
                let mut any_out = false;
                for (c, val) in vals.iter_mut().enumerate() {
                    let c = c as u32;
                    *val = f.at([x + (c & 1), y + (c >> 1 & 1), z + (c >> 2 & 1)]);
                    if *val < 0.0 {
                        any_in = true;
                    } else {
                        any_out = true;
                    }
                }
                if !(any_in && any_out) {
                    continue;
                }
                let base = [f.n0[0] + x, f.n0[1] + y, f.n0[2] + z];
                let mut key = [u64::MAX; 12];
                let mut pos = [[0f64; 3]; 12];
                let rs = rings(&vals);
                for (ring_no, ring) in rs.iter().enumerate() {
                    for &e in ring {
                        let c = edge_corner(e) as u32;
                        let axis = (e / 4) as usize;
                        let node = [
                            base[0] + (c & 1),
                            base[1] + (c >> 1 & 1),
                            base[2] + (c >> 2 & 1),
                        ];
                        let (va, vb) = (
                            f64::from(vals[c as usize]),
                            f64::from(vals[(c | 1 << axis) as usize]),
                        );
                        let mut p = lat.node_pos(node);
                        let len = lat.spacing[axis];
                        let (lo, hi) = (p[axis] + T_MIN * len, p[axis] + (1.0 - T_MIN) * len);
                        p[axis] = match clip.wall_on_edge(p[axis], len, axis) {
                            // Exactly on the wall, so smoothing knows it is there.
                            Some(w) => w.clamp(lo, hi),
                            None => (p[axis] + va / (va - vb) * len).clamp(lo, hi),
                        };
                        key[e as usize] = lat.node_index(node) * 3 + axis as u64;
                        pos[e as usize] = p;
                        out.verts.push((key[e as usize], p.map(|x| x as f32)));
                    }
                    // Named after the cube and the loop: no other cube has it.
                    let centre = 1 << 63 | lat.node_index(base) << 2 | ring_no as u64;
                    let mut made_centre = false;
                    triangulate(ring, |tri| {
                        if tri.contains(&CENTRE) && !made_centre {
                            made_centre = true;
                            let mut c = [0f64; 3];
                            for &e in ring {
                                for a in 0..3 {
                                    c[a] += pos[e as usize][a] / ring.len() as f64;
                                }
                            }
                            out.verts.push((centre, c.map(|x| x as f32)));
                        }
                        out.tris
                            .push(tri.map(|e| if e == CENTRE { centre } else { key[e as usize] }));
                    });
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn corner(c: u8) -> [i32; 3] {
        [(c & 1) as i32, (c >> 1 & 1) as i32, (c >> 2 & 1) as i32]
    }

    #[test]
    fn faces_wind_outwards_and_edges_round_trip() {
        for f in &FACES {
            let p: Vec<[i32; 3]> = f.iter().map(|&c| corner(c)).collect();
            let u: [i32; 3] = [0, 1, 2].map(|a| p[1][a] - p[0][a]);
            let w: [i32; 3] = [0, 1, 2].map(|a| p[2][a] - p[1][a]);
            let n = [
                u[1] * w[2] - u[2] * w[1],
                u[2] * w[0] - u[0] * w[2],
                u[0] * w[1] - u[1] * w[0],
            ];
            let centre: [i32; 3] = [0, 1, 2].map(|a| p.iter().map(|q| q[a]).sum::<i32>());
            // Outward: the normal points from the cube centre (2,2,2)/4 to the face.
            let out: i32 = (0..3).map(|a| n[a] * (2 * centre[a] - 4)).sum();
            assert!(out > 0, "{f:?}");
        }
        for e in 0..12u8 {
            let c = edge_corner(e);
            assert_eq!(edge_of(c, c | 1 << (e / 4)), e);
        }
    }

    /// Every one of the 256 sign patterns, with either decision on ambiguous
    /// faces, gives a surface whose boundary edges are exactly the face
    /// segments: each lies on the cube's faces and pairs with the neighbour.
    #[test]
    fn every_case_closes_within_the_cube() {
        for case in 1..255u32 {
            for bias in [0.5f32, 2.0] {
                let v: [f32; 8] = std::array::from_fn(|c| {
                    if case >> c & 1 == 1 {
                        -bias.powi(c as i32 % 3)
                    } else {
                        1.0
                    }
                });
                let mut edges: HashMap<(u8, u8), i32> = HashMap::new();
                let mut n = 0;
                let rs = rings(&v);
                let mut tris = Vec::new();
                for ring in rs.iter() {
                    assert!(ring.len() >= 3, "case {case}: loop {ring:?}");
                    triangulate(ring, |t| tris.push(t));
                }
                for t in tris {
                    n += 1;
                    for k in 0..3 {
                        let (a, b) = (t[k], t[(k + 1) % 3]);
                        assert_ne!(a, b);
                        *edges.entry((a.min(b), a.max(b))).or_default() +=
                            if a < b { 1 } else { -1 };
                    }
                }
                assert!(n > 0, "case {case}");
                // Interior (fan) edges cancel; what is left are the boundary
                // segments, each joining two edges on one common face.
                for (&(a, b), &c) in &edges {
                    if c == 0 {
                        // An inner edge joining two edges of one face could be
                        // drawn by the neighbouring cube too.
                        let shared = a != CENTRE
                            && b != CENTRE
                            && EDGE_FACES[a as usize] & EDGE_FACES[b as usize] != 0;
                        assert!(!shared, "case {case}: inner edge {a}-{b} lies on a face");
                        continue;
                    }
                    assert_eq!(c.abs(), 1, "case {case}: edge {a}-{b} used {c}");
                    let on_face = |e: u8| {
                        let (p, q) = (edge_corner(e), edge_corner(e) | 1 << (e / 4));
                        FACES
                            .iter()
                            .enumerate()
                            .filter(move |(_, f)| f.contains(&p) && f.contains(&q))
                            .map(|(i, _)| i)
                    };
                    assert!(
                        on_face(a).any(|fa| on_face(b).any(|fb| fa == fb)),
                        "case {case}: {a}-{b}"
                    );
                }
            }
        }
    }
}
