//! Glass frames from window masks on images synthesized from scans (SPEC §6, seed 001
//! §3.2.1), and the removal of points seen through glass from glass-embedded objects.
//!
//! Per window mask: the convex hull of its pixels closes an under-segmented mask, and a
//! band along the hull's boundary catches the frame ([`band`]). The band's points come
//! from the image's pixel ↔ point index; the band is cut into angular segments and the
//! points of each are clustered by depth ([`dbscan`]), keeping the nearest cluster (the
//! frame; farther clusters are the scene behind the glass). The pane's orientation is the
//! dominant plane (RANSAC, [`pane`]) of the frame points with the wall around them (a ring
//! beyond the band): the frame alone is a thin ring whose reveals (perpendicular to the
//! pane; they join the frame in depth) and bars seen at a grazing angle tilted it by up to
//! 6.4° on the scan demo, and the seed's PCA by up to 7°. The frame's plane is the offset
//! along that normal holding the most frame points.
//!
//! The pane's outline ([`PaneOutline`]) is, by default, the mask's own edge: the rays
//! through its boundary pixels cut by the pane's plane ([`outline`]), once the mask is
//! made the glass the scan shows up to its frame (the pixels that show something in front
//! of the glass taken out, the neighbouring ones that show the glass or what is behind it
//! taken in). Seed 001's is the skeleton's (the frame points contracted by mean shift,
//! [`skeleton`]; their Delaunay triangulation covers exactly their convex hull, whose area
//! is the pane's), which lies on the frame bars, rounded at the corners: 3–20 % short on
//! the scan demo. The plane sits on the glass where the scanner returned from it
//! ([`PanePlane`]): through the skeleton's mean, as in the seed, the reveals pull the pane
//! towards the room (its centre 4–8 cm off on the scan demo). The views of one window are averaged, frontal views weighing
//! most ([`merge_panes`]).
//!
//! Scale: the band and the wall's ring are shares of the mask's size in pixels, depth
//! clusters are a share of the depth apart, the glass's reach a share of the frame's size,
//! and the skeleton radius follows the frame points' extent and count — no length in
//! metres.

pub mod band;
pub mod dbscan;
pub mod outline;
pub mod pane;
pub mod see_through;
pub mod skeleton;

use nalgebra::Vector3;
use serde::Serialize;

use crate::algo::damage::geometry::rms_distance;
use crate::model::{Camera, Mask, NO_POINT, PixelIndex, PointCloud};
use dbscan::dbscan_1d;

pub use skeleton::SkeletonParams;

/// One glass pane found.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GlassPane {
    /// The window's instance id.
    pub object_id: u32,
    /// Centre of the pane.
    pub centroid: [f64; 3],
    /// Unit normal of the pane's plane.
    pub normal: [f64; 3],
    /// Area.
    pub area_m2: f64,
    /// Extent along the plane's horizontal axis.
    pub width_m: f64,
    /// Extent along the plane's other axis.
    pub height_m: f64,
    /// Frame points the pane was fitted to.
    pub points: usize,
}

/// A pane as one view sees it, for [`merge_panes`].
#[derive(Clone, Debug, PartialEq)]
pub struct ViewPane {
    /// The pane.
    pub pane: GlassPane,
    /// |cos| of the angle between the view's line of sight to the pane and its normal.
    pub facing: f64,
}

/// Options of [`extract_pane`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GlassParams {
    /// Band half-width as a share of the hull's equivalent diameter (√area) in pixels.
    pub band_fraction: f64,
    /// Smallest band half-width, pixels.
    pub min_band_px: f64,
    /// Angular segments of the band, each clustered on its own.
    pub segments: usize,
    /// Depth clustering ε as a share of the segment's median depth.
    pub depth_eps_fraction: f64,
    /// DBSCAN's minimum points of a core point.
    pub min_points: usize,
    /// Inlier distance of the frame's dominant plane, as a share of its median depth.
    pub plane_tolerance_fraction: f64,
    /// Outer edge of the ring around the window whose points (the wall) join the frame's
    /// in the pane's orientation, as a share of the hull's equivalent diameter.
    pub surround_fraction: f64,
    /// The mean-shift skeleton.
    pub skeleton: SkeletonParams,
    /// Where the pane's plane sits along its normal.
    pub plane: PanePlane,
    /// What outlines the pane in its plane.
    pub outline: PaneOutline,
}

/// What outlines a pane in its plane.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PaneOutline {
    /// The boundary rays of the glass the mask points at, bounded by the frame as the scan
    /// shows it, cut by the plane ([`outline`]): the glass's own edge.
    #[default]
    Mask,
    /// Seed 001's: the convex hull of the frame skeleton ([`skeleton`]).
    Skeleton,
}

/// Where a pane's plane sits along its normal (its outline is the frame skeleton's).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PanePlane {
    /// On the glass where the scanner returned from it (the nearest points well inside
    /// the mask, when they lie within the frame's reach), else on the frame's dominant
    /// plane: the reveals, perpendicular to the pane, do not pull it towards the room.
    #[default]
    OnGlass,
    /// Seed 001's: through the mean of the frame's skeleton, reveals included.
    Skeleton,
}

impl GlassParams {
    /// The default [`Self::depth_eps_fraction`], shared with propagation's see-through test.
    pub const DEFAULT_DEPTH_EPS: f64 = 0.02;
    /// The default [`Self::min_points`].
    pub const DEFAULT_MIN_POINTS: usize = 5;
}

impl Default for GlassParams {
    fn default() -> Self {
        Self {
            band_fraction: 0.05,
            min_band_px: 2.0,
            segments: 8,
            depth_eps_fraction: Self::DEFAULT_DEPTH_EPS,
            min_points: Self::DEFAULT_MIN_POINTS,
            plane_tolerance_fraction: 0.005,
            surround_fraction: 0.3,
            skeleton: SkeletonParams::default(),
            plane: PanePlane::default(),
            outline: PaneOutline::default(),
        }
    }
}

/// One window as one image shows it.
#[derive(Clone, Copy, Debug)]
pub struct WindowView<'a> {
    /// The window's instance id.
    pub instance: u32,
    /// Its mask.
    pub mask: &'a Mask,
    /// The image's camera (its centre is where depths are measured from).
    pub camera: &'a Camera,
    /// The image's pixel ↔ point index.
    pub index: &'a PixelIndex,
}

/// The pane of one window view, `None` when too few frame points are found or the mask
/// touches the image's border (the window is cut off; a panorama's seam counts too).
pub fn extract_pane(
    view: &WindowView<'_>,
    cloud: &PointCloud,
    up: &Vector3<f64>,
    params: &GlassParams,
) -> Option<ViewPane> {
    if touches_border(view.mask) {
        return None;
    }
    let band::WindowBand {
        frame,
        surround: mut around,
        inside,
    } = band::frame_points(view, cloud, params);
    if frame.len() < 10 {
        return None;
    }
    let seed = u64::from(view.instance);
    let centre = view.camera.center_in_world();
    let mut depths: Vec<f64> = frame.iter().map(|p| (p - centre).norm()).collect();
    let mid = depths.len() / 2;
    let median = *depths.select_nth_unstable_by(mid, f64::total_cmp).1;
    let mut rng = crate::util::rng::SplitMix64::new(seed);
    let tolerance = params.plane_tolerance_fraction * median;
    // The orientation from the wall around the window with the frame: the frame alone
    // is a thin ring whose reveals and grazing bars tilt its plane (by up to 6.4° on the
    // scan demo). Facing the camera, so the views of one pane agree.
    around.extend_from_slice(&frame);
    let (normal, _) = pane::dominant_plane(&around, tolerance, &mut rng)?;
    let normal = if normal.dot(&(centre - frame[0])) < 0.0 {
        -normal
    } else {
        normal
    };
    let on_frame = pane::dominant_offset(&frame, &normal, tolerance)?;
    let radius = skeleton::default_radius(&frame);
    let skeleton = skeleton::mean_shift_skeleton(&frame, radius, &params.skeleton, seed);
    let mut fitted = pane::fit_pane_with_normal(&skeleton, &normal, up)?;
    if params.plane == PanePlane::OnGlass {
        let on_glass = pane_anchor(view, &inside, cloud, &frame, on_frame, &normal, params);
        fitted.centroid += normal * normal.dot(&(on_glass - fitted.centroid));
    }
    if params.outline == PaneOutline::Mask {
        let reach =
            (params.band_fraction * (view.mask.area() as f64).sqrt()).max(params.min_band_px);
        let glass = glass_region(
            view,
            cloud,
            &normal,
            &fitted.centroid,
            tolerance,
            reach as f32,
        );
        let (mask, corner) = glass.as_ref().map_or((view.mask, [0, 0]), |(m, c)| (m, *c));
        let plane = (&fitted.centroid, &normal);
        fitted = outline::pane_from_mask(mask, corner, view.camera, plane, up)?;
    }
    let sight = (fitted.centroid - centre).try_normalize(1e-12)?;
    Some(ViewPane {
        pane: GlassPane {
            object_id: view.instance,
            centroid: fitted.centroid.into(),
            normal: fitted.normal.into(),
            area_m2: fitted.area,
            width_m: fitted.width,
            height_m: fitted.height,
            points: frame.len(),
        },
        facing: sight.dot(&normal).abs(),
    })
}

/// The glass the window's mask points at, as the image's index shows it: the mask
/// without the pixels that show a point in front of the pane's plane (towards the camera,
/// by more than `tolerance`, the plane's own inlier distance), then grown into the
/// neighbouring pixels that show the glass or what lies behind it, up to `reach` pixels
/// from the mask. Through a window nothing lies in front of its glass, so the frame bounds
/// the glass on every side: a mask that bleeds over the frame loses the bleed, one that
/// stops short of it (eroded, or shifted) is carried up to it. The region comes in a crop
/// of the image, with the crop's corner; `None` when it keeps less than half of the mask.
fn glass_region(
    view: &WindowView<'_>,
    cloud: &PointCloud,
    normal: &Vector3<f64>,
    on_plane: &Vector3<f64>,
    tolerance: f64,
    reach: f32,
) -> Option<(Mask, [u32; 2])> {
    let mask = view.mask;
    let (w, h) = (mask.width(), mask.height());
    // The work stays within the mask's box widened by the reach (a window is a small part
    // of a 26 MP panorama); `image_pixel` maps the crop's pixels to the image's.
    let [x0, y0, x1, y1] = mask.bounds()?;
    let margin = reach.ceil() as u32 + 1;
    let (cx, cy) = (x0.saturating_sub(margin), y0.saturating_sub(margin));
    let (cw, ch) = ((x1 + margin + 1).min(w) - cx, (y1 + margin + 1).min(h) - cy);
    let image_pixel = |x: u32, y: u32| (y + cy) as usize * w as usize + (x + cx) as usize;
    let in_mask = |x: u32, y: u32| mask.get(i64::from(x + cx), i64::from(y + cy));
    let shows_glass = |pixel: usize| match view.index.pixel_point.get(pixel) {
        Some(&point) if point != NO_POINT => {
            normal.dot(&(cloud.world_position(point as usize) - on_plane)) <= tolerance
        }
        _ => true,
    };
    let crop = Mask::from_fn(cw, ch, in_mask);
    let trimmed = Mask::from_fn(cw, ch, |x, y| {
        in_mask(x, y) && shows_glass(image_pixel(x, y))
    });
    let seed = crate::algo::segment::edit::keep_largest_component(&trimmed);
    if 2 * seed.area() < crop.area() {
        return None;
    }
    let within = crate::algo::segment::edit::dilate(&crop, reach);
    let (cw, ch) = (cw as usize, ch as usize);
    let mut glass: Vec<u8> = seed.as_slice().to_vec();
    let mut frontier: Vec<usize> = (0..cw * ch).filter(|&i| glass[i] != 0).collect();
    while let Some(i) = frontier.pop() {
        let (x, y) = (i % cw, i / cw);
        let neighbours = [
            (x > 0).then(|| i - 1),
            (x + 1 < cw).then(|| i + 1),
            (y > 0).then(|| i - cw),
            (y + 1 < ch).then(|| i + cw),
        ];
        for j in neighbours.into_iter().flatten() {
            let (jx, jy) = ((j % cw) as u32, (j / cw) as u32);
            if glass[j] == 0 && within.as_slice()[j] != 0 && shows_glass(image_pixel(jx, jy)) {
                glass[j] = 1;
                frontier.push(j);
            }
        }
    }
    Some((Mask::from_binary(cw as u32, ch as u32, glass)?, [cx, cy]))
}

/// A point of the pane's plane: on the glass where the scanner returned from it (the
/// nearest depth cluster of the points `inside` the band, when it lies within
/// [`PANE_RETURN_REACH`] of the frame's size from the frame's plane), else on the frame's
/// plane (`on_frame`, the dominant plane's centroid).
fn pane_anchor(
    view: &WindowView<'_>,
    inside: &Mask,
    cloud: &PointCloud,
    frame: &[Vector3<f64>],
    on_frame: Vector3<f64>,
    normal: &Vector3<f64>,
    params: &GlassParams,
) -> Vector3<f64> {
    let inside = inside.as_slice();
    let centre = view.camera.center_in_world();
    // The points the inner pixels show (a pass over the pixels, not over every point the
    // image holds).
    let mut shown: Vec<u32> = (inside.iter().enumerate())
        .filter(|&(_, &v)| v != 0)
        .filter_map(|(pixel, _)| view.index.pixel_point.get(pixel).copied())
        .filter(|&point| point != NO_POINT)
        .collect();
    shown.sort_unstable();
    shown.dedup();
    let points: Vec<Vector3<f64>> = (shown.iter())
        .map(|&point| cloud.world_position(point as usize))
        .collect();
    let depths: Vec<f64> = points.iter().map(|p| (p - centre).norm()).collect();
    if depths.is_empty() {
        return on_frame;
    }
    let mut sorted = depths.clone();
    let mid = sorted.len() / 2;
    let median = *sorted.select_nth_unstable_by(mid, f64::total_cmp).1;
    let Some(nearest) = dbscan_1d(
        &depths,
        params.depth_eps_fraction * median,
        params.min_points,
    )
    .into_iter()
    .next() else {
        return on_frame;
    };
    let offset = nearest
        .iter()
        .map(|&k| normal.dot(&(points[k] - on_frame)))
        .sum::<f64>()
        / nearest.len() as f64;
    let size = rms_distance(frame, &on_frame);
    if offset.abs() <= PANE_RETURN_REACH * size {
        on_frame + normal * offset
    } else {
        on_frame
    }
}

/// How far from the frame's plane, as a share of the frame's RMS radius, the nearest
/// points inside a window may lie and still be its glass (the room behind it is metres
/// away; a pane sits within its frame's depth).
const PANE_RETURN_REACH: f64 = 0.25;

fn touches_border(mask: &crate::model::Mask) -> bool {
    let (w, h) = (i64::from(mask.width()), i64::from(mask.height()));
    (0..w).any(|x| mask.get(x, 0) || mask.get(x, h - 1))
        || (0..h).any(|y| mask.get(0, y) || mask.get(w - 1, y))
}

/// Panes of the same window from several images, merged: panes whose centres are closer
/// than half the smaller one's smaller side are one window, averaged (normals aligned
/// first), keeping the first one's id. A view weighs its frame points times the fourth
/// power of its facing: a view at 60° to the pane (facing ½) weighs a sixteenth of a
/// frontal one, as the reveal hides the pane's near edge from it and its cut points
/// move most with the plane's errors.
pub fn merge_panes(panes: Vec<ViewPane>) -> Vec<GlassPane> {
    let mut groups: Vec<Vec<ViewPane>> = Vec::new();
    for view in panes {
        let centre = Vector3::from(view.pane.centroid);
        let size = view.pane.width_m.min(view.pane.height_m);
        let near = groups.iter_mut().find(|g| {
            let first = &g[0].pane;
            let limit = 0.5 * size.min(first.width_m.min(first.height_m));
            (Vector3::from(first.centroid) - centre).norm() < limit
        });
        match near {
            Some(group) => group.push(view),
            None => groups.push(vec![view]),
        }
    }
    groups.into_iter().map(average).collect()
}

fn average(group: Vec<ViewPane>) -> GlassPane {
    let weight = |v: &ViewPane| v.pane.points.max(1) as f64 * v.facing.powi(4).max(1e-6);
    let total: f64 = group.iter().map(weight).sum();
    let reference = Vector3::from(group[0].pane.normal);
    let mut centre = Vector3::zeros();
    let mut normal = Vector3::zeros();
    let (mut area, mut width, mut height) = (0.0, 0.0, 0.0);
    for view in &group {
        let (w, p) = (weight(view) / total, &view.pane);
        centre += Vector3::from(p.centroid) * w;
        let n = Vector3::from(p.normal);
        normal += if n.dot(&reference) < 0.0 { -n } else { n } * w;
        area += p.area_m2 * w;
        width += p.width_m * w;
        height += p.height_m * w;
    }
    GlassPane {
        object_id: group[0].pane.object_id,
        centroid: centre.into(),
        normal: normal.try_normalize(1e-12).unwrap_or(reference).into(),
        area_m2: area,
        width_m: width,
        height_m: height,
        points: group.iter().map(|v| v.pane.points).sum(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Pose;
    use crate::testing::cameras::pinhole;

    /// A 200 × 200 px window 4 m in front of a camera whose frame face is the plane z = 4;
    /// behind it, points at `inside_depth` fill every fourth pixel of the mask.
    fn window(inside_depth: f64) -> (Camera, Mask, PixelIndex, PointCloud, Vec<Vector3<f64>>) {
        let camera = pinhole((400, 400), 400.0, [200.0, 200.0], Pose::identity());
        let mut mask = Mask::new(400, 400);
        for y in 100..300 {
            for x in 100..300 {
                mask.set(x, y, true);
            }
        }
        let mut world = Vec::new();
        let mut point_pixel = Vec::new();
        let mut pixel_point = vec![NO_POINT; 400 * 400];
        for y in (100..300).step_by(2) {
            for x in (100..300).step_by(2) {
                let direction = camera.unproject([x as f64 + 0.5, y as f64 + 0.5]).unwrap();
                let p = direction * (inside_depth / direction.z);
                let pixel = y as u32 * 400 + x as u32;
                point_pixel.push((world.len() as u32, pixel));
                pixel_point[pixel as usize] = world.len() as u32;
                world.push([p.x, p.y, p.z]);
            }
        }
        let index = PixelIndex {
            width: 400,
            height: 400,
            cloud_len: world.len() as u64,
            pixel_point,
            point_pixel,
        };
        // The frame: a ring on z = 4 around the window's 2 × 2 m.
        let frame: Vec<Vector3<f64>> = (0..200)
            .map(|k| {
                let t = f64::from(k) / 200.0 * std::f64::consts::TAU;
                Vector3::new(1.1 * t.cos(), 1.1 * t.sin(), 4.0)
            })
            .collect();
        (
            camera,
            mask,
            index,
            PointCloud::from_world_positions(&world),
            frame,
        )
    }

    /// The pane's plane goes onto the glass the scanner returned from, 5 cm behind the
    /// frame; when the nearest points inside are the street 6 m behind, it stays on the
    /// frame.
    #[test]
    fn the_pane_sits_on_its_glass_returns_else_on_the_frame() {
        let normal = Vector3::z();
        let on_frame = Vector3::new(0.0, 0.0, 4.0);
        for (depth, want) in [(4.05, 4.05), (10.0, 4.0)] {
            let (camera, mask, index, cloud, frame) = window(depth);
            let view = WindowView {
                instance: 1,
                mask: &mask,
                camera: &camera,
                index: &index,
            };
            let params = GlassParams::default();
            let inside = band::frame_points(&view, &cloud, &params).inside;
            let anchor = pane_anchor(&view, &inside, &cloud, &frame, on_frame, &normal, &params);
            assert!((anchor.z - want).abs() < 1e-6, "{depth}: {anchor:?}");
        }
    }
}
