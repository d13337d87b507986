//! Points seen through glass inside an object's mask (seed 001 §3.2.2): a door with a
//! glass panel lets the scanner see the room behind it, so the points its mask collects
//! hold a second, farther depth cluster. The object keeps the nearest cluster that holds
//! a real share of its points; what lies beyond it is removed.
//!
//! Seen obliquely, a door's own depths span far more than the gap behind its glass, and
//! what the panel shows just behind the leaf (the reveals of the opening) falls within
//! them. Where the positions are known ([`keep_own_plane`]), a view sees through the
//! object and its nearest cluster is planar, depth is measured along the plane's normal
//! instead: a point behind the plane by more than its own points' spread is not the
//! object's. A view that sees nothing through a planar object still sees, under the pixels
//! along its mask's outline, the surface the object stands on; what lies nearer to that
//! surface than to the object's face is not the object's.

use nalgebra::Vector3;

use super::dbscan::dbscan_1d;
use crate::algo::damage::geometry::{Plane, fit_plane, median, rms_distance, robust_spread};
use crate::algo::projection::Observation;

/// The robust spread (1.4826 × the median absolute offset) of a planar object's own points
/// from their plane is at most this share of their RMS distance from their mean; a less
/// planar object keeps the depth rule.
const PLANAR_SPREAD: f64 = 0.05;

/// Fits of an object's plane, each to the points near the last.
const PLANE_FITS: usize = 3;

/// Spreads of offset within which a point takes part in the next fit (tighter than the
/// tolerance: what lies a little behind the object's edge, such as its wall, must not tilt
/// its plane).
const REFIT_SPREADS: f64 = 2.0;

/// Spreads of offset a point may lie behind its object's plane.
const BEHIND_SPREADS: f64 = 4.0;

/// Smallest tolerance behind the plane, as a share of the median range (a perfectly flat
/// synthetic surface has no spread; this is a millimetre at a metre).
const MIN_BEHIND_FRACTION: f64 = 1e-3;

/// Share of an object's points its own surface holds at least (smaller near clusters are
/// strays in front of it).
const MIN_SHARE: f64 = 0.2;

/// The largest of the depths of `members`.
fn farthest(depths: &[f64], members: &[usize]) -> f64 {
    members
        .iter()
        .map(|&k| depths[k])
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Indices of the points of one object in one view to keep, seen from `centre` (the
/// image's optic centre; `eps_fraction` of the median range separates depth clusters, as
/// for glass frames). The object's own surface is its nearest depth cluster; nothing
/// beyond it is kept. When that cluster is planar, depth is measured along its plane's
/// normal (as seen from `centre`):
/// - when something lies beyond the cluster (the view sees through the object), a point
///   is kept unless it lies behind the plane by more than [`BEHIND_SPREADS`] spreads of
///   the cluster's own offsets;
/// - when nothing does, the points behind the plane by more than that are the surface the
///   object stands on, under the pixels along the mask's outline (a sign 1.2 cm proud of
///   its wall): a point is kept unless it lies behind the plane by more than half their
///   median offset, so the object's own edges keep their front half.
pub fn keep_own_plane(
    points: &[Vector3<f64>],
    centre: Vector3<f64>,
    eps_fraction: f64,
    min_points: usize,
) -> Vec<usize> {
    let all = || (0..points.len()).collect();
    if points.is_empty() {
        return Vec::new();
    }
    let depths: Vec<f64> = points.iter().map(|p| (p - centre).norm()).collect();
    let Some(own) = own_cluster(&depths, eps_fraction, min_points) else {
        return all();
    };
    let limit = farthest(&depths, &own);
    let sees_through = depths.iter().any(|&d| d > limit);
    let own_points: Vec<Vector3<f64>> = own.iter().map(|&k| points[k]).collect();
    let Some((plane, behind)) = own_plane(&own_points, centre, median(&depths).unwrap_or(0.0))
    else {
        return if sees_through {
            (0..points.len()).filter(|&k| depths[k] <= limit).collect()
        } else {
            all()
        };
    };
    let offsets: Vec<f64> = points.iter().map(|p| plane.signed_distance(p)).collect();
    let cut = if sees_through {
        behind
    } else {
        let backing: Vec<f64> = offsets.iter().copied().filter(|&d| d < -behind).collect();
        if backing.is_empty() {
            return all();
        }
        (-median(&backing).unwrap_or(0.0) / 2.0).max(behind)
    };
    (0..points.len()).filter(|&k| offsets[k] >= -cut).collect()
}

/// A planar cluster's plane, facing `centre`, and how far behind it a point of the
/// cluster may lie; `None` when the cluster is not planar. The plane is fitted
/// [`PLANE_FITS`] times, each time to the points within [`REFIT_SPREADS`] of the last, so
/// that points seen through the glass that the depth clusters kept do not tilt it.
fn own_plane(
    own: &[Vector3<f64>],
    centre: Vector3<f64>,
    median_range: f64,
) -> Option<(Plane, f64)> {
    let mut inliers = own.to_vec();
    let mut fitted = None;
    for _ in 0..PLANE_FITS {
        let mean = inliers.iter().sum::<Vector3<f64>>() / inliers.len().max(1) as f64;
        let plane = fit_plane(&inliers, &(centre - mean))?;
        let offsets: Vec<f64> = own.iter().map(|p| plane.signed_distance(p)).collect();
        let spread = robust_spread(&offsets);
        let extent = rms_distance(&inliers, &mean);
        let floor = MIN_BEHIND_FRACTION * median_range;
        let behind = (BEHIND_SPREADS * spread).max(floor);
        let refit = (REFIT_SPREADS * spread).max(floor);
        inliers = own
            .iter()
            .zip(&offsets)
            .filter(|(_, d)| d.abs() <= refit)
            .map(|(p, _)| *p)
            .collect();
        fitted = Some((plane, behind, spread <= PLANAR_SPREAD * extent));
    }
    let (plane, behind, planar) = fitted?;
    planar.then_some((plane, behind))
}

/// The object's own surface among depth clusters: the nearest that holds at least
/// [`MIN_SHARE`] of the points, `None` when none does.
fn own_cluster(depths: &[f64], eps_fraction: f64, min_points: usize) -> Option<Vec<usize>> {
    let clusters = dbscan_1d(
        depths,
        eps_fraction * median(depths).unwrap_or(0.0),
        min_points,
    );
    let needed = (MIN_SHARE * depths.len() as f64).ceil() as usize;
    clusters.into_iter().find(|c| c.len() >= needed)
}

/// The points an image's instance mask puts in an instance although they lie behind its
/// own surface (seen through its glass, or the wall the pixels along its outline show),
/// from the mask's observations (`class` holds the instance id), each at
/// `position(observation)`, seen from `centre` ([`keep_own_plane`]). Sorted.
pub fn see_through_points(
    observations: &[Observation],
    position: impl Fn(&Observation) -> Vector3<f64>,
    centre: Vector3<f64>,
    eps_fraction: f64,
    min_points: usize,
) -> Vec<u32> {
    let mut by_instance: std::collections::BTreeMap<u16, Vec<&Observation>> = Default::default();
    for o in observations {
        by_instance.entry(o.class).or_default().push(o);
    }
    let mut through = Vec::new();
    for seen in by_instance.values() {
        let positions: Vec<Vector3<f64>> = seen.iter().map(|o| position(o)).collect();
        let mut kept = vec![false; seen.len()];
        for k in keep_own_plane(&positions, centre, eps_fraction, min_points) {
            kept[k] = true;
        }
        through.extend(
            seen.iter()
                .zip(&kept)
                .filter(|(_, k)| !**k)
                .map(|(o, _)| o.point),
        );
    }
    through.sort_unstable();
    through
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_room_behind_a_glass_panel_is_removed_and_a_solid_door_kept_whole() {
        // Seen from the origin: a door leaf on y = 3 and 30 % of its mask's points 2.8 m
        // behind it.
        let leaf: Vec<Vector3<f64>> = (0..70)
            .map(|k| {
                let (u, v) = (f64::from(k % 10) / 9.0, f64::from(k / 10) / 6.0);
                Vector3::new(u - 0.5, 3.0, 2.0 * v - 1.0)
            })
            .collect();
        let mut seen = leaf.clone();
        seen.extend((0..30).map(|k| Vector3::new(0.01 * f64::from(k), 5.8, 0.3)));
        let kept = keep_own_plane(&seen, Vector3::zeros(), 0.02, 5);
        assert_eq!(kept, (0..70).collect::<Vec<_>>());
        assert_eq!(keep_own_plane(&leaf, Vector3::zeros(), 0.02, 5).len(), 70);
    }

    /// A door leaf on the plane y = 5, seen from 60° off its normal: its own ranges span
    /// about 1 m, more than the 0.2 m from the leaf to the opening's reveal that its glass
    /// panel shows, so the depth clusters keep the reveal; the plane does not.
    #[test]
    fn what_the_panel_shows_just_behind_an_oblique_leaf_is_removed_and_a_solid_leaf_kept() {
        let mut rng = crate::util::rng::SplitMix64::new(3);
        let mut noise = || 0.002 * (rng.unit_f32() as f64 - 0.5);
        let leaf: Vec<Vector3<f64>> = (0..900)
            .map(|k| {
                let (u, v) = (f64::from(k % 30) / 29.0, f64::from(k / 30) / 29.0);
                Vector3::new(u, 5.0 + noise(), 2.0 * v)
            })
            .collect();
        let reveal: Vec<Vector3<f64>> = (0..60)
            .map(|k| Vector3::new(1.0, 5.05 + 0.003 * f64::from(k), 0.8 + 0.01 * f64::from(k)))
            .collect();
        let corridor: Vec<Vector3<f64>> = (0..300)
            .map(|k| Vector3::new(0.3 + 0.001 * f64::from(k), 7.2, 0.9 + 0.003 * f64::from(k)))
            .collect();
        let camera = Vector3::new(-2.9, 3.3, 1.0);
        let seen = [leaf.clone(), reveal.clone(), corridor.clone()].concat();
        let depths: Vec<f64> = seen.iter().map(|p| (p - camera).norm()).collect();
        let own = own_cluster(&depths, 0.02, 5).unwrap();
        let limit = farthest(&depths, &own);
        assert!(
            (leaf.len()..leaf.len() + reveal.len()).all(|k| depths[k] <= limit),
            "the depth clusters keep the reveal (what this test is about)"
        );
        let kept = keep_own_plane(&seen, camera, 0.02, 5);
        assert_eq!(kept, (0..leaf.len()).collect::<Vec<_>>());

        // Nothing seen through: a solid leaf keeps itself whole and the front half of its
        // edge, from its face back to the wall 1 cm behind it, but not that wall, which the
        // pixels along its outline show.
        let edge: Vec<Vector3<f64>> = (0..20)
            .map(|k| Vector3::new(1.0, 5.0005 + 0.0005 * f64::from(k), 0.1 * f64::from(k)))
            .collect();
        let rim: Vec<Vector3<f64>> = (0..40)
            .map(|k| Vector3::new(1.005, 5.01, 0.05 * f64::from(k)))
            .collect();
        let solid = [leaf.clone(), edge, rim].concat();
        let kept = keep_own_plane(&solid, camera, 0.02, 5);
        let front_edge = leaf.len()..leaf.len() + 10;
        assert_eq!(kept, (0..front_edge.end).collect::<Vec<_>>());
        assert_eq!(keep_own_plane(&leaf, camera, 0.02, 5).len(), leaf.len());
    }

    #[test]
    fn observations_behind_an_instance_surface_are_named_per_instance() {
        // Seen from the origin along +y. Instance 1: points 0–69 on its leaf at y = 3,
        // 70–99 on a wall at y = 5.8 (behind its glass); instance 2: points 100–149 at
        // y = 5.8 only, its own surface.
        let observe = |point: u32, class: u16| Observation {
            point,
            row: point,
            class,
            view_cos: 1.0,
            pixels_per_m: 1.0,
            boundary_px: 8,
        };
        let position = |o: &Observation| {
            let p = f64::from(o.point);
            let y = if o.point < 70 { 3.0 } else { 5.8 };
            Vector3::new((p * 0.37).sin(), y, (p * 0.61).cos())
        };
        let seen: Vec<Observation> = (0..150)
            .map(|p| observe(p, if p < 100 { 1 } else { 2 }))
            .collect();
        assert_eq!(
            see_through_points(&seen, position, Vector3::zeros(), 0.02, 5),
            (70..100).collect::<Vec<u32>>()
        );
    }
}
