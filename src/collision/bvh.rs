//! Bounding-volume hierarchy over triangles for nearest-surface queries.
//! Scattering each triangle onto the cells around it does ~1000 distance
//! evaluations per cell once triangles are much smaller than cells (a 1M
//! triangle scan in a 256^3 grid); a best-first descent that prunes boxes
//! farther than the best hit so far needs a few dozen.

use super::sdf::closest_point;
use super::stl::{dot, sub, Triangle};
use rayon::prelude::*;

/// Triangles per leaf: small enough that leaves are tight, large enough
/// that the tree stays shallow.
const LEAF: usize = 4;

#[derive(Debug, Clone, Copy)]
struct Node {
    lo: [f64; 3],
    hi: [f64; 3],
    /// Leaf: first triangle in `order`; inner: index of the left child (the
    /// right child follows the left subtree, at `right`).
    first: u32,
    count: u32,
    right: u32,
}

pub struct Bvh<'a> {
    triangles: &'a [Triangle],
    nodes: Vec<Node>,
    /// Triangle indices in leaf order.
    order: Vec<u32>,
}

/// Nearest triangle to a point: its index, closest point and distance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nearest {
    pub triangle: u32,
    pub point: [f64; 3],
    pub distance: f64,
}

impl<'a> Bvh<'a> {
    pub fn build(triangles: &'a [Triangle]) -> Bvh<'a> {
        // The boxes themselves are partitioned (not indices into them), so
        // the build streams through memory instead of chasing indices.
        let mut boxes: Vec<Aabb> = triangles
            .par_iter()
            .enumerate()
            .map(|(i, t)| {
                let lo = [0, 1, 2].map(|a| t[0][a].min(t[1][a]).min(t[2][a]));
                let hi = [0, 1, 2].map(|a| t[0][a].max(t[1][a]).max(t[2][a]));
                Aabb {
                    lo,
                    hi,
                    centre: [0, 1, 2].map(|a| 0.5 * (lo[a] + hi[a])),
                    index: i as u32,
                }
            })
            .collect();
        let nodes = if triangles.is_empty() {
            Vec::new()
        } else {
            build_subtree(&mut boxes, 0)
        };
        let order = boxes.iter().map(|b| b.index).collect();
        Bvh {
            triangles,
            nodes,
            order,
        }
    }

    /// The nearest triangle within `max_distance` of `p`, if any.
    pub fn nearest(&self, p: [f64; 3], max_distance: f64) -> Option<Nearest> {
        self.nearest_from(p, max_distance, None)
    }

    /// Like [`Bvh::nearest`], starting from a guess (typically the previous
    /// cell's triangle): a close first bound prunes most of the descent.
    pub fn nearest_from(
        &self,
        p: [f64; 3],
        max_distance: f64,
        hint: Option<u32>,
    ) -> Option<Nearest> {
        if self.nodes.is_empty() {
            return None;
        }
        let mut best2 = max_distance * max_distance;
        let mut best: Option<(u32, [f64; 3])> = None;
        if let Some(t) = hint.filter(|&t| (t as usize) < self.triangles.len()) {
            let q = closest_point(p, &self.triangles[t as usize]);
            let e = sub(p, q);
            if dot(e, e) <= best2 {
                best2 = dot(e, e);
                best = Some((t, q));
            }
        }
        let mut stack: Vec<(u32, f64)> = Vec::with_capacity(64);
        stack.push((0, box_distance2(p, &self.nodes[0])));
        while let Some((n, d2)) = stack.pop() {
            if d2 > best2 {
                continue;
            }
            let node = &self.nodes[n as usize];
            if node.count > 0 {
                for &t in &self.order[node.first as usize..(node.first + node.count) as usize] {
                    let q = closest_point(p, &self.triangles[t as usize]);
                    let e = sub(p, q);
                    let e2 = dot(e, e);
                    if e2 <= best2 {
                        best2 = e2;
                        best = Some((t, q));
                    }
                }
            } else {
                let (l, r) = (n + 1, node.right);
                let dl = box_distance2(p, &self.nodes[l as usize]);
                let dr = box_distance2(p, &self.nodes[r as usize]);
                // Nearer child popped first.
                if dl < dr {
                    stack.push((r, dr));
                    stack.push((l, dl));
                } else {
                    stack.push((l, dl));
                    stack.push((r, dr));
                }
            }
        }
        best.map(|(triangle, point)| Nearest {
            triangle,
            point,
            distance: best2.sqrt(),
        })
    }
}

#[derive(Debug, Clone, Copy)]
struct Aabb {
    lo: [f64; 3],
    hi: [f64; 3],
    centre: [f64; 3],
    index: u32,
}

/// Subtrees at least this large build their halves in parallel.
const PARALLEL_BUILD: usize = 1 << 14;

/// Nodes of the subtree over `boxes` (which start at `offset` in the full
/// order), depth first so a left child directly follows its parent; `right`
/// indices are relative to the returned vector's start.
fn build_subtree(boxes: &mut [Aabb], offset: usize) -> Vec<Node> {
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    let (mut clo, mut chi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for b in boxes.iter() {
        for a in 0..3 {
            lo[a] = lo[a].min(b.lo[a]);
            hi[a] = hi[a].max(b.hi[a]);
            clo[a] = clo[a].min(b.centre[a]);
            chi[a] = chi[a].max(b.centre[a]);
        }
    }
    let leaf = Node {
        lo,
        hi,
        first: offset as u32,
        count: boxes.len() as u32,
        right: 0,
    };
    if boxes.len() <= LEAF {
        return vec![leaf];
    }
    // Median split along the centres' longest extent.
    let axis = (0..3)
        .max_by(|&a, &b| (chi[a] - clo[a]).total_cmp(&(chi[b] - clo[b])))
        .unwrap_or(0);
    let n = boxes.len();
    let mid = n / 2;
    boxes.select_nth_unstable_by(mid, |x, y| x.centre[axis].total_cmp(&y.centre[axis]));
    let (left, right) = boxes.split_at_mut(mid);
    let (l, r) = if n >= PARALLEL_BUILD {
        rayon::join(
            || build_subtree(left, offset),
            || build_subtree(right, offset + mid),
        )
    } else {
        (
            build_subtree(left, offset),
            build_subtree(right, offset + mid),
        )
    };
    let mut nodes = Vec::with_capacity(1 + l.len() + r.len());
    nodes.push(Node {
        count: 0,
        right: 1 + l.len() as u32,
        ..leaf
    });
    let shift = |base: u32| {
        move |mut node: Node| {
            if node.count == 0 {
                node.right += base;
            }
            node
        }
    };
    nodes.extend(l.into_iter().map(shift(1)));
    let base = nodes.len() as u32;
    nodes.extend(r.into_iter().map(shift(base)));
    nodes
}

fn box_distance2(p: [f64; 3], n: &Node) -> f64 {
    (0..3)
        .map(|a| {
            let e = (n.lo[a] - p[a]).max(0.0).max(p[a] - n.hi[a]);
            e * e
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::sdf::point_triangle_distance2;

    #[test]
    fn nearest_agrees_with_brute_force() {
        // A fan of triangles in scattered places and orientations.
        let tris: Vec<Triangle> = (0..300)
            .map(|i| {
                let f = i as f64;
                let c = [(f * 0.37).sin(), (f * 0.73).cos(), (f * 0.11).sin() * 0.5];
                [
                    c,
                    [c[0] + 0.05, c[1] + 0.01 * (f * 1.3).sin(), c[2]],
                    [c[0], c[1] + 0.04, c[2] + 0.03 * (f * 2.1).cos()],
                ]
            })
            .collect();
        let bvh = Bvh::build(&tris);
        for k in 0..200 {
            let g = k as f64;
            let p = [
                (g * 0.19).cos() * 1.2,
                (g * 0.31).sin() * 1.1,
                (g * 0.07).cos(),
            ];
            let brute = tris
                .iter()
                .map(|t| point_triangle_distance2(p, t))
                .fold(f64::INFINITY, f64::min)
                .sqrt();
            let hit = bvh.nearest(p, 10.0).unwrap();
            let hinted = bvh.nearest_from(p, 10.0, Some(k % 300)).unwrap();
            assert_eq!(hinted.distance, hit.distance);
            assert!(
                (hit.distance - brute).abs() < 1e-12,
                "{p:?}: {} vs {brute}",
                hit.distance
            );
            assert_eq!(bvh.nearest(p, brute * 0.99), None);
        }
    }
}
