//! A pane's outline from its mask: the rays through the mask's boundary pixels, cut by the
//! pane's plane, trace the glass's own edge. The frame skeleton's hull lies on the frame
//! bars instead, rounded at the corners by the mean shift and thinned where a bar is seen
//! at a grazing angle (its area 3–20 % short on the scan demo).
//!
//! Every boundary pixel contributes its four corners, so the outline covers whole pixels;
//! the pane is convex, so its outline is the convex hull of the cut points in the plane
//! (holes and notches of an under-segmented mask do not count).

use nalgebra::Vector3;

use super::pane::{FittedPane, convex_hull_2d, extent, polygon_area_centroid};
use crate::model::{Camera, Mask};

/// Rays meeting the plane at less than this cosine (about 87°) are left out: their cut
/// point runs off to the horizon.
const MIN_RAY_COSINE: f64 = 0.05;

/// The pane in the plane through `on_plane` with unit `normal` (`plane`), outlined by the
/// boundary of `mask`, a crop of `camera`'s image whose pixel (0, 0) is the image's
/// `corner`; the horizontal axis is `up × normal` (for a pane facing up, `x × normal`).
/// `None` when fewer than three boundary rays meet the plane in front of the camera, or
/// the outline is degenerate.
pub fn pane_from_mask(
    mask: &Mask,
    corner: [u32; 2],
    camera: &Camera,
    (on_plane, normal): (&Vector3<f64>, &Vector3<f64>),
    up: &Vector3<f64>,
) -> Option<FittedPane> {
    // A pane facing up (a skylight) has no horizontal axis of its own: any in-plane one.
    let horizontal = [*up, Vector3::x(), Vector3::y()]
        .iter()
        .find_map(|axis| axis.cross(normal).try_normalize(0.1))?;
    let vertical = normal.cross(&horizontal);
    let mut flat = Vec::new();
    for [x, y] in boundary_pixels(mask) {
        for offset in [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]] {
            let pixel = [
                f64::from(x + corner[0]) + offset[0],
                f64::from(y + corner[1]) + offset[1],
            ];
            let Ok(ray) = camera.ray_in_world(pixel) else {
                continue;
            };
            let facing = normal.dot(&ray.direction);
            if facing.abs() < MIN_RAY_COSINE {
                continue;
            }
            let t = normal.dot(&(on_plane - ray.origin)) / facing;
            if t <= 0.0 {
                continue;
            }
            let d = ray.origin + ray.direction * t - on_plane;
            flat.push([d.dot(&horizontal), d.dot(&vertical)]);
        }
    }
    let hull = convex_hull_2d(flat);
    let (area, [cx, cy]) = polygon_area_centroid(&hull)?;
    Some(FittedPane {
        centroid: on_plane + horizontal * cx + vertical * cy,
        normal: *normal,
        area,
        width: extent(&hull, 0),
        height: extent(&hull, 1),
    })
}

/// The mask's pixels with a 4-neighbour outside it (or on the image's edge).
fn boundary_pixels(mask: &Mask) -> Vec<[u32; 2]> {
    let (w, h) = (mask.width(), mask.height());
    let mut pixels = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let (xi, yi) = (i64::from(x), i64::from(y));
            if !mask.get(xi, yi) {
                continue;
            }
            let outside = [(-1, 0), (1, 0), (0, -1), (0, 1)]
                .iter()
                .any(|&(dx, dy)| !mask.get(xi + dx, yi + dy));
            if outside {
                pixels.push([x, y]);
            }
        }
    }
    pixels
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Pose;
    use crate::testing::cameras::pinhole;

    #[test]
    fn a_frontal_rectangle_mask_outlines_its_rectangle_on_the_plane() {
        // Focal 100 px, centre (64, 48), the plane z = 2: pixel edge u lies at
        // X = (u − 64) / 100 · 2, so pixels [40, 80) × [30, 50) cover X ∈ [−0.48, 0.32],
        // Y ∈ [−0.36, 0.04]: 0.8 × 0.4 m, centred at (−0.08, −0.16, 2).
        let camera = pinhole((128, 96), 100.0, [64.0, 48.0], Pose::identity());
        let rectangle = |x: u32, y: u32| (40..80).contains(&x) && (30..50).contains(&y);
        // A hole and a notch (an under-segmented mask) leave the convex outline as it is.
        let ragged = Mask::from_fn(128, 96, |x, y| {
            rectangle(x, y)
                && !((55..60).contains(&x) && (38..42).contains(&y))
                && !(x >= 70 && y < 36)
                || rectangle(x, y) && (x == 79 || y == 30)
        });
        let normal = Vector3::new(0.0, 0.0, -1.0);
        let up = Vector3::new(0.0, -1.0, 0.0);
        for mask in [Mask::from_fn(128, 96, rectangle), ragged] {
            let on_plane = Vector3::new(0.0, 0.0, 2.0);
            let pane = pane_from_mask(&mask, [0, 0], &camera, (&on_plane, &normal), &up).unwrap();
            assert!((pane.area - 0.32).abs() < 1e-9, "{}", pane.area);
            assert!((pane.width - 0.8).abs() < 1e-9 && (pane.height - 0.4).abs() < 1e-9);
            assert!((pane.centroid - Vector3::new(-0.08, -0.16, 2.0)).norm() < 1e-9);
        }
    }
}
