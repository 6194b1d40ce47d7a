//! Taubin smoothing (a shrinking Laplacian step then an inflating one, so the
//! mesh loses its marching-cubes terraces without losing volume) and
//! area-weighted vertex normals.

use rayon::prelude::*;

/// `lambda` and `mu` from Taubin (1995): pass band about 0.1 of the mesh's
/// frequencies, so the shape is kept and only sampling noise is removed.
const LAMBDA: f64 = 0.5;
const MU: f64 = -0.53;

/// Which coordinates of a vertex smoothing may move: a vertex on a domain
/// wall slides in the wall's plane; one on an obstacle stays put.
pub type Lock = u8;

/// Vertex neighbours in compressed rows.
pub struct Adjacency {
    pub start: Vec<u32>,
    pub nbr: Vec<u32>,
}

impl Adjacency {
    pub fn of(n_verts: usize, tris: &[[u32; 3]]) -> Adjacency {
        let mut pairs: Vec<u64> = tris
            .par_iter()
            .flat_map_iter(|t| {
                (0..3).flat_map(move |k| {
                    let (a, b) = (t[k] as u64, t[(k + 1) % 3] as u64);
                    [a << 32 | b, b << 32 | a]
                })
            })
            .collect();
        pairs.par_sort_unstable();
        pairs.dedup();
        let mut start = vec![0u32; n_verts + 1];
        for &p in &pairs {
            start[(p >> 32) as usize + 1] += 1;
        }
        for i in 0..n_verts {
            start[i + 1] += start[i];
        }
        Adjacency {
            start,
            nbr: pairs.iter().map(|&p| p as u32).collect(),
        }
    }
}

pub fn taubin(pos: &mut Vec<[f32; 3]>, tris: &[[u32; 3]], lock: &[Lock], passes: u32) {
    if passes == 0 || pos.is_empty() {
        return;
    }
    let adj = Adjacency::of(pos.len(), tris);
    let mut tmp = pos.clone();
    for _ in 0..passes {
        for f in [LAMBDA, MU] {
            tmp.par_iter_mut().enumerate().for_each(|(i, out)| {
                let (s, e) = (adj.start[i] as usize, adj.start[i + 1] as usize);
                let p = pos[i];
                *out = p;
                if e == s || lock[i] == 0b111 {
                    return;
                }
                let mut mean = [0f64; 3];
                for &j in &adj.nbr[s..e] {
                    for a in 0..3 {
                        mean[a] += f64::from(pos[j as usize][a]);
                    }
                }
                let n = (e - s) as f64;
                for a in 0..3 {
                    if lock[i] >> a & 1 == 0 {
                        let pa = f64::from(p[a]);
                        out[a] = (pa + f * (mean[a] / n - pa)) as f32;
                    }
                }
            });
            std::mem::swap(pos, &mut tmp);
        }
    }
}

/// Area-weighted normals; triangles are wound so these point out of the liquid.
pub fn vertex_normals(pos: &[[f32; 3]], tris: &[[u32; 3]]) -> Vec<[f32; 3]> {
    let mut acc = vec![[0f64; 3]; pos.len()];
    for t in tris {
        let n = face_normal(pos, t);
        for &v in t {
            for a in 0..3 {
                acc[v as usize][a] += n[a];
            }
        }
    }
    acc.into_iter()
        .map(|n| {
            let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            if len > 0.0 && len.is_finite() {
                n.map(|x| (x / len) as f32)
            } else {
                [0.0, 0.0, 1.0]
            }
        })
        .collect()
}

/// Twice the triangle's area times its unit normal.
pub fn face_normal(pos: &[[f32; 3]], t: &[u32; 3]) -> [f64; 3] {
    let p = t.map(|i| pos[i as usize].map(f64::from));
    let u = [0, 1, 2].map(|a| p[1][a] - p[0][a]);
    let w = [0, 1, 2].map(|a| p[2][a] - p[0][a]);
    [
        u[1] * w[2] - u[2] * w[1],
        u[2] * w[0] - u[0] * w[2],
        u[0] * w[1] - u[1] * w[0],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A flat sheet with one spike: smoothing flattens the spike, leaves the
    /// sheet's mean height where it was, and does not move a locked vertex.
    #[test]
    fn taubin_removes_noise_keeps_the_level_and_respects_locks() {
        let n = 9u32;
        let mut pos: Vec<[f32; 3]> = (0..n * n)
            .map(|i| [(i % n) as f32, (i / n) as f32, 0.0])
            .collect();
        let mut tris = Vec::new();
        for y in 0..n - 1 {
            for x in 0..n - 1 {
                let v = y * n + x;
                tris.push([v, v + 1, v + n + 1]);
                tris.push([v, v + n + 1, v + n]);
            }
        }
        let spike = (4 * n + 4) as usize;
        pos[spike][2] = 1.0;
        let mut lock = vec![0; pos.len()];
        lock[0] = 0b111;
        pos[0][2] = 0.5;
        let mean_before: f32 = pos.iter().map(|p| p[2]).sum::<f32>() / pos.len() as f32;
        taubin(&mut pos, &tris, &lock, 4);
        assert_eq!(pos[0], [0.0, 0.0, 0.5]);
        assert!(pos[spike][2] < 0.5, "spike still at {}", pos[spike][2]);
        let mean_after: f32 = pos.iter().map(|p| p[2]).sum::<f32>() / pos.len() as f32;
        assert!(
            (mean_after - mean_before).abs() < 0.02,
            "{mean_before} -> {mean_after}"
        );
        let nrm = vertex_normals(&pos, &tris);
        assert!(
            nrm[(2 * n + 6) as usize][2] > 0.9,
            "{:?}",
            nrm[(2 * n + 6) as usize]
        );
    }
}
