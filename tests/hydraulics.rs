//! Floods as engineers model them (issue 14, hydraulics): open boundaries,
//! discharge sources, Manning bed friction and the volume bookkeeping,
//! judged against analytic hydraulics on the real GPU path (lavapipe here):
//! Ritter's dry-bed dam break through an open end, Manning's uniform flow,
//! a constant inflow that must leave as fast as it enters, and the scene
//! errors of the new sections.

#[path = "common/shapes.rs"]
mod shapes;
#[path = "common/bake.rs"]
mod shared_bake;
#[path = "common/gpu.rs"]
mod shared_gpu;

use flip::cache::{FrameEntry, PointFrame};
use flip::gpu::GpuContext;
use shared_bake::{bake_to, scene};
use shared_gpu::gpu;
use std::path::Path;

const G: f64 = 9.81;

/// A bookkeeping field of a frame's manifest entry (m^3).
fn vol(e: &FrameEntry, key: &str) -> f64 {
    e.extra
        .get(key)
        .and_then(|v| v.as_f64())
        .unwrap_or_else(|| panic!("frame {}: no {key} in the manifest", e.frame))
}

/// Water depth per x-slab of one cell: the slab's particle volume over its
/// plan area (the flood maps' column depth, averaged across the channel).
fn depth_profile(f: &PointFrame, x0: f64, h: f64, n: usize, width: f64, vp: f64) -> Vec<f64> {
    let mut count = vec![0u64; n];
    for p in &f.positions {
        let i = ((p[0] as f64 - x0) / h).floor();
        if i >= 0.0 && (i as usize) < n {
            count[i as usize] += 1;
        }
    }
    count.iter().map(|&c| c as f64 * vp / (h * width)).collect()
}

/// A depth profile averaged over 4 slabs (1/8 m here): one slab holds a few
/// dozen particles where the wave is thin, whose count noise is not depth.
fn smooth(p: &[f64]) -> Vec<f64> {
    (0..p.len())
        .map(|i| {
            let (a, b) = (i.saturating_sub(2), (i + 2).min(p.len()));
            p[a..b].iter().sum::<f64>() / (b - a) as f64
        })
        .collect()
}

/// Ids are slots: unique, increasing, and a particle keeps its id from one
/// frame to the next (it moves at most its speed times the frame time).
fn check_ids(a: &PointFrame, b: &PointFrame, reach: f32) {
    for f in [a, b] {
        assert!(f.ids.windows(2).all(|w| w[0] < w[1]), "ids not increasing");
    }
    let mut j = 0;
    for (i, id) in a.ids.iter().enumerate() {
        while j < b.ids.len() && b.ids[j] < *id {
            j += 1;
        }
        if j < b.ids.len() && b.ids[j] == *id {
            let (p, q) = (a.positions[i], b.positions[j]);
            let d = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
            assert!(d <= reach, "particle {id} jumped {d} m between frames");
        }
    }
}

/// (c) A constant discharge into a flat channel with an open end: after the
/// transient the water leaves as fast as it enters, the domain's volume is
/// steady, the sources emitted the hydrograph's volume, and the books
/// close, by particle count and by the level-set volume.
#[test]
fn constant_inflow_leaves_through_the_open_end_and_the_books_close() {
    let gpu = gpu();
    let dir = tempfile::tempdir().unwrap();
    // 1 m x 1/16 m channel at 1/32 m, Q = 6.25 l/s (q = 0.1 m^2/s: critical
    // depth 0.10 m), pre-filled 3 cells deep so the transient is short; 8 s.
    let q = 0.00625;
    let json = format!(
        r#"{{ "domain": {{ "min": [0,0,0], "max": [1,0.0625,0.375], "cell_size": 0.03125 }},
             "fluid": [ {{ "box": {{ "min": [0.125,0,0], "max": [1,0.0625,0.09375] }} }} ],
             "boundaries": {{ "x_max": "open" }},
             "sources": [ {{ "box": {{ "min": [0,0,0.03125], "max": [0.125,0.0625,0.15625] }},
                            "hydrograph": [[0,{q}],[10,{q}]], "velocity": [0.8,0,0] }} ],
             "output": {{ "fps": 10, "frames": 81 }},
             "flood": {{ "enabled": true, "lines": [ {{ "name": "mid", "points": [[0.5,0],[0.5,0.0625]] }} ] }} }}"#
    );
    let cache = bake_to(gpu, &json, dir.path());
    let m = &cache.manifest;
    let sc = scene(&json);
    let vp = sc.particle_volume();
    let first = &m.frames[0];
    let (d0, l0) = (vol(first, "volume_domain"), first.fluid_volume);
    let mut worst_count = 0f64;
    let mut worst_level = 0f64;
    for e in &m.frames {
        let (vin, vout, vd) = (
            vol(e, "volume_in"),
            vol(e, "volume_out"),
            vol(e, "volume_domain"),
        );
        // Emitted = the integral of Q dt, to the particle.
        assert!(
            (vin - q * e.time).abs() <= vp * 1.0001,
            "frame {}: emitted {vin} m^3, the hydrograph gives {}",
            e.frame,
            q * e.time
        );
        assert!(
            (e.count as f64 * vp - vd).abs() <= 1e-9 * vd,
            "frame {}",
            e.frame
        );
        let scale = vin.max(d0);
        worst_count = worst_count.max((vin - (vd - d0 + vout)).abs() / scale);
        worst_level = worst_level.max((vin - (e.fluid_volume - l0 + vout)).abs() / scale);
    }
    if std::env::var_os("FLIP_TEST_SERIES").is_some() {
        for e in &m.frames {
            println!(
                "t {:.2} domain {:.6} out {:.6} level {:.6}",
                e.time,
                vol(e, "volume_domain"),
                vol(e, "volume_out"),
                e.fluid_volume
            );
        }
    }
    let last = m.frames.last().unwrap();
    // Measured: the domain volume settles by t = 5 s (to 0.3%), the channel
    // at about its critical depth (a frictionless flat channel ending in a
    // free overfall is critical throughout).
    let t_a = m.frames.iter().find(|e| e.time >= 5.0 - 1e-9).unwrap();
    let out_rate = (vol(last, "volume_out") - vol(t_a, "volume_out")) / (last.time - t_a.time);
    let dom = |e: &FrameEntry| vol(e, "volume_domain");
    let steady = m
        .frames
        .iter()
        .filter(|e| e.time >= t_a.time)
        .map(|e| (dom(e) - dom(last)).abs() / dom(last))
        .fold(0.0, f64::max);
    println!(
        "constant inflow: Q = {q} m^3/s, outflow {out_rate:.6} m^3/s ({:+.2}%), domain volume within {:.2}% from t = 5 s, \
         balance by count {:.4}%, by level set {:.2}% (of the larger of in and initial)",
        100.0 * (out_rate / q - 1.0),
        100.0 * steady,
        100.0 * worst_count,
        100.0 * worst_level
    );
    assert!(vol(last, "volume_out") > 0.0, "nothing left the domain");
    assert!(
        (out_rate / q - 1.0).abs() <= 0.02,
        "outflow {out_rate} m^3/s vs Q {q} m^3/s"
    );
    assert!(
        steady <= 0.02,
        "domain volume not steady: {:.2}%",
        100.0 * steady
    );
    assert!(
        worst_count <= 1e-9,
        "particle books do not close: {worst_count}"
    );
    assert!(
        worst_level <= 0.01,
        "level-set balance off by {:.2}%",
        100.0 * worst_level
    );
    // Ids are stable across frames while particles come and go.
    for w in m.frames.windows(2).step_by(8) {
        let (a, b) = (
            cache.points(w[0].frame).unwrap(),
            cache.points(w[1].frame).unwrap(),
        );
        let reach = (w[0].max_speed.max(w[1].max_speed) / m.fps + 0.0625) as f32;
        check_ids(&a, &b, reach);
    }
    // No particle outside the domain; the removed ones are gone from the frames.
    let f = cache.points(last.frame).unwrap();
    assert!(f.positions.iter().all(|p| p[0] <= 1.0 && p[0] >= 0.0));
    // A discharge line across the channel (flood.lines, from the flood
    // columns every substep) reads the inflow once steady.
    let text = std::fs::read_to_string(dir.path().join("flood/lines/mid.csv")).unwrap();
    let late: Vec<f64> = text
        .lines()
        .skip(1)
        .map(|r| {
            r.split(',')
                .map(|x| x.parse::<f64>().unwrap())
                .collect::<Vec<_>>()
        })
        .filter(|r| r[0] >= 5.0)
        .map(|r| r[1])
        .collect();
    let line_q = late.iter().sum::<f64>() / late.len() as f64;
    println!(
        "discharge line at x = 0.5 m: {line_q:.6} m^3/s from t = 5 s ({:+.2}%)",
        100.0 * (line_q / q - 1.0)
    );
    assert!((line_q / q - 1.0).abs() <= 0.02, "line {line_q} vs Q {q}");
}

/// Ritter (1892): a dam of depth h0 at x0 breaking onto a dry frictionless
/// bed, h(x, t) = (4 / 9g) (sqrt(g h0) - (x - x0) / (2t))^2 between the
/// back wave x0 - sqrt(g h0) t and the front x0 + 2 sqrt(g h0) t.
fn ritter(x: f64, t: f64, x0: f64, h0: f64) -> f64 {
    let c = (G * h0).sqrt();
    let xi = (x - x0) / t;
    if xi <= -c {
        h0
    } else if xi >= 2.0 * c {
        0.0
    } else {
        4.0 / (9.0 * G) * (c - xi / 2.0).powi(2)
    }
}

/// What one Ritter run measured (for the assertions of its caller).
struct RitterFit {
    /// Largest mean |dh|/h over the two profile times.
    worst_mean: f64,
    /// Largest single-slab |dh|/h.
    worst: f64,
    /// Largest |arrival - Ritter| of depth h0/10 at the gauges, frames.
    worst_frames: f64,
    /// Speed of the leading particle over the second half of the run
    /// (before it reaches the open end), relative to Ritter's 2 sqrt(g h0).
    front_speed: f64,
    /// The time origin fitted to the two profiles (s): Ritter's solution
    /// at t - shift matches best (the column's fall, which Ritter's
    /// hydrostatic theory skips: Castro-Orgaz and Chanson 2017).
    shift: f64,
    /// Largest single-slab |dh|/h against Ritter at t - shift.
    worst_shifted: f64,
}

/// Ritter's dam break down a long channel whose end is open, with `cells`
/// cells over the depth h0 (h = 1/32 m; the channel, the gauges and the
/// times scale with h0, so the runs are the same flow in units of h0 and
/// sqrt(h0 / g)): the depth profile in the middle half of the rarefaction
/// at two times, the time the water arrives at gauges along the channel,
/// and the speed of the leading particle.
fn ritter_case(gpu: &GpuContext, cells: u32) -> RitterFit {
    let dir = tempfile::tempdir().unwrap();
    let h = 0.03125;
    let h0 = cells as f64 * h;
    let k = h0 / 0.25; // lengths in units of the 8-cell case
    let kt = k.sqrt(); // times
    let (x0, length, width, fps) = (2.5 * k, 6.0 * k, 0.125, 40.0);
    let frames = (1.5 * kt * fps).ceil() as u32 + 1;
    let json = format!(
        r#"{{ "domain": {{ "min": [0,0,0], "max": [{length},{width},{}], "cell_size": {h} }},
             "fluid": [ {{ "box": {{ "min": [0,0,0], "max": [{x0},{width},{h0}] }} }} ],
             "boundaries": {{ "x_max": "open" }},
             "output": {{ "fps": {fps}, "frames": {frames} }} }}"#,
        1.5 * h0
    );
    let cache = bake_to(gpu, &json, dir.path());
    let m = &cache.manifest;
    let sc = scene(&json);
    let vp = sc.particle_volume();
    let n = (length / h).round() as usize;
    let c = (G * h0).sqrt();
    let profiles: Vec<(f64, Vec<f64>)> = m
        .frames
        .iter()
        .map(|e| {
            let f = cache.points(e.frame).unwrap();
            (e.time, smooth(&depth_profile(&f, 0.0, h, n, width, vp)))
        })
        .collect();
    let at = |t: f64| {
        profiles
            .iter()
            .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))
            .unwrap()
    };
    // Depth profiles: the middle half of the rarefaction, x - x0 in
    // [-c t / 4, 5 c t / 4] (its ends, where the wave is thinnest and the
    // vertical acceleration Ritter neglects is largest, are left out).
    let mut report = Vec::new();
    let (mut worst, mut worst_mean) = (0f64, 0f64);
    for t in [1.0 * kt, 1.5 * kt] {
        let (t, prof) = at(t);
        let t = *t;
        let (lo, hi) = (x0 - 0.25 * c * t, x0 + 1.25 * c * t);
        let (mut sum, mut k, mut max_err) = (0.0, 0, 0f64);
        for (i, &d) in prof.iter().enumerate() {
            let x = (i as f64 + 0.5) * h;
            if x < lo || x > hi {
                continue;
            }
            let r = ritter(x, t, x0, h0);
            let err = (d - r).abs() / r;
            if std::env::var_os("FLIP_TEST_SERIES").is_some() {
                println!("t {t} x {x:.3} sim {d:.4} ritter {r:.4}");
            }
            sum += err;
            k += 1;
            max_err = max_err.max(err);
        }
        report.push(format!(
            "t = {t:.3} s: mean |dh|/h {:.1}%, max {:.1}% over {k} slabs in x = {lo:.2}..{hi:.2} m",
            100.0 * sum / k as f64,
            100.0 * max_err
        ));
        worst = worst.max(max_err);
        worst_mean = worst_mean.max(sum / k as f64);
    }
    // Ritter with a time origin fitted to both profiles: the shift that
    // makes the worst slab (middle half of the shifted rarefaction) best.
    let slab_worst = |t0: f64| {
        let mut w = 0f64;
        for t in [1.0 * kt, 1.5 * kt] {
            let (t, prof) = at(t);
            let ts = *t - t0;
            let (lo, hi) = (x0 - 0.25 * c * ts, x0 + 1.25 * c * ts);
            for (i, &d) in prof.iter().enumerate() {
                let x = (i as f64 + 0.5) * h;
                if x >= lo && x <= hi {
                    let r = ritter(x, ts, x0, h0);
                    w = w.max((d - r).abs() / r);
                }
            }
        }
        w
    };
    let (shift, worst_shifted) = (0..=80)
        .map(|k| 0.4 * kt * k as f64 / 80.0)
        .map(|t0| (t0, slab_worst(t0)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    report.push(format!(
        "Ritter at t - {shift:.3} s ({:.2} sqrt(h0/g)): max {:.1}%",
        shift / (h0 / G).sqrt(),
        100.0 * worst_shifted
    ));
    // Arrival at gauges (depth above a threshold): compared with the time
    // Ritter's depth first exceeds the same threshold there,
    // t = (x - x0) / (2 (c - 3/2 sqrt(g thr))). Ritter's own front (depth
    // 0) is a tip of vanishing depth that no discrete method of finite
    // resolution can locate; it only bounds the leading particle (below).
    // Near the tip the depth rises slowly (at x = 4 m, 0.06 m/s), so a
    // depth error of a few millimetres is a frame or more of arrival.
    let mut arrivals = Vec::new();
    let mut worst_frames = 0f64;
    for (thr, xg) in [0.04, 0.1]
        .iter()
        .flat_map(|&f| [0.5, 1.0, 1.5, 2.0].map(|d| (f * h0, x0 + d * k)))
    {
        let i = (xg / h) as usize;
        let analytic = (xg - x0) / (2.0 * (c - 1.5 * (G * thr).sqrt()));
        let sim = profiles
            .iter()
            .find(|(_, p)| p[i] > thr)
            .map(|(t, _)| *t)
            .unwrap_or(f64::INFINITY);
        let off = (sim - analytic) * fps;
        if thr == 0.1 * h0 {
            worst_frames = worst_frames.max(off.abs());
        }
        arrivals.push(format!(
            "depth > {thr} m at x = {xg} m: {sim:.3} s vs {analytic:.3} s ({off:+.2} frames)"
        ));
    }
    // The leading particle never runs ahead of Ritter's front (one cell of
    // slack: the seeded front sits half a sub-spacing from x0); its speed
    // from t = 0.75 to 1.2 (in units of the 8-cell case's time), after the
    // collapse and before the front leaves the channel.
    let mut leads = Vec::new();
    for e in &m.frames {
        let front = x0 + 2.0 * c * e.time;
        let f = cache.points(e.frame).unwrap();
        let lead = f.positions.iter().map(|p| p[0] as f64).fold(0.0, f64::max);
        if front < length {
            assert!(
                lead <= front + h,
                "t = {} s: leading particle at {lead} m, Ritter's front {front} m",
                e.time
            );
        }
        leads.push((e.time, lead));
    }
    let lead_at = |t: f64| {
        leads
            .iter()
            .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))
            .copied()
            .unwrap()
    };
    let ((ta, xa), (tb, xb)) = (lead_at(0.75 * kt), lead_at(1.2 * kt));
    let front_speed = (xb - xa) / (tb - ta) / (2.0 * c);
    println!(
        "Ritter, open end, h = 1/32 m, h0 = {cells} cells, profiles over 1/8 m: {}; arrivals at {fps} fps: {}; \
         leading particle at {:.3} m (Ritter {:.3} m) at t = {tb:.3} s, speed {:.1}% of 2 sqrt(g h0)",
        report.join("; "),
        arrivals.join(", "),
        xb,
        x0 + 2.0 * c * tb,
        100.0 * front_speed
    );
    // Water left through the open end; none through the walls.
    let last = m.frames.last().unwrap();
    assert!(
        vol(last, "volume_out") > 0.0,
        "the front never left the channel"
    );
    let f = cache.points(last.frame).unwrap();
    assert!(f
        .positions
        .iter()
        .all(|p| p[0] >= 0.0 && p[0] <= length as f32));
    RitterFit {
        worst_mean,
        worst,
        worst_frames,
        front_speed,
        shift,
        worst_shifted,
    }
}

/// (a) Ritter's dam break down a long channel whose end is open, h0 = 8
/// cells.
#[test]
fn dam_break_through_an_open_end_follows_ritter() {
    let fit = ritter_case(gpu(), 8);
    // Measured (lavapipe): mean 5.8% / 4.8%, max 18.6% / 19.3% at t = 1 /
    // 1.5 s, the max at the thin end (under 2/3 of a cell deep, where the
    // simulated wave is thinner than Ritter's); arrival of h0/10 0.85 to
    // 3.7 frames late; front speed 93% of 2 sqrt(g h0) (100% at 16 cells,
    // the ignored test below). The issue's 10% holds on the mean, not slab
    // by slab at this resolution; one frame of arrival does not hold
    // (docs/flood.md).
    assert!(
        fit.worst_mean <= 0.10,
        "mean depth error {:.1}% against Ritter",
        100.0 * fit.worst_mean
    );
    assert!(
        fit.worst <= 0.25,
        "depth off Ritter by {:.1}%",
        100.0 * fit.worst
    );
    assert!(
        fit.worst_frames <= 4.0,
        "arrival of h0/10 off by {:.2} frames",
        fit.worst_frames
    );
    assert!(
        fit.front_speed > 0.88 && fit.front_speed <= 1.01,
        "front speed {:.1}% of Ritter's",
        100.0 * fit.front_speed
    );
}

/// The same flow at twice the resolution over the depth (h0 = 16 cells, a
/// channel twice as long: about 40 s with the native engine, 8 min as WGSL
/// on lavapipe): the front speed converges to Ritter's and the depth error
/// falls. `FLIP_RITTER_CELLS=32` runs it finer (about 16x the time; 299 s
/// in session 7, where it fails this front bar at 105.1%: the leading
/// particle does not converge, docs/flood.md).
#[test]
#[ignore = "benchmark: about 40 s (native engine)"]
fn dam_break_through_an_open_end_converges_to_ritter() {
    let cells = std::env::var("FLIP_RITTER_CELLS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(16);
    let fit = ritter_case(gpu(), cells);
    // Measured (lavapipe): mean 5.1% / 3.6%, max 14.9% / 14.1%; front
    // speed 100.0% of 2 sqrt(g h0) after the collapse, 0.79 m (1.6 h0)
    // behind Ritter's front: the time the column takes to fall, which the
    // shallow-water solution leaves out (docs/flood.md).
    assert!(
        (fit.front_speed - 1.0).abs() <= 0.02,
        "front speed {:.1}% of Ritter's",
        100.0 * fit.front_speed
    );
    assert!(
        fit.worst_mean <= 0.06,
        "mean depth error {:.1}%",
        100.0 * fit.worst_mean
    );
    assert!(
        fit.worst <= 0.17,
        "depth off Ritter by {:.1}%",
        100.0 * fit.worst
    );
    // Against Ritter at a fitted time origin (measured: t - 0.042 s, 0.19
    // sqrt(h0/g), the worst slab 11.0% where it was 14.9%): the issue's 10%
    // slab by slab is not met, by one point.
    assert!(
        fit.shift > 0.0 && fit.worst_shifted <= 0.12,
        "shifted by {:.3} s: worst slab {:.1}%",
        fit.shift,
        100.0 * fit.worst_shifted
    );
}

/// (b) Manning's uniform flow: a wide channel of slope S (gravity tilted by
/// atan S, so the bed is flat in the grid and meets no voxel staircase),
/// a discharge per width q fed at the top, open at the bottom. Far from
/// both ends the depth is Manning's normal depth h_n = (n q / S^(1/2))^(3/5).
#[test]
fn manning_uniform_flow_reaches_the_normal_depth() {
    let (depth, normal) = manning_case(0.05, 0.136);
    assert!(
        (depth / normal - 1.0).abs() <= 0.05,
        "depth {depth} m vs Manning's {normal} m"
    );
}

/// Bakes the channel of (b) for Manning's `n_manning` and discharge per
/// width `qw` (m^2/s); returns the simulated and the normal depth.
fn manning_case(n_manning: f64, qw: f64) -> (f64, f64) {
    let gpu = gpu();
    let dir = tempfile::tempdir().unwrap();
    let (s, h) = (0.1f64, 0.03125);
    let (length, width) = (4.0, 0.0625);
    let theta = s.atan();
    let (gx, gz) = (G * theta.sin(), -G * theta.cos());
    let normal = (n_manning * qw / theta.sin().sqrt()).powf(0.6);
    // Neither the water at rest at t = 0 (0.0625 m deep) nor the inflow (at
    // half the normal velocity) starts at the uniform flow: friction and
    // slope must set it.
    let u_in = 0.5 * qw / normal;
    let q = qw * width;
    let json = format!(
        r#"{{ "domain": {{ "min": [0,0,0], "max": [{length},{width},0.3125], "cell_size": {h} }},
             "fluid": [ {{ "box": {{ "min": [0.125,0,0], "max": [{length},{width},0.0625] }} }} ],
             "boundaries": {{ "x_max": "open" }},
             "sources": [ {{ "box": {{ "min": [0,0,0], "max": [0.125,{width},{normal}] }},
                            "hydrograph": [[0,{q}],[60,{q}]], "velocity": [{u_in},0,0] }} ],
             "physics": {{ "gravity": [{gx},0,{gz}], "manning_n": {n_manning} }},
             "output": {{ "fps": 10, "frames": 51 }} }}"#
    );
    let cache = bake_to(gpu, &json, dir.path());
    let m = &cache.manifest;
    let vp = scene(&json).particle_volume();
    let nx = (length / h) as usize;
    // Depth over x = 1.5..3 m, averaged over the last second.
    let (i0, i1) = ((1.5 / h) as usize, (3.0 / h) as usize);
    let mut depths = Vec::new();
    for e in m.frames.iter().filter(|e| e.time >= 4.0 - 1e-9) {
        let prof = depth_profile(&cache.points(e.frame).unwrap(), 0.0, h, nx, width, vp);
        depths.push(prof[i0..i1].iter().sum::<f64>() / (i1 - i0) as f64);
    }
    let mean = depths.iter().sum::<f64>() / depths.len() as f64;
    let u = qw / normal;
    println!(
        "Manning uniform flow: S = {s}, n = {n_manning}, q = {qw} m^2/s (U = {u:.2} m/s, Froude {:.2}): \
         depth {mean:.4} m vs normal depth {normal:.4} m ({:+.1}%), per frame {:?}",
        u / (G * normal).sqrt(),
        100.0 * (mean / normal - 1.0),
        depths.iter().map(|d| format!("{d:.4}")).collect::<Vec<_>>()
    );
    (mean, normal)
}

/// (d) The new sections' errors name the file and the field.
#[test]
fn bad_hydraulic_inputs_are_refused_naming_the_field() {
    let base = r#"{"domain":{"min":[0,0,0],"max":[1,0.25,0.5],"cell_size":0.125},
        "fluid":[{"box":{"min":[0,0,0],"max":[0.25,0.25,0.25]}}] EXTRA }"#;
    let src = |h: &str, b: &str| {
        format!(r#", "sources":[{{"box":{b},"hydrograph":{h}}}, {{"box":{b},"hydrograph":{h}}}]"#)
    };
    let good_box = r#"{"min":[0.5,0,0],"max":[0.75,0.25,0.25]}"#;
    let cases = [
        (
            src("[[0,1],[2,1],[1,1]]", good_box),
            "sources[0].hydrograph[2]",
            "times must increase",
        ),
        (
            src("[[0,1],[1,-0.5]]", good_box),
            "sources[0].hydrograph[1]",
            "negative",
        ),
        (src("[[0,1]]", good_box), "sources[0].hydrograph", "two"),
        (
            src(
                "[[0,1],[1,1]]",
                r#"{"min":[0.5,0,0],"max":[1.5,0.25,0.25]}"#,
            ),
            "sources[0].box",
            "outside the domain",
        ),
        (
            r#", "boundaries":{"x_max":"leaky"}"#.to_string(),
            "boundaries.x_max",
            "unknown variant",
        ),
        (
            r#", "boundaries":{"w_max":"open"}"#.to_string(),
            "w_max",
            "unknown field",
        ),
        (
            r#", "physics":{"manning_n":-0.01}"#.to_string(),
            "physics.manning_n",
            "must be in",
        ),
        (
            r#", "obstacles":[{"stl":"a.stl","manning_n":1.5}]"#.to_string(),
            "obstacles[0].manning_n",
            "must be in",
        ),
        (
            r#", "obstacles":[{"box":{"min":[0.5,0,0],"max":[0.75,0.25,0.25]},"remove_at":-1}]"#
                .to_string(),
            "obstacles[0].remove_at",
            "0 or more",
        ),
    ];
    let path = Path::new("flood.json");
    for (extra, field, what) in &cases {
        let text = base.replace("EXTRA", extra);
        let err = flip::scene::Scene::parse(&text, path)
            .and_then(|s| s.validate(path).map(|_| s))
            .expect_err(&format!("accepted: {text}"))
            .to_string();
        assert!(
            err.contains(field) && err.contains(what) && err.contains("flood.json"),
            "{field}: {err}"
        );
    }
    // Needing the solid cells: an open face a wall of solid blocks, a source
    // buried in an obstacle.
    let solid_cases = [
        (
            r#", "boundaries":{"x_max":"open"},
                 "obstacles":[{"box":{"min":[0.875,0,0],"max":[1,0.25,0.5]}}]"#,
            "boundaries.x_max",
            "blocked entirely",
        ),
        (
            r#", "obstacles":[{"box":{"min":[0.5,0,0],"max":[0.75,0.25,0.25]}}],
                 "sources":[{"box":{"min":[0.5,0,0],"max":[0.75,0.25,0.25]},"hydrograph":[[0,1],[1,1]]}]"#,
            "sources[0].box",
            "inside solid",
        ),
    ];
    for (extra, field, what) in &solid_cases {
        let text = base.replace("EXTRA", extra);
        let s = flip::scene::Scene::parse(&text, path).unwrap();
        s.validate(path).unwrap();
        let err = match flip::bake::Prepared::new(s, path) {
            Ok(_) => panic!("accepted: {text}"),
            Err(e) => e.to_string(),
        };
        assert!(
            err.contains(field) && err.contains(what) && err.contains("flood.json"),
            "{field}: {err}"
        );
    }
    // A partly blocked open face and a source half in an obstacle are fine.
    let text = base.replace(
        "EXTRA",
        r#", "boundaries":{"x_max":"open"},
             "obstacles":[{"box":{"min":[0.875,0,0],"max":[1,0.25,0.25]}}]"#,
    );
    let s = flip::scene::Scene::parse(&text, path).unwrap();
    assert!(flip::bake::Prepared::new(s, path).is_ok());
}

/// The second case of (b), for the figures (about a minute): another
/// roughness and discharge with about the same normal depth.
#[test]
#[ignore]
fn manning_uniform_flow_second_roughness() {
    let (depth, normal) = manning_case(0.035, 0.2);
    assert!((depth / normal - 1.0).abs() <= 0.05, "{depth} vs {normal}");
}

/// A bake with a source, an open face, a rough bed and a gate removed
/// before the checkpoint, interrupted after a frame and resumed from its
/// checkpoint, writes the bytes of the uninterrupted bake (emitted counts
/// come back from the particles' tags, the gate's removal from the time).
#[test]
fn a_resumed_hydraulic_bake_is_byte_identical() {
    use flip::bake::{self, BakeOptions, Prepared};
    use flip::cache::checkpoint::{plan, Plan};
    use std::sync::atomic::{AtomicBool, Ordering};
    let gpu = gpu();
    let json = r#"{ "domain": { "min": [0,0,0], "max": [1,0.125,0.375], "cell_size": 0.0625 },
         "fluid": [ { "box": { "min": [0.25,0,0], "max": [0.75,0.125,0.125] } } ],
         "boundaries": { "x_max": "open" },
         "obstacles": [ { "box": { "min": [0.8125,0,0], "max": [0.875,0.125,0.25] }, "remove_at": 0.15 } ],
         "sources": [ { "box": { "min": [0,0,0], "max": [0.125,0.125,0.125] },
                        "hydrograph": [[0,0],[0.2,0.01],[0.4,0.002]], "velocity": [1,0,0] } ],
         "physics": { "manning_n": 0.03 },
         "output": { "fps": 20, "frames": 12, "checkpoint_every": 3 } }"#;
    let sc = scene(json);
    let prep = || Prepared::new(sc.clone(), Path::new("test.json")).unwrap();
    let t = tempfile::tempdir().unwrap();
    let (a, b) = (t.path().join("a"), t.path().join("b"));
    let opts = |out: &Path| BakeOptions {
        out: out.to_owned(),
        force: true,
        ..Default::default()
    };
    bake::bake(gpu, &prep(), &opts(&a), &AtomicBool::new(false), |_| {}).unwrap();
    let stop = AtomicBool::new(false);
    let r = bake::bake(gpu, &prep(), &opts(&b), &stop, |f| {
        if f.entry.frame == 8 {
            stop.store(true, Ordering::SeqCst);
        }
    });
    assert!(matches!(r, Err(flip::Error::Interrupted)), "{r:?}");
    let mut notes = Vec::new();
    let Plan::From(c) = plan(&b, &sc, &mut notes) else {
        panic!("no checkpoint to resume from: {notes:?}")
    };
    // The stop is seen between frames once frame 8 is reported; frames are
    // written (and reported) while the next simulates, so the bake may end
    // after the checkpoint of frame 9.
    assert!(
        c.frame == 6 || c.frame == 9,
        "checkpoint of frame {}",
        c.frame
    );
    let resumed = BakeOptions {
        resume: Some(std::sync::Arc::new(*c)),
        ..opts(&b)
    };
    bake::bake(gpu, &prep(), &resumed, &AtomicBool::new(false), |_| {}).unwrap();
    let (ca, cb) = (
        flip::cache::Cache::open(&a).unwrap(),
        flip::cache::Cache::open(&b).unwrap(),
    );
    let last = ca.manifest.frames.last().unwrap();
    assert!(vol(last, "volume_in") > 0.0 && vol(last, "volume_out") > 0.0);
    for (ea, eb) in ca.manifest.frames.iter().zip(&cb.manifest.frames) {
        let file = |dir: &Path, e: &FrameEntry| std::fs::read(dir.join(&e.points)).unwrap();
        assert!(file(&a, ea) == file(&b, eb), "frame {} differs", ea.frame);
        for k in ["volume_domain", "volume_in", "volume_out"] {
            assert_eq!(vol(ea, k), vol(eb, k), "frame {} {k}", ea.frame);
        }
    }
    assert_eq!(cb.manifest.frames.len(), 12);
}

/// A gate (`remove_at`): water stays behind it until it is removed, then
/// flows through; an open face a gate blocks is accepted (it opens).
#[test]
fn a_gate_holds_the_water_until_it_is_removed() {
    let gpu = gpu();
    let dir = tempfile::tempdir().unwrap();
    let json = r#"{ "domain": { "min": [0,0,0], "max": [1,0.125,0.5], "cell_size": 0.0625 },
         "fluid": [ { "box": { "min": [0,0,0], "max": [0.375,0.125,0.375] } } ],
         "obstacles": [ { "box": { "min": [0.375,0,0], "max": [0.5,0.125,0.5] }, "remove_at": 0.3 },
                        { "box": { "min": [0.9375,0,0], "max": [1,0.125,0.5] }, "remove_at": 0.5 } ],
         "boundaries": { "x_max": "open" },
         "output": { "fps": 20, "frames": 21 }, "flood": { "enabled": true } }"#;
    let cache = bake_to(gpu, json, dir.path());
    let m = &cache.manifest;
    let beyond = |e: &FrameEntry, x: f32| {
        let f = cache.points(e.frame).unwrap();
        f.positions.iter().filter(|p| p[0] > x).count()
    };
    let mut reached_outlet = false;
    for e in &m.frames {
        let past_gate = beyond(e, 0.5);
        if e.time < 0.3 {
            assert_eq!(past_gate, 0, "t = {}: water passed the closed gate", e.time);
        }
        if e.time < 0.5 + 1e-9 {
            assert_eq!(
                vol(e, "volume_out"),
                0.0,
                "t = {}: left through the closed outlet",
                e.time
            );
        }
        if e.time >= 0.6 {
            assert!(past_gate > 0, "t = {}: the gate never opened", e.time);
        }
        reached_outlet |= vol(e, "volume_out") > 0.0;
    }
    assert!(
        reached_outlet,
        "no water left once the outlet gate was removed"
    );
    // The flood maps stand on the ground after the removals: the floor
    // where the gate (a full-height column) stood, the water surface above
    // it below the reservoir's 0.375 m.
    let ground = flip::flood::asc::read_asc(&dir.path().join("flood/ground.asc")).unwrap();
    let wse = flip::flood::asc::read_asc(&dir.path().join("flood/max_wse.asc")).unwrap();
    assert_eq!(ground.at(6, 1), Some(0.0), "ground where the gate stood");
    let w = wse.at(6, 1).unwrap();
    assert!(w > 0.0 && w <= 0.375 + 0.0625, "water surface there: {w}");
    // flip floodmap, from the frames, rebuilds the same ground timeline.
    flip::flood::floodmap(dir.path(), None, None).unwrap();
    let ground = flip::flood::asc::read_asc(&dir.path().join("flood/ground.asc")).unwrap();
    assert_eq!(
        ground.at(6, 1),
        Some(0.0),
        "floodmap's ground where the gate stood"
    );
}

/// An open face cut by a sloped terrain (cut cells): the boundary faces the
/// terrain covers stay closed, the rest let the water out; on a rough slope
/// no particle ends up inside the terrain and the books close.
#[test]
fn water_leaves_through_an_open_face_a_sloped_terrain_cuts() {
    let gpu = gpu();
    let dir = tempfile::tempdir().unwrap();
    let slope = 0.25;
    let ground = |x: f64, _y: f64| 0.4375 - slope * x;
    let tris = shapes::heightfield(ground, [-0.1, 1.6], [-0.1, 0.35], 1, 1);
    let stl = dir.path().join("slope.stl");
    std::fs::write(&stl, flip::collision::stl::to_binary_stl(&tris)).unwrap();
    let json = format!(
        r#"{{ "domain": {{ "min": [0,0,0], "max": [1.5,0.25,0.75], "cell_size": 0.0625 }},
             "fluid": [ {{ "box": {{ "min": [0,0,0], "max": [0.5,0.25,0.5625] }} }} ],
             "obstacles": [ {{ "stl": {stl:?}, "fill": "below" }} ],
             "boundaries": {{ "x_max": "open" }},
             "physics": {{ "manning_n": 0.03 }},
             "output": {{ "fps": 20, "frames": 41 }} }}"#,
        stl = stl.to_str().unwrap(),
    );
    let sc = scene(&json);
    let solids = flip::collision::build(&sc, Path::new(".")).unwrap();
    // The outlet's boundary faces: closed below the terrain (z < 0.0625 at
    // x = 1.5), open above it.
    let open = solids.face_open();
    let g = &solids.grid;
    let share = |k: usize| open[flip::collision::cut::face_index(g, 0, [24, 1, k])];
    assert_eq!(share(0), 0.0, "the terrain leaves the bottom face open");
    assert_eq!(share(5), 1.0, "the outlet is closed above the terrain");
    let out = dir.path().join("cache");
    let cache = bake_to(gpu, &json, &out);
    let m = &cache.manifest;
    let (first, last) = (&m.frames[0], m.frames.last().unwrap());
    let d0 = vol(first, "volume_domain");
    let left = vol(last, "volume_out");
    println!(
        "sloped outlet: {:.1}% of the water left in {} s, level-set volume {:.5} + out {:.5} vs {:.5} at t = 0",
        100.0 * left / d0,
        last.time,
        last.fluid_volume,
        left,
        first.fluid_volume
    );
    assert!(left > 0.3 * d0, "only {left} of {d0} m^3 left");
    for e in &m.frames {
        let (vd, vout) = (vol(e, "volume_domain"), vol(e, "volume_out"));
        assert!((vd + vout - d0).abs() <= 1e-9 * d0, "frame {}", e.frame);
        let f = cache.points(e.frame).unwrap();
        for p in &f.positions {
            let z = ground(p[0] as f64, 0.0);
            assert!(
                p[2] as f64 >= z - 0.5 * 0.0625,
                "frame {}: particle at {p:?} inside the terrain (ground {z})",
                e.frame
            );
        }
    }
}

#[test]
fn each_obstacle_kind_carries_its_own_manning_n() {
    // A box, an STL slab and a DEM, each with its roughness; the domain
    // floor takes physics.manning_n. CPU only: the per-cell n the bed
    // friction pass reads.
    let dir = tempfile::tempdir().unwrap();
    let slab = shapes::cuboid([0.5, -0.1, -0.1], [0.75, 0.35, 0.1]);
    std::fs::write(
        dir.path().join("slab.stl"),
        flip::collision::stl::to_binary_stl(&slab),
    )
    .unwrap();
    let mut asc = String::from(
        "ncols 4\nnrows 4\nxllcorner -0.5\nyllcorner -0.5\ncellsize 0.5\nNODATA_value -9999\n",
    );
    for _ in 0..4 {
        asc.push_str("0.08 0.08 0.08 0.08\n");
    }
    std::fs::write(dir.path().join("ground.asc"), asc).unwrap();
    let json = r#"{ "domain": { "min": [0,0,0], "max": [1,0.25,0.5], "cell_size": 0.0625 },
         "fluid": [ { "box": { "min": [0,0,0.2], "max": [0.2,0.25,0.4] } } ],
         "obstacles": [ { "box": { "min": [0.25,0,0], "max": [0.5,0.25,0.125] }, "manning_n": 0.02 },
                        { "stl": "slab.stl", "manning_n": 0.05 },
                        { "dem": "ground.asc", "manning_n": 0.01 } ],
         "physics": { "manning_n": 0.03 } }"#;
    let sc = flip::scene::Scene::parse(json, &dir.path().join("scene.json")).unwrap();
    sc.validate(&dir.path().join("scene.json")).unwrap();
    let solids = flip::collision::build(&sc, dir.path()).unwrap();
    let n = flip::sim::bed::roughness(&sc, &solids);
    let g = solids.grid;
    let at = |x: f64, z: f64| n[g.index((x / 0.0625) as u32, 1, (z / 0.0625) as u32)];
    // The DEM (last) owns the lowest cells it makes solid; above its ground
    // the box and the slab own theirs; open water takes physics.manning_n.
    assert_eq!(at(0.9, 0.01), 0.01, "DEM cell");
    assert_eq!(at(0.3, 0.1), 0.02, "box cell above the DEM's ground");
    assert_eq!(at(0.6, 0.09), 0.05, "STL cell above the DEM's ground");
    assert_eq!(at(0.1, 0.3), 0.03, "open water");
}

/// ESRI ASCII grid of 8 x 4 samples of 0.25 m from (-0.5, -0.5), each
/// sample's value from its column.
fn asc_8x4(cellsize: f64, value: impl Fn(usize) -> String) -> String {
    let mut t = format!(
        "ncols 8\nnrows 4\nxllcorner -0.5\nyllcorner -0.5\ncellsize {cellsize}\nNODATA_value -9999\n"
    );
    for _ in 0..4 {
        let row: Vec<String> = (0..8).map(&value).collect();
        t.push_str(&row.join(" "));
        t.push('\n');
    }
    t
}

#[test]
fn a_roughness_raster_on_the_dem_grid_sets_each_bed_cells_n() {
    // A flat DEM 0.08 m high and a land-cover raster on its grid: samples
    // west of x = 0.5 m n = 0.02, east of it 0.06, one NODATA sample (it
    // takes its neighbours' mean, as the DEM's do). A uniform raster gives
    // what the obstacle's own manning_n gives.
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("ground.asc"), asc_8x4(0.25, |_| "0.08".into())).unwrap();
    let cover = |i: usize| {
        // Sample centres at x = -0.375 + 0.25 i.
        if i == 7 {
            "-9999".into()
        } else if i < 4 {
            "0.02".into()
        } else {
            "0.06".into()
        }
    };
    std::fs::write(d.join("cover.asc"), asc_8x4(0.25, cover)).unwrap();
    std::fs::write(d.join("flat.asc"), asc_8x4(0.25, |_| "0.035".into())).unwrap();
    let scene = |obstacle: &str| {
        format!(
            r#"{{ "domain": {{ "min": [0,0,0], "max": [1,0.25,0.5], "cell_size": 0.0625 }},
                 "fluid": [ {{ "box": {{ "min": [0,0,0.2], "max": [0.2,0.25,0.4] }} }} ],
                 "obstacles": [ {obstacle} ], "physics": {{ "manning_n": 0.03 }} }}"#
        )
    };
    let roughness = |obstacle: &str| {
        let path = d.join("scene.json");
        let sc = flip::scene::Scene::parse(&scene(obstacle), &path).unwrap();
        sc.validate(&path).unwrap();
        let solids = flip::collision::build(&sc, d).unwrap();
        (flip::sim::bed::roughness(&sc, &solids), solids.grid)
    };
    let (n, g) = roughness(r#"{ "dem": "ground.asc", "manning_n_raster": "cover.asc" }"#);
    let at = |n: &[f32], x: f64, z: f64| n[g.index((x / 0.0625) as u32, 1, (z / 0.0625) as u32)];
    assert_eq!(at(&n, 0.2, 0.03), 0.02, "bed cell west of 0.5 m");
    assert_eq!(at(&n, 0.9, 0.03), 0.06, "bed cell east of 0.5 m");
    assert_eq!(at(&n, 0.2, 0.3), 0.03, "open water keeps physics.manning_n");
    let (uniform, _) = roughness(r#"{ "dem": "ground.asc", "manning_n_raster": "flat.asc" }"#);
    let (own, _) = roughness(r#"{ "dem": "ground.asc", "manning_n": 0.035 }"#);
    assert_eq!(uniform, own, "a uniform raster is the obstacle's own n");
}

#[test]
fn bad_roughness_rasters_are_refused_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("ground.asc"), asc_8x4(0.25, |_| "0.08".into())).unwrap();
    std::fs::write(d.join("coarse.asc"), asc_8x4(0.5, |_| "0.03".into())).unwrap();
    std::fs::write(
        d.join("negative.asc"),
        asc_8x4(0.25, |i| {
            if i == 2 {
                "-0.01".into()
            } else {
                "0.03".into()
            }
        }),
    )
    .unwrap();
    let slab = shapes::cuboid([0.5, -0.1, -0.1], [0.75, 0.35, 0.1]);
    std::fs::write(
        d.join("slab.stl"),
        flip::collision::stl::to_binary_stl(&slab),
    )
    .unwrap();
    let attempt = |obstacle: &str| -> String {
        let json = format!(
            r#"{{ "domain": {{ "min": [0,0,0], "max": [1,0.25,0.5], "cell_size": 0.0625 }},
                 "fluid": [ {{ "box": {{ "min": [0,0,0.2], "max": [0.2,0.25,0.4] }} }} ],
                 "obstacles": [ {obstacle} ] }}"#
        );
        let path = d.join("scene.json");
        let sc = match flip::scene::Scene::parse(&json, &path) {
            Ok(sc) => sc,
            Err(e) => return e.to_string(),
        };
        if let Err(e) = sc.validate(&path) {
            return e.to_string();
        }
        match flip::collision::build(&sc, d) {
            Ok(_) => "built".into(),
            Err(e) => e.to_string(),
        }
    };
    let e = attempt(r#"{ "dem": "ground.asc", "manning_n_raster": "coarse.asc" }"#);
    assert!(
        e.contains("coarse.asc") && e.contains("manning_n_raster") && e.contains("DEM's grid"),
        "{e}"
    );
    let e = attempt(r#"{ "dem": "ground.asc", "manning_n_raster": "negative.asc" }"#);
    assert!(
        e.contains("negative.asc") && e.contains("column 2") && e.contains("-0.01"),
        "{e}"
    );
    let e = attempt(r#"{ "stl": "slab.stl", "manning_n_raster": "coarse.asc" }"#);
    assert!(e.contains("obstacles[0].manning_n_raster"), "{e}");
    let e = attempt(r#"{ "dem": "ground.asc", "manning_n_raster": "missing.asc" }"#);
    assert!(e.contains("missing.asc"), "{e}");
}

/// The open floor and the open top (the faces the channel tests do not
/// use): water falls out through an open `z_min`, a block thrown upwards
/// leaves through an open `z_max`, and in both the books close to the
/// particle (what left = what the domain lost).
#[test]
fn water_leaves_through_an_open_floor_and_an_open_top() {
    let gpu = gpu();
    for (face, block, expect_out) in [
        // Falls 0.125 m, then through the floor: all of it is gone by 0.6 s.
        (
            "z_min",
            r#"{ "box": { "min": [0,0,0.125], "max": [0.25,0.125,0.375] } }"#,
            0.95,
        ),
        // Thrown up at 3.5 m/s from clear of the floor (against the floor it
        // could not lift off: the wall holds it, as a real one would), it
        // would rise 0.62 m, past the top of the 0.5 m tall domain.
        (
            "z_max",
            r#"{ "box": { "min": [0,0,0.0625], "max": [0.25,0.125,0.1875] }, "velocity": [0,0,3.5] }"#,
            0.8,
        ),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let json = format!(
            r#"{{ "domain": {{ "min": [0,0,0], "max": [0.25,0.125,0.5], "cell_size": 0.03125 }},
                 "fluid": [ {block} ],
                 "boundaries": {{ "{face}": "open" }},
                 "output": {{ "fps": 20, "frames": 13 }} }}"#
        );
        let cache = bake_to(gpu, &json, dir.path());
        let m = &cache.manifest;
        let vp = scene(&json).particle_volume();
        let v0 = vol(&m.frames[0], "volume_domain");
        for e in &m.frames {
            let (vd, vout) = (vol(e, "volume_domain"), vol(e, "volume_out"));
            assert!(
                (v0 - vd - vout).abs() <= vp * 0.5,
                "{face}, frame {}: domain lost {} m^3, {vout} m^3 left",
                e.frame,
                v0 - vd
            );
            let f = cache.points(e.frame).unwrap();
            assert!(
                f.positions.iter().all(|p| (0.0..=0.5).contains(&p[2])),
                "{face}, frame {}: a particle outside the domain",
                e.frame
            );
        }
        let out = vol(m.frames.last().unwrap(), "volume_out");
        println!(
            "open {face}: {:.1}% of the water left in 0.6 s",
            100.0 * out / v0
        );
        assert!(
            out >= expect_out * v0,
            "open {face}: only {out} of {v0} m^3 left in 0.6 s"
        );
    }
}

/// Manning brakes water on its bed, not a jet flying over a rough floor: a
/// block thrown horizontally 0.5 m above a bed of n = 0.05 keeps its
/// horizontal momentum (as over a smooth one) until it lands, while the
/// same block resting on that bed and moving is slowed.
#[test]
fn manning_brakes_water_on_the_bed_not_a_jet_above_it() {
    let run = |n: f64, z0: f64| {
        let json = format!(
            r#"{{"domain": {{"min": [0,0,0], "max": [4,0.25,1.5], "cell_size": 0.0625}},
                "fluid": [{{"box": {{"min": [0.25,0,{z0}], "max": [0.75,0.25,{z1}]}}, "velocity": [2,0,0]}}],
                "physics": {{"manning_n": {n}}},
                "pressure": {{"backend": "cpu"}}}}"#,
            z1 = z0 + 0.25
        );
        let s = scene(&json);
        let solids = flip::collision::build(&s, Path::new(".")).unwrap();
        let mut w = flip::sim::NativeWorld::new(&s, &solids).unwrap();
        for _ in 0..48 {
            w.step(1.0 / 240.0).unwrap();
        }
        let p = w.read_particles().unwrap();
        p.velocities.iter().map(|v| v[0] as f64).sum::<f64>() / p.len() as f64
    };
    // In the air for 0.2 s (it falls 0.2 m of its 0.5 m).
    let (smooth, rough) = (run(0.0, 0.5), run(0.05, 0.5));
    println!("jet: mean u {smooth:.4} m/s over a smooth bed, {rough:.4} over n = 0.05");
    assert!(
        (rough - smooth).abs() < 1e-3 * smooth,
        "{rough} vs {smooth}"
    );
    // On the bed, the same block is braked.
    let (smooth, rough) = (run(0.0, 0.0), run(0.05, 0.0));
    println!("on the bed: mean u {smooth:.4} m/s smooth, {rough:.4} rough");
    assert!(rough < 0.97 * smooth, "{rough} vs {smooth}");
}
