//! What a frame's particles measure physically: liquid volume and energy.
//! One definition, used by the bake (manifest), `flip inspect` and tests.
//! Depends only on the grid: it is below every stage that reports figures.

use crate::grid::Grid;

/// Liquid volume inside the level set the solver's free surface uses
/// (phi = 1/2 - rho/rho0, sim/passes/lattice/common.wgsl), m^3.
///
/// rho is the particles' trilinear density at cell centres, mirrored back
/// at the domain walls and at solid cells (as the GPU splat does), and
/// rho0 the seeding density. A cell counts the share of it a flat surface
/// giving that density would fill: with the surface at u cells above the
/// centre, a trilinear splat reads r = C(u) ((1+u)^2/2 below the centre,
/// 1 - (1-u)^2/2 above), so the cell counts clamp(C^-1(r) + 1/2, 0, 1).
/// Exact for a flat free surface at any height, 1 inside, 0 in air.
///
/// Why not sum min(1, rho/rho0) (the measure before): mass is conserved,
/// so that sum stays at N/rho0 h^3 when the liquid expands; it only saw
/// compression. Here a compressed liquid (rho/rho0 = 1.2 over 0.83x the
/// cells) reads -17%, an expanded one +8.5% at 0.8, and a puffed-up
/// splash below half density reads as lost: the figure moves whenever the
/// liquid is not at rest density, whichever way (docs/method.md).
pub fn level_set_volume(
    positions: &[[f32; 3]],
    grid: &Grid,
    ppc: u32,
    solid: Option<&[u8]>,
    scale: Option<&[f32]>,
) -> f64 {
    let rho = density_parallel(positions, grid, solid);
    level_set_sum(rho, grid, ppc, scale)
}

/// The liquid of a frame in two parts, m^3: the **bulk** inside the level
/// set (as `level_set_volume`, of the bulk's particles only) and the
/// **spray** counted at its particles' rest volume (h^3 / ppc each).
///
/// Why two parts: a droplet thrown clear of the liquid is resolved by
/// fewer particles than a cell holds, so its density reads below half and
/// the level set counts it as lost, although no solver compressed it (the
/// 1/64 m dam break's rebound read -1.3% that way while the bulk's density
/// stayed at 0.99). Spray is a particle whose cell has no cell at or above
/// half density among its 26 neighbours or itself: farther than a cell
/// from the liquid's level set. The bulk still sees its own expansion and
/// compression (tests below); an explosion that turns bulk into spray shows
/// in `spray` (reported on its own in the manifest) and in the energy.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LiquidVolume {
    pub bulk: f64,
    pub spray: f64,
}

impl LiquidVolume {
    pub fn total(&self) -> f64 {
        self.bulk + self.spray
    }
}

/// See [`LiquidVolume`].
pub fn liquid_volume(
    positions: &[[f32; 3]],
    grid: &Grid,
    ppc: u32,
    solid: Option<&[u8]>,
    scale: Option<&[f32]>,
) -> LiquidVolume {
    // One splat of every particle serves both parts: the bulk's sums are
    // all particles' minus the spray's, exactly (integers), so the bulk's
    // level set reads what splatting the bulk alone gives, to the bit, for
    // the price of splatting the few spray particles instead of the bulk
    // again. (At res 64 no change in the figures' time was measurable: it
    // is the level set and the neighbourhood walk's; the splat saved grows
    // with the particles.)
    let mut sums = density_fixed(positions, grid, solid);
    let mut rho = from_fixed(&sums);
    if let Some(s) = scale {
        scale_density(&mut rho, s);
    }
    let half = 0.5 * ppc.max(1) as f64;
    let near = near_liquid(&rho, grid, half);
    let d = grid.dims.map(|n| n as i64);
    let spray: Vec<[f32; 3]> = positions
        .iter()
        .filter(|p| p.iter().all(|x| x.is_finite()))
        .filter(|p| {
            let c = [0, 1, 2].map(|a| {
                (((p[a] as f64 - grid.origin[a]) / grid.cell_size).floor() as i64)
                    .clamp(0, d[a] - 1) as u32
            });
            !near[grid.index(c[0], c[1], c[2])]
        })
        .copied()
        .collect();
    if !spray.is_empty() {
        for (t, sp) in sums.iter_mut().zip(density_fixed(&spray, grid, solid)) {
            *t -= sp;
        }
    }
    LiquidVolume {
        bulk: level_set_sum(from_fixed(&sums), grid, ppc, scale),
        spray: spray.len() as f64 * grid.cell_size.powi(3) / ppc.max(1) as f64,
    }
}

/// Cells at or beside (26 neighbours) a cell whose density is at least `half`.
fn near_liquid(rho: &[f64], grid: &Grid, half: f64) -> Vec<bool> {
    let [nx, ny, nz] = grid.dims.map(|n| n as i64);
    let mut near = vec![false; rho.len()];
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                if rho[grid.index(i as u32, j as u32, k as u32)] < half {
                    continue;
                }
                for c in (k - 1).max(0)..=(k + 1).min(nz - 1) {
                    for b in (j - 1).max(0)..=(j + 1).min(ny - 1) {
                        for a in (i - 1).max(0)..=(i + 1).min(nx - 1) {
                            near[grid.index(a as u32, b as u32, c as u32)] = true;
                        }
                    }
                }
            }
        }
    }
    near
}

fn level_set_sum(mut rho: Vec<f64>, grid: &Grid, ppc: u32, scale: Option<&[f32]>) -> f64 {
    let inv = 1.0 / ppc.max(1) as f64;
    // A cut cell (scale 1/fill, the GPU's reading) holds fill h^3 at most.
    let full: f64 = match scale {
        Some(s) => {
            scale_density(&mut rho, s);
            rho.iter()
                .zip(s)
                .map(|(&r, &k)| fill_fraction(r * inv) / k as f64)
                .sum()
        }
        None => rho.iter().map(|&r| fill_fraction(r * inv)).sum(),
    };
    full * grid.cell_size.powi(3)
}

/// Share of a cell below a flat surface whose trilinear density at the
/// cell centre reads `r` (relative to rest).
pub fn fill_fraction(r: f64) -> f64 {
    let r = r.clamp(0.0, 1.0);
    let u = if r <= 0.5 {
        (2.0 * r).sqrt() - 1.0
    } else {
        1.0 - (2.0 * (1.0 - r)).sqrt()
    };
    (u + 0.5).clamp(0.0, 1.0)
}

/// Trilinear particle count at cell centres, weight behind a wall or in a
/// solid cell mirrored back along the axis that put it there (p2g_scatter.wgsl).
pub fn density(positions: &[[f32; 3]], grid: &Grid, solid: Option<&[u8]>) -> Vec<f64> {
    let mut rho = vec![0f64; grid.cell_count()];
    for p in positions {
        splat(p, grid, solid, |i, w| rho[i] += w);
    }
    rho
}

/// |curl u| at each cell centre of a MAC grid's face velocities (`faces`:
/// the u, v, w grids back to back, `sim::params::face_counts`), 1/s: the
/// cell-centred velocity (the mean of each axis' two faces) differenced
/// centrally between the neighbours (one-sided at the grid's edge).
pub fn vorticity(faces: &[f32], grid: &Grid) -> Vec<f32> {
    let [nx, ny, nz] = grid.dims.map(|n| n as usize);
    let (nu, nv) = ((nx + 1) * ny * nz, nx * (ny + 1) * nz);
    let face = |a: usize, i: usize, j: usize, k: usize| -> f32 {
        match a {
            0 => faces[i + (nx + 1) * (j + ny * k)],
            1 => faces[nu + i + nx * (j + (ny + 1) * k)],
            _ => faces[nu + nv + i + nx * (j + ny * k)],
        }
    };
    let e = [[1, 0, 0], [0, 1, 0], [0, 0, 1]];
    let centre: Vec<[f32; 3]> = (0..nx * ny * nz)
        .map(|c| {
            let (i, j, k) = (c % nx, (c / nx) % ny, c / (nx * ny));
            [0, 1, 2]
                .map(|a| 0.5 * (face(a, i, j, k) + face(a, i + e[a][0], j + e[a][1], k + e[a][2])))
        })
        .collect();
    let h = grid.cell_size as f32;
    let dims = [nx, ny, nz];
    (0..nx * ny * nz)
        .map(|c| {
            let at = [c % nx, (c / nx) % ny, c / (nx * ny)];
            // d u_b / d x_a.
            let d = |a: usize, b: usize| -> f32 {
                let (lo, hi) = (at[a].saturating_sub(1), (at[a] + 1).min(dims[a] - 1));
                if hi == lo {
                    return 0.0;
                }
                let idx = |n: usize| {
                    let mut q = at;
                    q[a] = n;
                    q[0] + nx * (q[1] + ny * q[2])
                };
                (centre[idx(hi)][b] - centre[idx(lo)][b]) / ((hi - lo) as f32 * h)
            };
            let w = [d(1, 2) - d(2, 1), d(2, 0) - d(0, 2), d(0, 1) - d(1, 0)];
            (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt()
        })
        .collect()
}

/// Trilinear sample at `p` of a field at the cell centres (clamped into
/// the grid).
pub fn sample_cells(values: &[f32], grid: &Grid, p: [f32; 3]) -> f32 {
    let d = grid.dims.map(|n| n as i64);
    let g: [f64; 3] = [0, 1, 2].map(|a| {
        ((p[a] as f64 - grid.origin[a]) / grid.cell_size - 0.5).clamp(0.0, (d[a] - 1) as f64)
    });
    let b = [0, 1, 2].map(|a| (g[a].floor() as i64).min((d[a] - 2).max(0)));
    let mut s = 0.0f64;
    for k in 0..8i64 {
        let o = [k & 1, (k >> 1) & 1, (k >> 2) & 1];
        let mut w = 1.0;
        let mut c = [0u32; 3];
        for a in 0..3 {
            let f = g[a] - b[a] as f64;
            w *= if o[a] == 1 { f } else { 1.0 - f };
            c[a] = (b[a] + o[a]).min(d[a] - 1) as u32;
        }
        s += w * values[grid.index(c[0], c[1], c[2])] as f64;
    }
    s as f32
}

/// Fixed-point scale of `density_parallel`'s sums (2^32).
const FIXED: f64 = 4_294_967_296.0;
/// Most partial grids `density_parallel` keeps at once.
const MAX_PARTS: usize = 4;

/// `density` on the host's cores, for the per-frame figures: each thread
/// splats its share of the particles into a grid of its own in fixed point
/// (2^-32 of a particle), and integer sums do not depend on the order, so
/// the result is the same on any thread count (within 2^-33 per particle
/// of `density`). The serial f64 sums were 4-5% of a res-64 bake's wall
/// time (session 8). Start-up figures (the seeding's rest target) keep
/// `density`, so the simulation does not depend on this.
pub fn density_parallel(positions: &[[f32; 3]], grid: &Grid, solid: Option<&[u8]>) -> Vec<f64> {
    from_fixed(&density_fixed(positions, grid, solid))
}

/// `density_parallel`'s integer sums (2^-32 of a particle per unit), before
/// the conversion: sums of disjoint sets of particles add and subtract
/// exactly.
fn density_fixed(positions: &[[f32; 3]], grid: &Grid, solid: Option<&[u8]>) -> Vec<i64> {
    use rayon::prelude::*;
    let cells = grid.cell_count();
    let parts = rayon::current_num_threads().clamp(1, MAX_PARTS);
    let chunk = positions.len().div_ceil(parts).max(1);
    let grids: Vec<Vec<i64>> = positions
        .par_chunks(chunk)
        .map(|ps| {
            let mut g = vec![0i64; cells];
            for p in ps {
                // w in [0, 1]: + 0.5 and truncation round it (the
                // library `round` was a call per corner).
                splat(p, grid, solid, |i, w| g[i] += (w * FIXED + 0.5) as i64);
            }
            g
        })
        .collect();
    (0..cells)
        .into_par_iter()
        .with_min_len(4096)
        .map(|i| grids.iter().map(|g| g[i]).sum::<i64>())
        .collect()
}

fn from_fixed(sums: &[i64]) -> Vec<f64> {
    use rayon::prelude::*;
    sums.par_iter()
        .with_min_len(4096)
        .map(|&s| s as f64 / FIXED)
        .collect()
}

/// One particle's trilinear weights, `add(cell, weight)` per corner, each
/// corner behind a wall or in a solid cell mirrored back along the first
/// axis that frees it (else the particle's own cell). Non-finite positions
/// add nothing.
fn splat(p: &[f32; 3], grid: &Grid, solid: Option<&[u8]>, mut add: impl FnMut(usize, f64)) {
    let d = grid.dims.map(|n| n as i64);
    let blocked = |c: [i64; 3]| {
        (0..3).any(|a| c[a] < 0 || c[a] >= d[a])
            || solid.is_some_and(|s| s[grid.index(c[0] as u32, c[1] as u32, c[2] as u32)] != 0)
    };
    if !p.iter().all(|x| x.is_finite()) {
        return;
    }
    let g: [f64; 3] = [0, 1, 2].map(|a| (p[a] as f64 - grid.origin[a]) / grid.cell_size - 0.5);
    let b = g.map(|x| x.floor() as i64);
    let home = [0, 1, 2].map(|a| (((g[a] + 0.5).floor()) as i64).clamp(0, d[a] - 1));
    for k in 0..8i64 {
        let o = [k & 1, (k >> 1) & 1, (k >> 2) & 1];
        let mut w = 1.0;
        for a in 0..3 {
            let f = g[a] - b[a] as f64;
            w *= if o[a] == 1 { f } else { 1.0 - f };
        }
        let mut c = [b[0] + o[0], b[1] + o[1], b[2] + o[2]];
        if blocked(c) {
            let mut m = home;
            for a in 0..3 {
                let mut t = c;
                t[a] = b[a] + 1 - o[a];
                if !blocked(t) {
                    m = t;
                    break;
                }
            }
            c = m;
        }
        add(grid.index(c[0] as u32, c[1] as u32, c[2] as u32), w);
    }
}

/// Multiplies a splat by the cut cells' factors (`SolidField::density_scale`),
/// as cells_classify.wgsl does on the GPU.
pub fn scale_density(rho: &mut [f64], scale: &[f32]) {
    for (r, &s) in rho.iter_mut().zip(scale) {
        *r *= s as f64;
    }
}

/// Mechanical energy of a frame, joules.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Energy {
    /// 1/2 m sum |v|^2.
    pub kinetic: f64,
    /// -m sum g . x (world coordinates: the datum is the world origin).
    pub potential: f64,
}

/// Mass each particle carries: it was seeded as h^3 / ppc of liquid.
pub fn particle_mass(cell_size: f64, ppc: u32, density: f64) -> f64 {
    density * cell_size.powi(3) / ppc.max(1) as f64
}

/// Kinetic and potential energy of particles of mass `mass` under `gravity`.
pub fn energy(
    positions: &[[f32; 3]],
    velocities: &[[f32; 3]],
    mass: f64,
    gravity: [f64; 3],
) -> Energy {
    let (mut v2, mut gx) = (0f64, 0f64);
    for (p, v) in positions.iter().zip(velocities) {
        if !p.iter().chain(v.iter()).all(|x| x.is_finite()) {
            continue;
        }
        v2 += v.iter().map(|&x| (x as f64) * (x as f64)).sum::<f64>();
        gx += (0..3).map(|a| gravity[a] * p[a] as f64).sum::<f64>();
    }
    Energy {
        kinetic: 0.5 * mass * v2,
        potential: -mass * gx,
    }
}

#[cfg(test)]
mod vorticity_tests {
    use super::*;

    /// Solid-body rotation about z at rate w (u = -w y, v = w x): the
    /// vorticity is 2 w everywhere, a uniform flow's zero.
    #[test]
    fn solid_body_rotation_has_twice_its_rate() {
        let grid = Grid {
            origin: [0.0; 3],
            cell_size: 0.1,
            dims: [8, 8, 4],
        };
        let [nx, ny, nz] = [8usize, 8, 4];
        let (nu, nv, nw) = ((nx + 1) * ny * nz, nx * (ny + 1) * nz, nx * ny * (nz + 1));
        let w = 3.0f32;
        let mut faces = vec![0.0f32; nu + nv + nw];
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..=nx {
                    faces[i + (nx + 1) * (j + ny * k)] = -w * (j as f32 + 0.5) * 0.1;
                }
            }
            for j in 0..=ny {
                for i in 0..nx {
                    faces[nu + i + nx * (j + (ny + 1) * k)] = w * (i as f32 + 0.5) * 0.1;
                }
            }
        }
        let v = vorticity(&faces, &grid);
        assert!(
            v.iter().all(|&x| (x - 2.0 * w).abs() < 1e-4),
            "{:?}",
            &v[..8]
        );
        let s = sample_cells(&v, &grid, [0.33, 0.41, 0.2]);
        assert!((s - 2.0 * w).abs() < 1e-4);
        let uniform = vec![1.5f32; nu + nv + nw];
        assert!(vorticity(&uniform, &grid).iter().all(|&x| x.abs() < 1e-5));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn block(grid: &Grid, lo: [f64; 3], hi: [f64; 3], spacing: f64) -> Vec<[f32; 3]> {
        let n = [0, 1, 2].map(|a| ((hi[a] - lo[a]) / spacing).round() as usize);
        let mut out = Vec::new();
        for k in 0..n[2] {
            for j in 0..n[1] {
                for i in 0..n[0] {
                    let c = [i, j, k];
                    out.push(
                        [0, 1, 2].map(|a| {
                            (grid.origin[a] + lo[a] + (c[a] as f64 + 0.5) * spacing) as f32
                        }),
                    );
                }
            }
        }
        out
    }

    fn grid() -> Grid {
        Grid {
            origin: [0.0; 3],
            cell_size: 0.1,
            dims: [20, 10, 10],
        }
    }

    #[test]
    fn fill_fraction_inverts_the_flat_surface_splat() {
        for i in 0..=40 {
            let u = -1.0 + i as f64 * 0.05;
            let r = if u <= 0.0 {
                (1.0 + u).powi(2) / 2.0
            } else {
                1.0 - (1.0 - u).powi(2) / 2.0
            };
            let want = (u + 0.5).clamp(0.0, 1.0);
            assert!((fill_fraction(r) - want).abs() < 1e-12, "u {u}");
        }
    }

    /// The parallel fixed-point splat is the serial one to 2^-33 a particle,
    /// and the same bits on any thread count (walls and a solid cell
    /// mirroring included).
    #[test]
    fn parallel_density_is_the_serial_one_on_any_thread_count() {
        let g = grid();
        let mut p = block(&g, [0.0; 3], [1.0, 1.0, 0.5], 0.037);
        p.push([f32::NAN, 0.5, 0.5]);
        let mut solid = vec![0u8; g.cell_count()];
        solid[g.index(3, 4, 2)] = 1;
        let serial = density(&p, &g, Some(&solid));
        let on = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| density_parallel(&p, &g, Some(&solid)))
        };
        let (one, three) = (on(1), on(3));
        assert!(one
            .iter()
            .zip(&three)
            .all(|(a, b)| a.to_bits() == b.to_bits()));
        let worst = serial
            .iter()
            .zip(&one)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-8, "{worst}");
        assert!(serial.iter().sum::<f64>() > 0.99 * (p.len() - 1) as f64);
    }

    #[test]
    fn rest_block_reads_its_volume() {
        let g = grid();
        let p = block(&g, [0.0; 3], [1.0, 1.0, 0.5], 0.05);
        let v = level_set_volume(&p, &g, 8, None, None);
        assert!((v - 0.5).abs() < 0.01 * 0.5, "{v}");
    }

    #[test]
    fn expansion_and_compression_both_move_the_figure() {
        let g = grid();
        // Same particles spread over 1.25x the volume, or packed into 0.8x.
        let s = 0.05f64;
        let wide = block(&g, [0.0; 3], [1.0, 1.0, 0.5 * 1.25], s * 1.25f64.cbrt());
        let tight = block(&g, [0.0; 3], [1.0, 1.0, 0.4], s * 0.8f64.cbrt());
        let v_rest = level_set_volume(&block(&g, [0.0; 3], [1.0, 1.0, 0.5], s), &g, 8, None, None);
        let v_wide = level_set_volume(&wide, &g, 8, None, None);
        let v_tight = level_set_volume(&tight, &g, 8, None, None);
        assert!(
            v_wide > 1.05 * v_rest,
            "expansion read {v_wide} vs {v_rest}"
        );
        assert!(
            v_tight < 0.9 * v_rest,
            "compression read {v_tight} vs {v_rest}"
        );
    }

    #[test]
    fn spray_counts_at_rest_volume_and_the_bulk_still_sees_expansion() {
        let g = grid();
        let s = 0.05f64;
        let rest = block(&g, [0.0; 3], [1.0, 1.0, 0.5], s);
        let v0 = liquid_volume(&rest, &g, 8, None, None);
        assert_eq!(v0.spray, 0.0);
        assert!((v0.bulk - level_set_volume(&rest, &g, 8, None, None)).abs() < 1e-12);
        // 40 droplets of one particle each, two cells above the surface
        // and apart: the level set reads them as nothing, the split at
        // their rest volume (h^3 / 8 each).
        let mut wet = rest.clone();
        for n in 0..40 {
            let (i, j) = (n % 8, n / 8);
            wet.push([0.05 + 0.2 * i as f32 * 0.6, 0.05 + 0.2 * j as f32, 0.85]);
        }
        let v = liquid_volume(&wet, &g, 8, None, None);
        let drop = 0.1f64.powi(3) / 8.0;
        assert!((v.spray - 40.0 * drop).abs() < 1e-12, "{v:?}");
        assert!((v.bulk - v0.bulk).abs() < 1e-9, "{v:?} vs {v0:?}");
        assert!(level_set_volume(&wet, &g, 8, None, None) - v0.bulk < 0.1 * 40.0 * drop);
        // The bulk expanded by 1.25x or compressed to 0.8x still moves
        // the total (nothing of it is spray).
        let wide = block(&g, [0.0; 3], [1.0, 1.0, 0.5 * 1.25], s * 1.25f64.cbrt());
        let tight = block(&g, [0.0; 3], [1.0, 1.0, 0.4], s * 0.8f64.cbrt());
        let vw = liquid_volume(&wide, &g, 8, None, None);
        let vt = liquid_volume(&tight, &g, 8, None, None);
        assert_eq!((vw.spray, vt.spray), (0.0, 0.0));
        assert!(vw.total() > 1.05 * v0.total(), "{vw:?}");
        assert!(vt.total() < 0.9 * v0.total(), "{vt:?}");
    }

    #[test]
    fn obstacles_mirror_like_walls() {
        // The same block on the domain floor and on a one-cell solid slab
        // (the domain one cell deeper) reads the same volume.
        let g = grid();
        let floor = block(&g, [0.0; 3], [1.0, 1.0, 0.5], 0.05);
        let raised: Vec<[f32; 3]> = floor.iter().map(|p| [p[0], p[1], p[2] + 0.1]).collect();
        let mut solid = vec![0u8; g.cell_count()];
        for j in 0..10 {
            for i in 0..20 {
                solid[g.index(i, j, 0)] = 1;
            }
        }
        let a = level_set_volume(&floor, &g, 8, None, None);
        let b = level_set_volume(&raised, &g, 8, Some(&solid), None);
        assert!((a - b).abs() < 1e-6 * a, "{a} vs {b}");
    }

    #[test]
    fn energy_of_a_falling_particle() {
        let e = energy(
            &[[0.0, 0.0, 2.0]],
            &[[3.0, 0.0, -4.0]],
            2.0,
            [0.0, 0.0, -9.81],
        );
        assert!((e.kinetic - 25.0).abs() < 1e-12);
        assert!((e.potential - 2.0 * 9.81 * 2.0).abs() < 1e-9);
    }
}
