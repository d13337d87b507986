//! Which way is up, from the objects themselves (SPEC §5.8), for scenes that do not say:
//! SfM models come in any rotation, scanners and engines often export +y up.
//!
//! A merlon, like any object standing on a wall, is segmented with its top and its faces but
//! not its base, which is where it joins the wall. Seen along the true up axis it is open
//! below: over the inside of its outline there is nothing under the top, while above the
//! top there is nothing either way; along any horizontal axis it has a face at both ends.
//! So for a candidate axis `a` and each object, the points are projected on the plane
//! perpendicular to `a` and binned on a coarse grid over the object's own projection; in
//! each occupied cell, the gap between the cell's lowest point and the object's lowest level
//! counts for `a`, the gap between its highest point and the highest level against. Gaps,
//! not point counts, so neither tessellation nor a face seen by fewer photos (sparser)
//! tilts the score; objects are sampled at random (a stride over a mesh's vertices can land
//! on one face). The candidates are the world axes and the principal axes of the object
//! centroids (a wall's rows span its along and across axes, so the third one is near up
//! however the model is rotated), both signs; the best three are refined by a search in a
//! 20° cone, and the highest median score wins if it clears [`MIN_SCORE`]. That rough
//! direction is then squared to the objects' side faces (see `square_to_sides`), which
//! stand vertical.

use nalgebra::Vector3;

use super::geometry::{median, perpendicular_basis, principal_axes, random_subset};
use crate::algo::normals::{NormalParams, estimate_normals};
use crate::algo::spatial_index::{IndexParams, SpatialIndex};

/// Grid cells per side of the projection raster.
const GRID: usize = 8;
/// Points sampled per object.
const SAMPLES: usize = 1500;
/// Objects sampled (evenly through the list) on walls with more.
const MAX_OBJECTS: usize = 64;
/// Lowest median score accepted as a detection: a flat-topped box scores its share of
/// interior cells (0.56 on an 8 × 8 grid), a merlon with a half-round top about 0.35, a
/// closed object or a horizontal axis about 0.
pub const MIN_SCORE: f64 = 0.15;

/// A detected up direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DetectedUp {
    /// Unit up vector.
    pub up: Vector3<f64>,
    /// Median open-below score of the winner (0–1, see the module docs).
    pub score: f64,
    /// The best score of a candidate pointing elsewhere (more than 30° away).
    pub runner_up: f64,
}

/// Detects up from the objects' surface points (module docs); `None` when no candidate
/// clears [`MIN_SCORE`] or there are no objects with extent.
pub fn detect_up(objects: &[&[Vector3<f64>]]) -> Option<DetectedUp> {
    let every = objects.len().div_ceil(MAX_OBJECTS).max(1);
    let sampled: Vec<Vec<Vector3<f64>>> = objects
        .iter()
        .step_by(every)
        .filter(|o| o.len() >= 8)
        .map(|o| random_subset(o, SAMPLES))
        .collect();
    if sampled.is_empty() {
        return None;
    }
    let score_of = |a: &Vector3<f64>| {
        let scores: Vec<f64> = sampled.iter().filter_map(|o| cap_score(o, a)).collect();
        median(&scores)
    };
    let mut scored: Vec<(Vector3<f64>, f64)> = candidates(&sampled)
        .into_iter()
        .filter_map(|a| score_of(&a).map(|s| (a, s)))
        .collect();
    scored.sort_by(|a, b| b.1.total_cmp(&a.1));
    // Refine the best candidates within a cone: a model rotated off the world axes has no
    // candidate exactly up, and a sloped wall tilts the centroids' principal axes.
    let refined: Vec<(Vector3<f64>, f64)> = scored
        .iter()
        .take(REFINED_CANDIDATES)
        .map(|&(a, s)| refine(a, s, &score_of))
        .collect();
    scored.extend(refined);
    let (rough, score) = scored.iter().copied().max_by(|a, b| a.1.total_cmp(&b.1))?;
    let up = square_to_sides(&sampled, rough);
    let runner_up = scored
        .iter()
        .filter(|(a, _)| a.dot(&rough) < 30f64.to_radians().cos())
        .map(|c| c.1)
        .fold(f64::NEG_INFINITY, f64::max);
    (score >= MIN_SCORE).then_some(DetectedUp {
        up,
        score,
        runner_up,
    })
}

/// Neighbours per point for the side normals.
const NORMAL_K: usize = 12;

/// Up made exactly perpendicular to the objects' side faces, starting from a rough
/// direction (the open-below score is coarse, cell by cell): merlons stand vertical even on a
/// sloped wall, so their faces' normals are horizontal. Per point a PCA normal (12
/// neighbours); the normals within a shrinking angle of the rough horizontal plane (25°,
/// 15°, 10°) give the tensor `Σ n nᵀ` whose least eigenvector is the new up. The rough
/// direction is kept when too few side normals are found.
fn square_to_sides(objects: &[Vec<Vector3<f64>>], rough: Vector3<f64>) -> Vector3<f64> {
    let mut normals: Vec<Vector3<f64>> = Vec::new();
    for object in objects {
        let centre = object.iter().sum::<Vector3<f64>>() / object.len() as f64;
        let local: Vec<[f32; 3]> = object
            .iter()
            .map(|p| {
                let l = p - centre;
                [l.x as f32, l.y as f32, l.z as f32]
            })
            .collect();
        let index = SpatialIndex::build(&local, &IndexParams::default());
        let found = estimate_normals(
            &index,
            &NormalParams {
                k: NORMAL_K,
                ..NormalParams::default()
            },
        );
        normals.extend(
            found
                .normals
                .iter()
                .filter(|n| n.iter().any(|c| *c != 0.0))
                .map(|n| Vector3::new(f64::from(n[0]), f64::from(n[1]), f64::from(n[2]))),
        );
    }
    let mut up = rough;
    for limit_deg in [25.0f64, 15.0, 10.0] {
        let sin = limit_deg.to_radians().sin();
        let mut tensor = nalgebra::Matrix3::<f64>::zeros();
        let mut count = 0usize;
        for n in normals.iter().filter(|n| n.dot(&up).abs() < sin) {
            tensor += n * n.transpose();
            count += 1;
        }
        if count < 50 {
            break;
        }
        let eigen = tensor.symmetric_eigen();
        let least = eigen.eigenvalues.imin();
        let mut axis: Vector3<f64> = eigen.eigenvectors.column(least).into_owned();
        if axis.dot(&up) < 0.0 {
            axis = -axis;
        }
        if axis.dot(&rough) < 30f64.to_radians().cos() {
            break;
        }
        up = axis.normalize();
    }
    up
}

/// Candidates refined by [`refine`].
const REFINED_CANDIDATES: usize = 3;

/// The best-scoring direction within 20° of `start`: a coarse ring search (5° steps),
/// then a finer one (1°) around the coarse winner.
fn refine(
    start: Vector3<f64>,
    start_score: f64,
    score_of: &impl Fn(&Vector3<f64>) -> Option<f64>,
) -> (Vector3<f64>, f64) {
    let mut best = (start, start_score);
    for (step_deg, rings) in [(5.0f64, 4), (1.0, 4)] {
        let centre = best.0;
        let (e1, e2) = perpendicular_basis(&centre);
        for ring in 1..=rings {
            let tilt = (step_deg * f64::from(ring)).to_radians();
            let around = 6 * ring;
            for k in 0..around {
                let phi = std::f64::consts::TAU * f64::from(k) / f64::from(around);
                let a = (centre * tilt.cos() + (e1 * phi.cos() + e2 * phi.sin()) * tilt.sin())
                    .normalize();
                if let Some(s) = score_of(&a)
                    && s > best.1
                {
                    best = (a, s);
                }
            }
        }
    }
    best
}

/// World axes, then the centroids' principal axes not within 5° of one already listed;
/// both signs of each.
fn candidates(objects: &[Vec<Vector3<f64>>]) -> Vec<Vector3<f64>> {
    let mut axes = vec![Vector3::x(), Vector3::y(), Vector3::z()];
    let centroids: Vec<Vector3<f64>> = objects
        .iter()
        .map(|o| o.iter().sum::<Vector3<f64>>() / o.len() as f64)
        .collect();
    if centroids.len() >= 3
        && let Some((principal, _)) = principal_axes(&centroids)
    {
        for a in principal {
            if axes
                .iter()
                .all(|b| a.dot(b).abs() < 5f64.to_radians().cos())
            {
                axes.push(a);
            }
        }
    }
    axes.iter().flat_map(|&a| [a, -a]).collect()
}

/// How open one object is below versus above along `a` (module docs): per occupied cell
/// of its projection, how far its lowest point lies above the object's lowest level minus
/// how far its highest point lies below the highest level, averaged and divided by the
/// object's extent along `a`.
fn cap_score(points: &[Vector3<f64>], a: &Vector3<f64>) -> Option<f64> {
    let (e1, e2) = perpendicular_basis(a);
    let local: Vec<[f64; 3]> = points
        .iter()
        .map(|p| [p.dot(&e1), p.dot(&e2), p.dot(a)])
        .collect();
    let range = |k: usize| {
        local
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), q| {
                (lo.min(q[k]), hi.max(q[k]))
            })
    };
    let (u, v, t) = (range(0), range(1), range(2));
    let extent = t.1 - t.0;
    if extent <= 0.0 || u.1 <= u.0 || v.1 <= v.0 {
        return None;
    }
    let cell = |q: &[f64; 3]| {
        let i = (((q[0] - u.0) / (u.1 - u.0)) * GRID as f64) as usize;
        let j = (((q[1] - v.0) / (v.1 - v.0)) * GRID as f64) as usize;
        i.min(GRID - 1) * GRID + j.min(GRID - 1)
    };
    let mut spans = [(f64::INFINITY, f64::NEG_INFINITY); GRID * GRID];
    for q in &local {
        let c = cell(q);
        spans[c] = (spans[c].0.min(q[2]), spans[c].1.max(q[2]));
    }
    let (mut sum, mut occupied) = (0.0, 0usize);
    for &(lo, hi) in spans.iter().filter(|s| s.0 <= s.1) {
        sum += (lo - t.0) - (t.1 - hi);
        occupied += 1;
    }
    Some(sum / (occupied as f64 * extent))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Unit};

    /// Surface samples of merlons (open boxes without a bottom) in two rows along x, z up,
    /// the inner faces sampled `inner_density` times as densely as the rest.
    fn merlon_rows(inner_density: f64) -> Vec<Vec<Vector3<f64>>> {
        let (l, d, h) = (1.0, 0.5, 0.9);
        let mut objects = Vec::new();
        for row in [-1.0, 1.0] {
            for k in 0..6 {
                let centre = Vector3::new(2.0 * f64::from(k), row * 1.5, 0.0);
                let mut pts = Vec::new();
                let n = 16;
                let inner_n = ((f64::from(n) * inner_density.sqrt()).round() as u32).max(2);
                for (side, samples) in [(-row, inner_n), (row, n)] {
                    for i in 0..=samples {
                        for j in 0..=samples {
                            let (s, w) = (
                                f64::from(i) / f64::from(samples),
                                f64::from(j) / f64::from(samples),
                            );
                            pts.push(centre + Vector3::new((s - 0.5) * l, side * 0.5 * d, w * h));
                        }
                    }
                }
                for i in 0..=n {
                    for j in 0..=n {
                        let (s, w) = (f64::from(i) / f64::from(n), f64::from(j) / f64::from(n));
                        pts.push(centre + Vector3::new((s - 0.5) * l, (w - 0.5) * d, h));
                        for end in [-0.5, 0.5] {
                            pts.push(centre + Vector3::new(end * l, (s - 0.5) * d, w * h));
                        }
                    }
                }
                objects.push(pts);
            }
        }
        objects
    }

    fn detect(objects: &[Vec<Vector3<f64>>]) -> Option<DetectedUp> {
        let refs: Vec<&[Vector3<f64>]> = objects.iter().map(Vec::as_slice).collect();
        detect_up(&refs)
    }

    #[test]
    fn up_is_found_in_any_rotation_and_scale() {
        let rotations = [
            Rotation3::identity(),
            // z-up scene exported +y up: (x, y, z) → (x, z, −y).
            Rotation3::from_axis_angle(&Vector3::x_axis(), -std::f64::consts::FRAC_PI_2),
            Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(0.3, -0.8, 0.5)), 1.1),
        ];
        for rotation in rotations {
            for scale in [1.0, 100.0] {
                let moved: Vec<Vec<Vector3<f64>>> = merlon_rows(1.0)
                    .iter()
                    .map(|o| o.iter().map(|p| rotation * p * scale).collect())
                    .collect();
                let found = detect(&moved).unwrap();
                let truth = rotation * Vector3::z();
                assert!(found.up.dot(&truth) > 0.999, "{found:?} vs {truth:?}");
                assert!(
                    found.score > 0.3 && found.score - found.runner_up > 0.15,
                    "{found:?}"
                );
            }
        }
    }

    #[test]
    fn a_sparsely_seen_face_does_not_pass_for_a_cap() {
        let found = detect(&merlon_rows(0.05)).unwrap();
        assert!(found.up.dot(&Vector3::z()) > 0.999, "{found:?}");
    }

    #[test]
    fn closed_or_flat_objects_detect_nothing() {
        // Points on closed boxes have a cap at both ends of every axis.
        let closed: Vec<Vec<Vector3<f64>>> = merlon_rows(1.0)
            .into_iter()
            .map(|mut o| {
                let mirrored: Vec<Vector3<f64>> = o
                    .iter()
                    .map(|p| Vector3::new(p.x, p.y, 0.9 - p.z))
                    .collect();
                o.extend(mirrored);
                o
            })
            .collect();
        assert!(detect(&closed).is_none());
        assert!(detect(&[]).is_none());
    }
}
