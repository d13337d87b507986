//! The pane fitted to a frame skeleton: the PCA plane (normal = least-variance axis) and
//! the skeleton's outline in it. A Delaunay triangulation of the skeleton points covers
//! exactly their convex hull, so the reconstructed surface's area is the hull's.

use nalgebra::Vector3;

use crate::algo::damage::geometry::principal_axes;

/// A pane in 3D.
#[derive(Clone, Debug, PartialEq)]
pub struct FittedPane {
    /// Area centroid of the outline, on the plane.
    pub centroid: Vector3<f64>,
    /// Unit normal.
    pub normal: Vector3<f64>,
    /// Outline area.
    pub area: f64,
    /// Extent along the plane's horizontal axis (`up × normal`).
    pub width: f64,
    /// Extent along the plane's other axis.
    pub height: f64,
}

/// Fits the pane; `None` for fewer than three points or a degenerate outline.
pub fn fit_pane(skeleton: &[Vector3<f64>], up: &Vector3<f64>) -> Option<FittedPane> {
    if skeleton.len() < 3 {
        return None;
    }
    let ([_, _, normal], _) = principal_axes(skeleton)?;
    fit_pane_with_normal(skeleton, &normal, up)
}

/// The plane holding the most points within `tolerance` (RANSAC over point triples drawn
/// by `rng`, refined by PCA of its inliers): its unit normal and its inliers' centroid.
pub fn dominant_plane(
    points: &[Vector3<f64>],
    tolerance: f64,
    rng: &mut crate::util::rng::SplitMix64,
) -> Option<(Vector3<f64>, Vector3<f64>)> {
    if points.len() < 3 {
        return None;
    }
    let mut best: Option<(usize, Vector3<f64>, f64)> = None;
    for _ in 0..RANSAC_TRIALS {
        let pick = |rng: &mut crate::util::rng::SplitMix64| {
            points[rng.below(points.len() as u64) as usize]
        };
        let (a, b, c) = (pick(rng), pick(rng), pick(rng));
        let Some(n) = (b - a).cross(&(c - a)).try_normalize(1e-12) else {
            continue;
        };
        let offset = n.dot(&a);
        let count = points
            .iter()
            .filter(|p| (n.dot(p) - offset).abs() <= tolerance)
            .count();
        if best.is_none_or(|(k, _, _)| count > k) {
            best = Some((count, n, offset));
        }
    }
    let (_, n, offset) = best?;
    let inliers: Vec<Vector3<f64>> = points
        .iter()
        .filter(|p| (n.dot(p) - offset).abs() <= tolerance)
        .copied()
        .collect();
    let ([_, _, refined], _) = principal_axes(&inliers)?;
    let centroid = inliers.iter().sum::<Vector3<f64>>() / inliers.len() as f64;
    Some((refined, centroid))
}

/// The plane of unit `normal` holding the most `points` within `tolerance` (a sliding
/// window over their offsets along the normal): its inliers' centroid, on that plane.
/// `None` without points.
pub fn dominant_offset(
    points: &[Vector3<f64>],
    normal: &Vector3<f64>,
    tolerance: f64,
) -> Option<Vector3<f64>> {
    let mut offsets: Vec<(f64, usize)> = (points.iter().enumerate())
        .map(|(k, p)| (normal.dot(p), k))
        .collect();
    offsets.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut best, mut end) = ((0, 0), 0);
    for start in 0..offsets.len() {
        end = end.max(start);
        while end < offsets.len() && offsets[end].0 - offsets[start].0 <= 2.0 * tolerance {
            end += 1;
        }
        if end - start > best.1 - best.0 {
            best = (start, end);
        }
    }
    let inliers = &offsets[best.0..best.1];
    (!inliers.is_empty()).then(|| {
        inliers
            .iter()
            .map(|&(_, k)| points[k])
            .sum::<Vector3<f64>>()
            / inliers.len() as f64
    })
}

/// Plane trials of [`dominant_plane`].
const RANSAC_TRIALS: usize = 300;

/// [`fit_pane`] with the plane's normal given.
pub fn fit_pane_with_normal(
    skeleton: &[Vector3<f64>],
    normal: &Vector3<f64>,
    up: &Vector3<f64>,
) -> Option<FittedPane> {
    if skeleton.len() < 3 {
        return None;
    }
    let normal = normal.normalize();
    let major = principal_axes(skeleton)?.0[0];
    let mean = skeleton.iter().sum::<Vector3<f64>>() / skeleton.len() as f64;
    let horizontal = up
        .cross(&normal)
        .try_normalize(0.1)
        .unwrap_or_else(|| major.normalize());
    let vertical = normal.cross(&horizontal);
    let flat: Vec<[f64; 2]> = skeleton
        .iter()
        .map(|p| {
            let d = p - mean;
            [d.dot(&horizontal), d.dot(&vertical)]
        })
        .collect();
    let hull = convex_hull_2d(flat.clone());
    let (area, [cx, cy]) = polygon_area_centroid(&hull)?;
    Some(FittedPane {
        centroid: mean + horizontal * cx + vertical * cy,
        normal,
        area,
        width: extent(&flat, 0),
        height: extent(&flat, 1),
    })
}

/// How far `points` reach along `axis` (0 or 1).
pub(super) fn extent(points: &[[f64; 2]], axis: usize) -> f64 {
    let (lo, hi) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p[axis]), hi.max(p[axis]))
        });
    hi - lo
}

/// Counter-clockwise convex hull (Andrew's monotone chain).
pub(super) fn convex_hull_2d(mut points: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    points.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    points.dedup();
    if points.len() < 3 {
        return points;
    }
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut hull: Vec<[f64; 2]> = Vec::with_capacity(points.len() + 1);
    for pass in 0..2 {
        let start = hull.len();
        let ordered: Vec<[f64; 2]> = if pass == 0 {
            points.clone()
        } else {
            points.iter().rev().copied().collect()
        };
        for p in ordered {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

/// Area and area centroid of a simple polygon (shoelace); `None` when degenerate.
pub(super) fn polygon_area_centroid(polygon: &[[f64; 2]]) -> Option<(f64, [f64; 2])> {
    let n = polygon.len();
    if n < 3 {
        return None;
    }
    let (mut twice, mut cx, mut cy) = (0.0, 0.0, 0.0);
    for k in 0..n {
        let [x0, y0] = polygon[k];
        let [x1, y1] = polygon[(k + 1) % n];
        let c = x0 * y1 - x1 * y0;
        twice += c;
        cx += (x0 + x1) * c;
        cy += (y0 + y1) * c;
    }
    (twice.abs() > 1e-18).then(|| (twice.abs() / 2.0, [cx / (3.0 * twice), cy / (3.0 * twice)]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_dominant_offset_is_the_plane_with_most_points() {
        // 60 frame points 1 mm about y = 1.0, 20 on a reveal step at y = 1.3, 10 scattered.
        let mut rng = crate::util::rng::SplitMix64::new(9);
        let mut points = Vec::new();
        for k in 0..90 {
            let y = match k {
                0..60 => 1.0 + rng.range(-0.001, 0.001),
                60..80 => 1.3,
                _ => rng.range(0.0, 3.0),
            };
            points.push(Vector3::new(rng.range(0.0, 1.0), y, rng.range(0.0, 1.0)));
        }
        let on = dominant_offset(&points, &Vector3::y(), 0.005).unwrap();
        assert!((on.y - 1.0).abs() < 0.001, "{on}");
        assert_eq!(dominant_offset(&[], &Vector3::y(), 0.005), None);
    }

    #[test]
    fn a_frame_outline_in_a_vertical_plane_gives_its_rectangle() {
        // The outline of a 1.2 × 1.4 m rectangle at y = −0.15 centred at (2, −0.15, 1.7),
        // sampled along its sides: area 1.68, normal ±y, width along x.
        let mut outline = Vec::new();
        for k in 0..=40 {
            let t = f64::from(k) / 40.0;
            for (x, z) in [
                (1.4 + 1.2 * t, 1.0),
                (1.4 + 1.2 * t, 2.4),
                (1.4, 1.0 + 1.4 * t),
                (2.6, 1.0 + 1.4 * t),
            ] {
                outline.push(Vector3::new(x, -0.15, z));
            }
        }
        let pane = fit_pane(&outline, &Vector3::z()).unwrap();
        assert!((pane.area - 1.68).abs() < 1e-9, "{}", pane.area);
        assert!((pane.width - 1.2).abs() < 1e-9 && (pane.height - 1.4).abs() < 1e-9);
        assert!((pane.centroid - Vector3::new(2.0, -0.15, 1.7)).norm() < 1e-9);
        assert!((pane.normal.y.abs() - 1.0).abs() < 1e-9);
    }
}
