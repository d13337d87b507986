//! The footprint of an object: the minimum-area rectangle around its base, seen along `up`.
//!
//! Erosion, the damage this tool measures, takes material from the top and the faces of an
//! object while its base stays where it was built, so the base's outline is the feature a
//! damaged merlon shares with its intact neighbours (SPEC §5.8). The base is the band of
//! points within `band` × the object's height of its lowest level (its base plane when one
//! was fitted); the band is projected on the plane perpendicular to `up`, and the rectangle
//! comes from the band's convex hull (the minimum-area rectangle has a side on a hull edge).
//! Everything is a ratio or a length of the object itself, so units and the wall's heading
//! do not matter.

use nalgebra::{Vector2, Vector3};
use serde::{Deserialize, Serialize};

use super::geometry::{Plane, perpendicular_basis};

/// Base outline of one object.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Footprint {
    /// Longer side of the minimum-area rectangle, scene units.
    pub length: f64,
    /// Shorter side, scene units.
    pub depth: f64,
    /// Hull area over rectangle area: 1 for a box, π/4 for an elliptic base.
    pub fill: f64,
    /// Height of the object above its base, scene units.
    pub height: f64,
}

/// The footprint of `points` (see the module docs); `None` for fewer than three points or
/// a degenerate (collinear) base.
pub fn footprint(
    points: &[Vector3<f64>],
    up: &Vector3<f64>,
    base: Option<&Plane>,
    band: f64,
) -> Option<Footprint> {
    let up = up.try_normalize(1e-12)?;
    let lowest = points
        .iter()
        .map(|p| p.dot(&up))
        .fold(f64::INFINITY, f64::min);
    let height_of = |p: &Vector3<f64>| match base {
        Some(plane) => plane.signed_distance(p),
        None => p.dot(&up) - lowest,
    };
    let height = points.iter().map(height_of).fold(0.0, f64::max);
    let (e1, e2) = perpendicular_basis(&up);
    let limit = band * height;
    let flat: Vec<Vector2<f64>> = points
        .iter()
        .filter(|p| height_of(p) <= limit)
        .map(|p| Vector2::new(p.dot(&e1), p.dot(&e2)))
        .collect();
    let hull = convex_hull(flat);
    if hull.len() < 3 {
        return None;
    }
    let hull_area = polygon_area(&hull);
    let (mut best_area, mut sides) = (f64::INFINITY, (0.0, 0.0));
    for i in 0..hull.len() {
        let Some(dir) = (hull[(i + 1) % hull.len()] - hull[i]).try_normalize(1e-15) else {
            continue;
        };
        let normal = Vector2::new(-dir.y, dir.x);
        let span = |axis: &Vector2<f64>| {
            let (lo, hi) = hull
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), q| {
                    let t = q.dot(axis);
                    (lo.min(t), hi.max(t))
                });
            hi - lo
        };
        let (a, b) = (span(&dir), span(&normal));
        if a * b < best_area {
            best_area = a * b;
            sides = (a.max(b), a.min(b));
        }
    }
    (best_area > 0.0 && best_area.is_finite()).then(|| Footprint {
        length: sides.0,
        depth: sides.1,
        fill: (hull_area / best_area).min(1.0),
        height,
    })
}

/// Convex hull, counter-clockwise, without collinear points (Andrew's monotone chain).
pub fn convex_hull(mut points: Vec<Vector2<f64>>) -> Vec<Vector2<f64>> {
    points.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    points.dedup();
    if points.len() < 3 {
        return points;
    }
    let cross = |o: &Vector2<f64>, a: &Vector2<f64>, b: &Vector2<f64>| {
        (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
    };
    let mut hull: Vec<Vector2<f64>> = Vec::with_capacity(2 * points.len());
    for pass in 0..2 {
        let start = hull.len();
        let ordered: Box<dyn Iterator<Item = &Vector2<f64>>> = if pass == 0 {
            Box::new(points.iter())
        } else {
            Box::new(points.iter().rev())
        };
        for p in ordered {
            while hull.len() >= start + 2
                && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(*p);
        }
        hull.pop();
    }
    hull
}

/// Area of a simple polygon (shoelace).
pub fn polygon_area(polygon: &[Vector2<f64>]) -> f64 {
    let n = polygon.len();
    let twice: f64 = (0..n)
        .map(|i| {
            let (a, b) = (polygon[i], polygon[(i + 1) % n]);
            a.x * b.y - b.x * a.y
        })
        .sum();
    0.5 * twice.abs()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Surface samples of an open box (no bottom) `l × d × h`, rotated by `yaw` about `up`
    /// and with `up` tilted to `up`.
    fn open_box(l: f64, d: f64, h: f64, yaw: f64, up: Vector3<f64>) -> Vec<Vector3<f64>> {
        let up = up.normalize();
        let (e1, e2) = perpendicular_basis(&up);
        let (a, b) = (
            e1 * yaw.cos() + e2 * yaw.sin(),
            -e1 * yaw.sin() + e2 * yaw.cos(),
        );
        let mut out = Vec::new();
        let n = 12;
        for i in 0..=n {
            for j in 0..=n {
                let (u, v) = (f64::from(i) / f64::from(n), f64::from(j) / f64::from(n));
                let (x, y, z) = ((u - 0.5) * l, (v - 0.5) * d, v * h);
                out.push(a * x - b * (0.5 * d) + up * z); // front
                out.push(a * x + b * (0.5 * d) + up * z); // back
                out.push(a * (0.5 * l) + b * ((u - 0.5) * d) + up * (v * h)); // end
                out.push(-a * (0.5 * l) + b * ((u - 0.5) * d) + up * (v * h)); // end
                out.push(a * x + b * y + up * h); // top
            }
        }
        out
    }

    #[test]
    fn rectangle_of_a_rotated_box_whatever_the_up_axis() {
        for up in [Vector3::z(), Vector3::y(), Vector3::new(0.3, -0.2, 0.9)] {
            let f = footprint(&open_box(2.0, 0.5, 1.2, 0.7, up), &up, None, 0.25).unwrap();
            assert!((f.length - 2.0).abs() < 1e-9, "{f:?}");
            assert!((f.depth - 0.5).abs() < 1e-9, "{f:?}");
            assert!((f.fill - 1.0).abs() < 1e-9 && (f.height - 1.2).abs() < 1e-9);
        }
    }

    #[test]
    fn erosion_from_the_top_keeps_the_footprint() {
        let up = Vector3::z();
        let intact = footprint(&open_box(1.0, 0.6, 1.0, 0.0, up), &up, None, 0.25).unwrap();
        let eroded = footprint(&open_box(1.0, 0.6, 0.33, 0.0, up), &up, None, 0.25).unwrap();
        assert!((intact.length - eroded.length).abs() < 1e-9);
        assert!((intact.depth - eroded.depth).abs() < 1e-9);
        assert!(eroded.height < 0.4 * intact.height);
    }

    #[test]
    fn a_disc_fills_pi_over_four_of_its_square() {
        let disc: Vec<Vector3<f64>> = (0..720)
            .map(|k| {
                let t = f64::from(k).to_radians() / 2.0;
                Vector3::new(t.cos(), t.sin(), 0.0)
            })
            .collect();
        let f = footprint(&disc, &Vector3::z(), None, 0.25).unwrap();
        assert!((f.fill - std::f64::consts::FRAC_PI_4).abs() < 0.01, "{f:?}");
        assert!((f.length - 2.0).abs() < 0.01 && (f.depth - 2.0).abs() < 0.01);
        assert!(footprint(&disc[..2], &Vector3::z(), None, 0.25).is_none());
    }
}
