//! The 3D lasso: which cloud points project inside a polygon drawn on the view.
//!
//! The polygon is rasterized once into a viewport-sized mask (the same scanline fill the
//! photo lasso uses), then every point is projected with the view's `clip_from_world` and
//! looked up — one matrix multiply per point, over all cores (rayon), so a 250 k-point
//! cloud takes a few milliseconds. The selection goes through the cloud: hidden points behind the visible
//! surface are selected too (CloudCompare's segmentation tool behaves the same way).

use glam::{Mat4, Vec4};
use rayon::prelude::*;

use crate::algo::segment::edit::fill_polygon;
use crate::model::Mask;

/// Indices of the `positions` (render-frame metres) whose projection through
/// `clip_from_world` falls inside `polygon_px` (viewport pixels, y down) of a viewport
/// `viewport_px` large. Points behind the eye or outside the depth range are left out.
pub fn points_in_lasso(
    positions: &[[f32; 3]],
    clip_from_world: Mat4,
    viewport_px: [u32; 2],
    polygon_px: &[[f64; 2]],
) -> Vec<u32> {
    let [w, h] = viewport_px;
    if polygon_px.len() < 3 || w == 0 || h == 0 {
        return Vec::new();
    }
    let mut inside = Mask::new(w, h);
    fill_polygon(&mut inside, polygon_px, true);
    positions
        .par_iter()
        .enumerate()
        .filter_map(|(i, p)| {
            let clip = clip_from_world * Vec4::new(p[0], p[1], p[2], 1.0);
            if clip.w <= 0.0 {
                return None;
            }
            let ndc = clip.truncate() / clip.w;
            if !(0.0..=1.0).contains(&ndc.z) {
                return None;
            }
            let x = (0.5 * (ndc.x + 1.0) * w as f32).floor() as i64;
            let y = (0.5 * (1.0 - ndc.y) * h as f32).floor() as i64;
            inside.get(x, y).then_some(i as u32)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::ViewCamera;
    use glam::Vec3;

    /// A camera on +z looking at the origin: x right, y up on screen.
    fn camera() -> ViewCamera {
        ViewCamera {
            eye: Vec3::new(0.0, 0.0, 10.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y_rad: 90f32.to_radians(),
            near: 0.1,
            far: 100.0,
            window: None,
        }
    }

    #[test]
    fn selects_the_points_inside_the_polygon_only() {
        let cam = camera();
        let clip_from_world = cam.clip_from_view(1.0) * cam.view_from_world();
        // At distance 10 with a 90° field of view the 200 px viewport spans x ∈ [−10, 10].
        let positions = [
            [-5.0, 5.0, 0.0],  // upper left quadrant: inside
            [5.0, 5.0, 0.0],   // upper right: outside
            [-5.0, -5.0, 0.0], // lower left: outside
            [-5.0, 5.0, 20.0], // upper left but behind the eye
            [-2.0, 2.0, -5.0], // upper left, further away: inside
        ];
        // The upper-left quarter of the viewport (pixels, y down).
        let polygon = [[0.0, 0.0], [100.0, 0.0], [100.0, 100.0], [0.0, 100.0]];
        let picked = points_in_lasso(&positions, clip_from_world, [200, 200], &polygon);
        assert_eq!(picked, vec![0, 4]);
    }

    #[test]
    fn a_degenerate_polygon_selects_nothing() {
        let cam = camera();
        let clip_from_world = cam.clip_from_view(1.0) * cam.view_from_world();
        let picked = points_in_lasso(
            &[[0.0, 0.0, 0.0]],
            clip_from_world,
            [100, 100],
            &[[0.0, 0.0], [100.0, 100.0]],
        );
        assert!(picked.is_empty());
    }
}
