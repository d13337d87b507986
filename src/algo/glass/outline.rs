//! A pane's outline from its mask: the rays through the mask's boundary pixels, cut by the
//! pane's plane, trace the glass's own edge. The frame skeleton's hull lies on the frame
//! bars instead, rounded at the corners by the mean shift and thinned where a bar is seen
//! at a grazing angle (its area 3–15 % short on the scan demo).
//!
//! Each side between a pixel of the mask and one outside it contributes its two corners
//! (the outline covers whole pixels), or the one line of sight the caller places that edge
//! on; the pane is convex, so its outline is the convex hull of the cut points in the
//! plane (holes and notches of an under-segmented mask do not count).

use nalgebra::Vector3;

use super::pane::{FittedPane, convex_hull_2d, extent, polygon_area_centroid};
use crate::model::{Camera, Mask};

/// Rays meeting the plane at less than this cosine (about 87°) are left out: their cut
/// point runs off to the horizon.
const MIN_RAY_COSINE: f64 = 0.05;

/// The pane in the plane through `on_plane` with unit `normal` (`plane`), outlined by the
/// boundary of `mask`, a crop of `camera`'s image whose pixel (0, 0) is the image's
/// `corner`; the horizontal axis is `up × normal` (for a pane facing up, `x × normal`).
/// `edge_direction(inside, outside)` (image pixels) gives the world direction of the line
/// of sight through an edge where the caller knows better than the pixels' shared side.
/// `None` when fewer than three boundary rays meet the plane in front of the camera, or
/// the outline is degenerate.
pub fn pane_from_mask(
    mask: &Mask,
    corner: [u32; 2],
    camera: &Camera,
    (on_plane, normal): (&Vector3<f64>, &Vector3<f64>),
    up: &Vector3<f64>,
    edge_direction: impl Fn([i64; 2], [i64; 2]) -> Option<Vector3<f64>>,
) -> Option<FittedPane> {
    // A pane facing up (a skylight) has no horizontal axis of its own: any in-plane one.
    let horizontal = [*up, Vector3::x(), Vector3::y()]
        .iter()
        .find_map(|axis| axis.cross(normal).try_normalize(0.1))?;
    let vertical = normal.cross(&horizontal);
    let centre = camera.center_in_world();
    let mut flat = Vec::new();
    let mut cut = |direction: Vector3<f64>| {
        let facing = normal.dot(&direction);
        if facing.abs() < MIN_RAY_COSINE {
            return;
        }
        let t = normal.dot(&(on_plane - centre)) / facing;
        if t > 0.0 {
            let d = centre + direction * t - on_plane;
            flat.push([d.dot(&horizontal), d.dot(&vertical)]);
        }
    };
    let [cx, cy] = corner.map(i64::from);
    for ([x, y], [dx, dy]) in boundary_sides(mask) {
        let (inside, outside) = ([x + cx, y + cy], [x + dx + cx, y + dy + cy]);
        if let Some(direction) = edge_direction(inside, outside) {
            cut(direction);
            continue;
        }
        // The shared side's two corners: on the far side of the pixel along the step.
        let (x, y) = ((x + cx) as f64, (y + cy) as f64);
        let ends = if dx != 0 {
            let u = x + f64::from(u8::from(dx > 0));
            [[u, y], [u, y + 1.0]]
        } else {
            let v = y + f64::from(u8::from(dy > 0));
            [[x, v], [x + 1.0, v]]
        };
        for pixel in ends {
            if let Ok(ray) = camera.ray_in_world(pixel) {
                cut(ray.direction);
            }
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

/// The mask's pixels with a 4-neighbour outside it (or beyond the image's edge), once per
/// such neighbour, with the step to it.
fn boundary_sides(mask: &Mask) -> Vec<([i64; 2], [i64; 2])> {
    let mut sides = Vec::new();
    for y in 0..i64::from(mask.height()) {
        for x in 0..i64::from(mask.width()) {
            if !mask.get(x, y) {
                continue;
            }
            for step in [[-1, 0], [1, 0], [0, -1], [0, 1]] {
                if !mask.get(x + step[0], y + step[1]) {
                    sides.push(([x, y], step));
                }
            }
        }
    }
    sides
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
            let pane = pane_from_mask(&mask, [0, 0], &camera, (&on_plane, &normal), &up, |_, _| {
                None
            })
            .unwrap();
            assert!((pane.area - 0.32).abs() < 1e-9, "{}", pane.area);
            assert!((pane.width - 0.8).abs() < 1e-9 && (pane.height - 0.4).abs() < 1e-9);
            assert!((pane.centroid - Vector3::new(-0.08, -0.16, 2.0)).norm() < 1e-9);
        }
    }

    /// Where the caller places an edge, its line of sight replaces the pixels' shared
    /// side: every side at the midpoint of its two pixel centres cuts the rectangle's
    /// corners by half a pixel, 4 × ⅛ px² (at 0.02 m per pixel) off its 0.32 m².
    #[test]
    fn a_placed_edge_replaces_the_pixels_shared_side() {
        let camera = pinhole((128, 96), 100.0, [64.0, 48.0], Pose::identity());
        let mask = Mask::from_fn(128, 96, |x, y| {
            (40..80).contains(&x) && (30..50).contains(&y)
        });
        let (on_plane, normal) = (Vector3::new(0.0, 0.0, 2.0), Vector3::new(0.0, 0.0, -1.0));
        let up = Vector3::new(0.0, -1.0, 0.0);
        let midpoint = |inside: [i64; 2], outside: [i64; 2]| {
            let centre = |p: [i64; 2]| [p[0] as f64 + 0.5, p[1] as f64 + 0.5];
            let (a, b) = (centre(inside), centre(outside));
            Some(
                camera
                    .ray_in_world([(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0])
                    .unwrap()
                    .direction,
            )
        };
        let pane = pane_from_mask(&mask, [0, 0], &camera, (&on_plane, &normal), &up, midpoint);
        let want = 0.32 - 4.0 * 0.125 * 0.02 * 0.02;
        assert!((pane.unwrap().area - want).abs() < 1e-9);
    }
}
