//! The members' flood rasters reduced cell by cell: the probability that
//! the maximum depth exceeds each listed depth, and quantiles of maximum
//! depth and of arrival time.
//!
//! Definitions (docs/ensembles.md): with n members,
//! - `P(max depth > d)` = (members whose max depth > d) / n;
//! - the q-quantile is the empirical distribution's inverse (Hyndman & Fan
//!   1996, type 1): the smallest member value v with at least q n members
//!   at or below v, so every mapped value is one a member produced, and a
//!   cell reached by fewer than q n members has no q-quantile of arrival
//!   (NODATA: it stays dry in more than 1 - q of the members).
//!
//! A member's NODATA depth is a dry cell (0 m); its NODATA arrival, never
//! reached (+infinity).

use crate::error::EnsembleError;
use crate::flood::asc::{read_asc, AscGrid};
use crate::flood::raster::NODATA;
use std::path::Path;

/// One member's rasters, south row first (the writers' order).
#[derive(Debug, Clone)]
pub struct MemberRasters {
    pub max_depth: Vec<f32>,
    pub arrival: Vec<f32>,
}

/// Where the members' rasters sit and what they share.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    pub ncols: usize,
    pub nrows: usize,
    pub lower_left: [f64; 2],
    pub cell_size: f64,
}

/// `g`'s values south row first, its NODATA as ours.
pub fn south_first(g: &AscGrid) -> Vec<f32> {
    let mut out = Vec::with_capacity(g.ncols * g.nrows);
    for j in 0..g.nrows {
        for i in 0..g.ncols {
            let v = g.at(i, j).unwrap_or(g.nodata);
            out.push(if v == g.nodata { NODATA } else { v as f32 });
        }
    }
    out
}

fn frame_of(g: &AscGrid) -> Frame {
    Frame {
        ncols: g.ncols,
        nrows: g.nrows,
        lower_left: [g.xllcorner, g.yllcorner],
        cell_size: g.cellsize,
    }
}

/// Reads a member's `max_depth.asc` and `arrival_time.asc` from its flood
/// folder, checking both against `frame` (the first member's) when given.
pub fn read_member(
    flood: &Path,
    frame: Option<&Frame>,
) -> Result<(Frame, MemberRasters), EnsembleError> {
    let mut grids = Vec::new();
    for name in ["max_depth.asc", "arrival_time.asc"] {
        let path = flood.join(name);
        let g = read_asc(&path)?;
        let f = frame_of(&g);
        let want = frame
            .cloned()
            .or_else(|| grids.first().map(|(f, _): &(Frame, _)| f.clone()));
        if let Some(want) = want {
            if f != want {
                return Err(EnsembleError::Raster {
                    path,
                    message: format!(
                        "{} x {} cells of {} m at ({}, {}), but the ensemble's rasters are {} x {} of {} m at ({}, {}): members must share the domain and cell size",
                        f.ncols, f.nrows, f.cell_size, f.lower_left[0], f.lower_left[1],
                        want.ncols, want.nrows, want.cell_size, want.lower_left[0], want.lower_left[1]
                    ),
                });
            }
        }
        grids.push((f, south_first(&g)));
    }
    let (frame, max_depth) = grids.remove(0);
    let (_, arrival) = grids.remove(0);
    Ok((frame, MemberRasters { max_depth, arrival }))
}

/// The reduced maps, each south row first.
#[derive(Debug, Clone, PartialEq)]
pub struct Reduced {
    /// (d, P(max depth > d)) per listed depth.
    pub exceedance: Vec<(f64, Vec<f32>)>,
    /// (q, max depth q-quantile) per listed quantile.
    pub depth_quantiles: Vec<(f64, Vec<f32>)>,
    /// (q, arrival-time q-quantile, NODATA where fewer than q n arrive).
    pub arrival_quantiles: Vec<(f64, Vec<f32>)>,
}

/// Index of the type-1 q-quantile in `n` sorted values: ceil(q n) - 1.
pub fn quantile_rank(q: f64, n: usize) -> usize {
    ((q * n as f64).ceil() as usize).clamp(1, n) - 1
}

/// Reduces `members` (at least one, all on one frame).
pub fn reduce(members: &[MemberRasters], depths: &[f64], quantiles: &[f64]) -> Reduced {
    let n = members.len();
    let cells = members.first().map_or(0, |m| m.max_depth.len());
    let mut exceedance: Vec<(f64, Vec<f32>)> =
        depths.iter().map(|d| (*d, vec![0.0; cells])).collect();
    let mut dq: Vec<(f64, Vec<f32>)> = quantiles.iter().map(|q| (*q, vec![0.0; cells])).collect();
    let mut aq: Vec<(f64, Vec<f32>)> = quantiles.iter().map(|q| (*q, vec![0.0; cells])).collect();
    let ranks: Vec<usize> = quantiles.iter().map(|q| quantile_rank(*q, n)).collect();
    let mut depth = vec![0.0f32; n];
    let mut arrival = vec![0.0f32; n];
    for c in 0..cells {
        for (k, m) in members.iter().enumerate() {
            let d = m.max_depth[c];
            depth[k] = if d == NODATA { 0.0 } else { d };
            let a = m.arrival[c];
            arrival[k] = if a == NODATA { f32::INFINITY } else { a };
        }
        for (d, map) in &mut exceedance {
            let over = depth.iter().filter(|x| **x as f64 > *d).count();
            map[c] = (over as f64 / n as f64) as f32;
        }
        depth.sort_by(f32::total_cmp);
        arrival.sort_by(f32::total_cmp);
        for (i, r) in ranks.iter().enumerate() {
            dq[i].1[c] = depth[*r];
            let a = arrival[*r];
            aq[i].1[c] = if a.is_finite() { a } else { NODATA };
        }
    }
    Reduced {
        exceedance,
        depth_quantiles: dq,
        arrival_quantiles: aq,
    }
}

/// A number for a file name: `0.1`, `2.5`, `50` (no trailing zeros).
pub fn tag(x: f64) -> String {
    let s = format!("{x:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

/// The map files' stems, in [`Reduced`]'s order: `p_depth_gt_0.1`,
/// `max_depth_p50`, `arrival_time_p5`.
pub fn stems(depths: &[f64], quantiles: &[f64]) -> Vec<String> {
    let mut out: Vec<String> = depths
        .iter()
        .map(|d| format!("p_depth_gt_{}", tag(*d)))
        .collect();
    out.extend(
        quantiles
            .iter()
            .map(|q| format!("max_depth_p{}", tag(q * 100.0))),
    );
    out.extend(
        quantiles
            .iter()
            .map(|q| format!("arrival_time_p{}", tag(q * 100.0))),
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn member(depth: &[f32], arrival: &[f32]) -> MemberRasters {
        MemberRasters {
            max_depth: depth.to_vec(),
            arrival: arrival.to_vec(),
        }
    }

    #[test]
    fn exceedance_and_type_1_quantiles_by_hand() {
        // One cell, four members: depths 0, 0.2, 0.6, 1.5; arrivals never,
        // 30, 20, 10 s.
        let ms = [
            member(&[0.0], &[NODATA]),
            member(&[0.2], &[30.0]),
            member(&[0.6], &[20.0]),
            member(&[1.5], &[10.0]),
        ];
        let r = reduce(&ms, &[0.1, 0.5, 2.0], &[0.05, 0.5, 0.75, 0.95]);
        let p: Vec<f32> = r.exceedance.iter().map(|(_, m)| m[0]).collect();
        assert_eq!(p, vec![0.75, 0.5, 0.0]);
        // ranks ceil(q 4) - 1: 0, 1, 2, 3
        let dq: Vec<f32> = r.depth_quantiles.iter().map(|(_, m)| m[0]).collect();
        assert_eq!(dq, vec![0.0, 0.2, 0.6, 1.5]);
        let aq: Vec<f32> = r.arrival_quantiles.iter().map(|(_, m)| m[0]).collect();
        assert_eq!(aq, vec![10.0, 20.0, 30.0, NODATA]);
    }

    #[test]
    fn a_nodata_depth_is_dry_and_file_names_carry_their_numbers() {
        let ms = [member(&[NODATA], &[NODATA]), member(&[1.0], &[5.0])];
        let r = reduce(&ms, &[0.5], &[0.5]);
        assert_eq!(r.exceedance[0].1[0], 0.5);
        assert_eq!(r.depth_quantiles[0].1[0], 0.0);
        // half the members arrive (at 5 s): the median arrival is 5 s
        assert_eq!(r.arrival_quantiles[0].1[0], 5.0);
        assert_eq!(
            stems(&[0.1, 1.0], &[0.05, 0.5]),
            vec![
                "p_depth_gt_0.1",
                "p_depth_gt_1",
                "max_depth_p5",
                "max_depth_p50",
                "arrival_time_p5",
                "arrival_time_p50"
            ]
        );
    }
}
