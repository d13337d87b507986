//! Volumes of point objects: the solid between the points' upper envelope and the base plane,
//! closed by vertical sides (SPEC §5.7 "volume via a sealed surface").
//!
//! In a horizontal frame `(u, v)` (u along the points' principal horizontal axis) with `h`
//! the vertical height above the base plane (`h = n·(p − p₀) / (n·up)`), the footprint `[v_min, v_max]` is cut into strips of width
//! close to `cell_m`, aligned to the extreme points so the outer sides are exact. In each
//! strip the upper envelope is the highest point of every `cell_m`-long bin along u; the
//! strip's cross-section is the trapezoid integral of that envelope from the strip's first to
//! its last point. The volume is `Σ width · area`; a strip without points takes the mean of
//! its neighbours. This equals sealing the envelope with vertical curtains and a base cap,
//! which is exact for objects with vertical sides and a top that is a function over the base
//! (merlons, parapets, steps); overhangs are filled in.

use nalgebra::Vector3;

use super::geometry::{Plane, mean, principal_axes};
use super::volume::VolumeResult;

/// Default cell size in mean point spacings over the footprint: the highest point of a
/// cell stands for its whole width, so larger cells overstate sloped tops (3 spacings read
/// the demo's merlons 2–11 % high, 1.5 spacings within ±2 %), while empty cells are
/// bridged by their neighbours.
const CELL_SPACINGS: f64 = 1.5;

/// Height-field volume of points over `base`, with vertical columns along `up` (see the
/// module docs). `cell_m = None` picks
/// 1.5 times the mean point spacing over the footprint, bounded to 1/100 … 1/8 of the
/// smaller footprint side.
pub fn heightfield_volume(
    points: &[Vector3<f64>],
    base: &Plane,
    up: &Vector3<f64>,
    cell_m: Option<f64>,
) -> VolumeResult {
    let fallback = VolumeResult {
        volume_m3: 0.0,
        centroid: mean(points).unwrap_or_else(Vector3::zeros),
        inverted: false,
    };
    let n = base.normal;
    let Some(up) = up.try_normalize(1e-12) else {
        return fallback;
    };
    let cos = n.dot(&up);
    if cos < 1e-6 {
        return fallback;
    }
    let flat: Vec<Vector3<f64>> = points.iter().map(|p| p - up * p.dot(&up)).collect();
    let Some((axes, _)) = principal_axes(&flat) else {
        return fallback;
    };
    let Some(eu) = (axes[0] - up * axes[0].dot(&up)).try_normalize(1e-9) else {
        return fallback;
    };
    let ev = up.cross(&eu);
    let local: Vec<[f64; 3]> = points
        .iter()
        .map(|p| {
            let d = p - base.point;
            [d.dot(&eu), d.dot(&ev), d.dot(&n) / cos]
        })
        .collect();
    let range = |a: usize| {
        local
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
                (l.min(p[a]), h.max(p[a]))
            })
    };
    let ((u0, u1), (v0, v1)) = (range(0), range(1));
    let (du, dv) = (u1 - u0, v1 - v0);
    if !(du > 0.0 && dv > 0.0) {
        return fallback;
    }
    let spacing = (du * dv / points.len() as f64).sqrt();
    let small = du.min(dv);
    let cell = cell_m
        .filter(|c| *c > 0.0)
        .unwrap_or((CELL_SPACINGS * spacing).clamp(small / 100.0, small / 8.0));
    let n_strips = ((dv / cell).round() as usize).clamp(1, 100_000);
    let width = dv / n_strips as f64;
    let mut strips: Vec<Vec<[f64; 3]>> = vec![Vec::new(); n_strips];
    for p in &local {
        let s = (((p[1] - v0) / width) as usize).min(n_strips - 1);
        strips[s].push(*p);
    }
    // (area, ∫h·u, ∫h²/2) per strip, None when empty.
    let sections: Vec<Option<[f64; 3]>> = strips.iter().map(|s| section(s, cell)).collect();
    let mut volume = 0.0;
    let mut moment = [0.0; 3];
    for (k, sec) in sections.iter().enumerate() {
        let sec = sec.or_else(|| neighbour_mean(&sections, k));
        let Some([area, hu, hh]) = sec else {
            continue;
        };
        let vc = v0 + (k as f64 + 0.5) * width;
        volume += width * area;
        moment[0] += width * hu;
        moment[1] += width * area * vc;
        moment[2] += width * hh;
    }
    if volume.abs() < 1e-15 {
        return fallback;
    }
    let c = moment.map(|m| m / volume);
    // The base under (u, v) lies at −(n·(u·eu + v·ev)) / (n·up) along up.
    let base_height = -(n.dot(&eu) * c[0] + n.dot(&ev) * c[1]) / cos;
    VolumeResult {
        volume_m3: volume.abs(),
        centroid: base.point + eu * c[0] + ev * c[1] + up * (base_height + c[2]),
        inverted: volume < 0.0,
    }
}

/// Cross-section integrals of one strip's upper envelope: `[∫h du, ∫h·u du, ∫h²/2 du]`.
fn section(points: &[[f64; 3]], cell: f64) -> Option<[f64; 3]> {
    let first = points.first()?;
    let (lo, hi) = points
        .iter()
        .fold((first[0], first[0]), |(l, h), p| (l.min(p[0]), h.max(p[0])));
    let bins = (((hi - lo) / cell).ceil() as usize).clamp(1, 100_000);
    let mut top: Vec<Option<[f64; 2]>> = vec![None; bins];
    for p in points {
        let b = (((p[0] - lo) / cell) as usize).min(bins - 1);
        if top[b].is_none_or(|t| p[2] > t[1]) {
            top[b] = Some([p[0], p[2]]);
        }
    }
    let mut env: Vec<[f64; 2]> = top.into_iter().flatten().collect();
    let (Some(&start), Some(&end)) = (env.first(), env.last()) else {
        return None;
    };
    env.insert(0, [lo, start[1]]);
    env.push([hi, end[1]]);
    let mut out = [0.0; 3];
    for w in env.windows(2) {
        let ([ua, ha], [ub, hb]) = (w[0], w[1]);
        let d = ub - ua;
        // Exact integrals of the linear segment h(u) between the two envelope samples.
        out[0] += d * (ha + hb) / 2.0;
        out[1] += d * (ha * (2.0 * ua + ub) + hb * (ua + 2.0 * ub)) / 6.0;
        out[2] += d * (ha * ha + ha * hb + hb * hb) / 6.0;
    }
    Some(out)
}

fn neighbour_mean(sections: &[Option<[f64; 3]>], k: usize) -> Option<[f64; 3]> {
    let left = (0..k).rev().find_map(|i| sections[i]);
    let right = (k + 1..sections.len()).find_map(|i| sections[i]);
    match (left, right) {
        (Some(a), Some(b)) => Some([0, 1, 2].map(|i| 0.5 * (a[i] + b[i]))),
        (a, b) => a.or(b),
    }
}
