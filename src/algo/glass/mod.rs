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
//! through its boundary cut by the pane's plane ([`outline`]), once the mask is made the
//! glass the scan shows up to its frame ([`region`]: the pixels that show something in
//! front of the glass taken out, the neighbouring ones that show the glass or what is
//! behind it taken in, the edge between them midway between the two points' lines of
//! sight). Seed 001's is the skeleton's (the frame points contracted by mean shift,
//! [`skeleton`]; their Delaunay triangulation covers exactly their convex hull, whose area
//! is the pane's), which lies on the frame bars, rounded at the corners: 3–15 % short on
//! the scan demo. The plane sits on the glass where the scanner returned from it
//! ([`PanePlane`]): through the skeleton's mean, as in the seed, the reveals pull the pane
//! towards the room (its centre 4–8 cm off on the scan demo). The views of one window are
//! merged by their weighted medians, frontal views weighing most ([`merge_panes`]): a
//! grazing view's pane may sit on the wall.
//!
//! Scale: the band and the wall's ring are shares of the mask's size in pixels, depth
//! clusters are a share of the depth apart, the glass's reach a share of the frame's size,
//! and the skeleton radius follows the frame points' extent and count — no length in
//! metres.

pub mod band;
pub mod dbscan;
pub mod outline;
pub mod pane;
pub mod region;
pub mod see_through;
pub mod skeleton;

use nalgebra::Vector3;
use serde::Serialize;

use crate::algo::damage::geometry::{rms_distance, robust_spread};
use crate::algo::segment::edit::erode;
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
    /// Whether the pane's `object_id` names its window in every image ([`WindowView`]).
    pub identified: bool,
}

/// Options of [`extract_pane`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GlassParams {
    /// How far the band reaches into the hull (twice as far outside it), as a share of the
    /// hull's equivalent diameter (√area) in pixels.
    pub band_fraction: f64,
    /// Smallest reach of the band into the hull, pixels.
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
    /// Whether `instance` names the window in every image (an instance mask's id), not
    /// only in this one (a connected component's number).
    pub identified: bool,
    /// Its mask.
    pub mask: &'a Mask,
    /// The image's camera (its centre is where depths are measured from).
    pub camera: &'a Camera,
    /// The image's pixel ↔ point index.
    pub index: &'a PixelIndex,
}

/// The pane of one window view, `None` when too few frame points are found or the mask
/// comes within its band's reach of the image's border (the window may be cut off).
pub fn extract_pane(
    view: &WindowView<'_>,
    cloud: &PointCloud,
    up: &Vector3<f64>,
    params: &GlassParams,
) -> Option<ViewPane> {
    let (band_px, outward_px) = band::band_reach(view.mask.area(), params);
    if near_border(view.mask, outward_px) {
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
    // How far in front of the plane a pixel's point may lie and still show the glass:
    // within the glass returns' own noise where the plane sits on them (the plane's inlier
    // distance would take in the frame's sides just in front of the glass).
    let mut on_plane_within = tolerance;
    if params.plane == PanePlane::OnGlass {
        let anchor = pane_anchor(view, &inside, cloud, &frame, on_frame, &normal, params);
        fitted.centroid += normal * normal.dot(&(anchor.point - fitted.centroid));
        if let Some(spread) = anchor.returns_spread {
            let floor = MIN_GLASS_NOISE_FRACTION * median;
            on_plane_within = (GLASS_NOISE_SPREADS * spread).max(floor).min(tolerance);
        }
    }
    if params.outline == PaneOutline::Mask {
        let reach = REACH_BANDS * band_px;
        let sight = region::PaneSight {
            view,
            cloud,
            normal,
            on_plane: fitted.centroid,
            tolerance: on_plane_within,
        };
        // Most of what a window's mask shows lies on its glass or behind it: a view whose
        // plane has most of it in front found some other surface, and is left out rather
        // than outlined by its mask as drawn.
        let glass = sight.region(reach as f32)?;
        let plane = (&fitted.centroid, &normal);
        let edge = |inside, outside| sight.edge_direction(inside, outside);
        fitted = outline::pane_from_mask(&glass.mask, glass.corner, view.camera, plane, up, edge)?;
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
        identified: view.identified,
    })
}

/// Where the pane's plane sits: on the glass where the scanner returned from it (the
/// nearest depth cluster of the points well inside the band, [`ANCHOR_MARGIN`], when it
/// lies within [`PANE_RETURN_REACH`] of the frame's size from the frame's plane; with the
/// returns' spread), else on the frame's plane (`on_frame`, the dominant plane's centroid).
fn pane_anchor(
    view: &WindowView<'_>,
    inside: &Mask,
    cloud: &PointCloud,
    frame: &[Vector3<f64>],
    on_frame: Vector3<f64>,
    normal: &Vector3<f64>,
    params: &GlassParams,
) -> PaneAnchor {
    let on_frame_only = PaneAnchor {
        point: on_frame,
        returns_spread: None,
    };
    let margin = ANCHOR_MARGIN * (inside.area() as f32).sqrt();
    let inner = erode(inside, margin);
    let inner = inner.as_slice();
    let centre = view.camera.center_in_world();
    // The points the inner pixels show (a pass over the pixels, not over every point the
    // image holds).
    let mut shown: Vec<u32> = (inner.iter().enumerate())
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
        return on_frame_only;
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
        return on_frame_only;
    };
    let offsets: Vec<f64> = (nearest.iter())
        .map(|&k| normal.dot(&(points[k] - on_frame)))
        .collect();
    let offset = offsets.iter().sum::<f64>() / offsets.len() as f64;
    let size = rms_distance(frame, &on_frame);
    if offset.abs() > PANE_RETURN_REACH * size {
        return on_frame_only;
    }
    let about_plane: Vec<f64> = offsets.iter().map(|o| o - offset).collect();
    PaneAnchor {
        point: on_frame + normal * offset,
        returns_spread: Some(robust_spread(&about_plane)),
    }
}

/// Where a pane's plane sits.
struct PaneAnchor {
    /// A point of the plane.
    point: Vector3<f64>,
    /// The robust spread of the glass returns about the plane, when it sits on them.
    returns_spread: Option<f64>,
}

/// How many robust spreads of the glass returns in front of the plane a pixel's point may
/// lie and still show the glass.
const GLASS_NOISE_SPREADS: f64 = 3.0;

/// The smallest such distance, as a share of the frame's median range (noise-free glass
/// returns have no spread; this is a millimetre at a metre).
const MIN_GLASS_NOISE_FRACTION: f64 = 1e-3;

/// How far the glass region may grow beyond its mask, in band widths: a mask eroded by
/// 3 px (against a 2 px band on the scan demo's panoramas) is carried up to its frame,
/// which bounds the region wherever it is seen.
const REACH_BANDS: f64 = 2.0;

/// How far inside the band, as a share of the size of what it encloses, the points that
/// may be the glass's returns lie: a mask that bleeds over the frame by more than the band
/// (3 px against a 2 px band on the scan demo) brings the frame's front inside the band,
/// and its nearest depth cluster is then the frame, not the glass behind it.
const ANCHOR_MARGIN: f32 = 0.2;

/// How far from the frame's plane, as a share of the frame's RMS radius, the nearest
/// points inside a window may lie and still be its glass (the room behind it is metres
/// away; a pane sits within its frame's depth).
const PANE_RETURN_REACH: f64 = 0.25;

/// Whether `mask` comes within `margin` pixels of the image's edge: its band would leave
/// the image, and the window may be cut off there (a mask a few pixels short of a cut
/// window does not touch the edge). A panorama's seam counts too.
fn near_border(mask: &Mask, margin: f64) -> bool {
    let Some([x0, y0, x1, y1]) = mask.bounds() else {
        return true;
    };
    let margin = margin.ceil() as u32;
    x0 < margin || y0 < margin || x1 + margin >= mask.width() || y1 + margin >= mask.height()
}

/// Panes of the same window from several images, merged. Views of one instance id are
/// one window when the id names it in every image ([`ViewPane::identified`]), however far
/// apart their panes: a view whose plane found the reveal or the room is still that
/// window's, and is outvoted rather than reported as a window of its own. Otherwise panes
/// whose centres are closer than half the smaller one's smaller side are one window,
/// keeping the first one's id. Its centre, area, sides and normal (the views' normals
/// aligned, then renormalized) are the views' weighted medians. A view weighs its frame
/// points times the fourth power of its facing: a view at 60° to the pane (facing ½)
/// weighs a sixteenth of a frontal one, as the reveal hides the pane's near edge from it
/// and its cut points move most with the plane's errors; the median keeps such a view,
/// whose band may have caught only the wall, from pulling the pane (its area up to twice
/// the pane's on the scan demo).
pub fn merge_panes(panes: Vec<ViewPane>) -> Vec<GlassPane> {
    let mut groups: Vec<Vec<ViewPane>> = Vec::new();
    for view in panes {
        let centre = Vector3::from(view.pane.centroid);
        let size = view.pane.width_m.min(view.pane.height_m);
        let same = |g: &&mut Vec<ViewPane>| {
            let first = &g[0];
            if view.identified {
                return first.identified && first.pane.object_id == view.pane.object_id;
            }
            let limit = 0.5 * size.min(first.pane.width_m.min(first.pane.height_m));
            (Vector3::from(first.pane.centroid) - centre).norm() < limit
        };
        match groups.iter_mut().find(same) {
            Some(group) => group.push(view),
            None => groups.push(vec![view]),
        }
    }
    groups.into_iter().map(average).collect()
}

fn average(group: Vec<ViewPane>) -> GlassPane {
    let weight = |v: &ViewPane| v.pane.points.max(1) as f64 * v.facing.powi(4).max(1e-6);
    let weights: Vec<f64> = group.iter().map(weight).collect();
    let reference = Vector3::from(group[0].pane.normal);
    let aligned: Vec<Vector3<f64>> = group
        .iter()
        .map(|v| {
            let n = Vector3::from(v.pane.normal);
            if n.dot(&reference) < 0.0 { -n } else { n }
        })
        .collect();
    let median_of = |values: &[f64]| weighted_median(values, &weights);
    let median = |value: fn(&GlassPane) -> f64| {
        let values: Vec<f64> = group.iter().map(|v| value(&v.pane)).collect();
        median_of(&values)
    };
    let normal = Vector3::from_fn(|axis, _| {
        let values: Vec<f64> = aligned.iter().map(|n| n[axis]).collect();
        median_of(&values)
    });
    GlassPane {
        object_id: group[0].pane.object_id,
        centroid: [
            median(|p| p.centroid[0]),
            median(|p| p.centroid[1]),
            median(|p| p.centroid[2]),
        ],
        normal: normal.try_normalize(1e-12).unwrap_or(reference).into(),
        area_m2: median(|p| p.area_m2),
        width_m: median(|p| p.width_m),
        height_m: median(|p| p.height_m),
        points: group.iter().map(|v| v.pane.points).sum(),
    }
}

/// The value with less than half of the total `weights` below it and at most half above
/// (the mean of the two middle values when the weight splits exactly between them).
fn weighted_median(values: &[f64], weights: &[f64]) -> f64 {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let half = weights.iter().sum::<f64>() / 2.0;
    let mut below = 0.0;
    for (k, &i) in order.iter().enumerate() {
        below += weights[i];
        if below > half {
            return values[i];
        }
        if below == half && k + 1 < order.len() {
            return (values[i] + values[order[k + 1]]) / 2.0;
        }
    }
    values[order[order.len() - 1]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Pose;
    use crate::testing::cameras::pinhole;
    use crate::testing::pixel_index::ShownPoints;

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
        let mut shown = ShownPoints::new(400, 400);
        for y in (100..300).step_by(2) {
            for x in (100..300).step_by(2) {
                let centre = [f64::from(x) + 0.5, f64::from(y) + 0.5];
                shown.show(&camera, [x, y], centre, inside_depth);
            }
        }
        let (index, cloud) = shown.finish();
        // The frame: a ring on z = 4 around the window's 2 × 2 m.
        let frame: Vec<Vector3<f64>> = (0..200)
            .map(|k| {
                let t = f64::from(k) / 200.0 * std::f64::consts::TAU;
                Vector3::new(1.1 * t.cos(), 1.1 * t.sin(), 4.0)
            })
            .collect();
        (camera, mask, index, cloud, frame)
    }

    /// Where the view of the window through `mask` puts its pane's plane (its frame on
    /// z = 4, the normal along z), with the hull inside its band.
    fn anchor_of(
        camera: &Camera,
        mask: &Mask,
        index: &PixelIndex,
        cloud: &PointCloud,
        frame: &[Vector3<f64>],
    ) -> (PaneAnchor, Mask) {
        let view = WindowView {
            instance: 1,
            identified: true,
            mask,
            camera,
            index,
        };
        let params = GlassParams::default();
        let inside = band::frame_points(&view, cloud, &params).inside;
        let (normal, on_frame) = (Vector3::z(), Vector3::new(0.0, 0.0, 4.0));
        let anchor = pane_anchor(&view, &inside, cloud, frame, on_frame, &normal, &params);
        (anchor, inside)
    }

    /// The pane's plane goes onto the glass the scanner returned from, 5 cm behind the
    /// frame; when the nearest points inside are the street 6 m behind, it stays on the
    /// frame.
    #[test]
    fn the_pane_sits_on_its_glass_returns_else_on_the_frame() {
        for (depth, want, on_glass) in [(4.05, 4.05, true), (10.0, 4.0, false)] {
            let (camera, mask, index, cloud, frame) = window(depth);
            let (anchor, _) = anchor_of(&camera, &mask, &index, &cloud, &frame);
            assert!(
                (anchor.point.z - want).abs() < 1e-6,
                "{depth}: {:?}",
                anchor.point
            );
            assert_eq!(anchor.returns_spread.is_some(), on_glass);
        }
    }

    /// A mask that bleeds over its frame by more than the band brings the frame's front
    /// inside the band: a ring 10–16 px inside the mask's edge (the band reaches 10 px)
    /// showing points 4 cm in front of the frame's plane, 9 cm in front of the glass
    /// returns. The plane stays on the glass; from everything inside the band, the two
    /// fall into one depth cluster and the plane sits between them.
    #[test]
    fn a_frame_seen_inside_the_band_does_not_pull_the_pane_onto_it() {
        let (camera, mask, index, cloud, frame) = window(4.05);
        let mut shown = ShownPoints::extend(index, &cloud);
        let ring = |v: u32| (110..116).contains(&v) || (284..290).contains(&v);
        for y in 110..290u32 {
            for x in (110..290u32).filter(|&x| ring(x) || ring(y)) {
                let centre = [f64::from(x) + 0.5, f64::from(y) + 0.5];
                shown.show(&camera, [x, y], centre, 3.96);
            }
        }
        let (index, cloud) = shown.finish();
        let (anchor, inside) = anchor_of(&camera, &mask, &index, &cloud, &frame);
        assert!(inside.get(112, 200), "the ring lies inside the band");
        assert!((anchor.point.z - 4.05).abs() < 1e-6, "{:?}", anchor.point);
    }

    /// Half the weight decides; the other half's values, however wild, do not move it.
    #[test]
    fn the_weighted_median_follows_the_heavier_half() {
        assert_eq!(weighted_median(&[5.0, 1.0, 100.0], &[3.0, 1.0, 1.0]), 5.0);
        assert_eq!(weighted_median(&[1.0, 2.0], &[1.0, 1.0]), 1.5);
        assert_eq!(weighted_median(&[2.0, 9.0, 1.0], &[1.0, 2.0, 1.0]), 5.5);
    }

    /// Two frontal views agree on a pane; a grazing view that placed it on the wall (twice
    /// the area, 15 cm out) weighs a sixteenth of each and is outvoted; a weighted mean
    /// moves the area by 3 % and the plane by 4.5 mm.
    #[test]
    fn a_grazing_view_does_not_move_a_pane_its_frontal_views_agree_on() {
        let view = |area: f64, y: f64, facing: f64| ViewPane {
            pane: GlassPane {
                object_id: 1,
                centroid: [1.0, y, 1.5],
                normal: [0.0, 1.0, 0.0],
                area_m2: area,
                width_m: area.sqrt(),
                height_m: area.sqrt(),
                points: 100,
            },
            facing,
            identified: false,
        };
        let panes = merge_panes(vec![
            view(1.50, -0.15, 1.0),
            view(1.52, -0.15, 1.0),
            view(3.00, 0.0, 0.5),
        ]);
        assert_eq!(panes.len(), 1);
        let pane = &panes[0];
        assert!((1.50..=1.52).contains(&pane.area_m2), "{pane:?}");
        assert_eq!(pane.centroid[1], -0.15);
    }

    /// A grazing view of a thin mask whose plane found the room through the window, 40 cm
    /// in, 70 cm aside and turned 74°: with the window's id known in every image it is
    /// that window's view and is outvoted (the plane's normal stays within 0.1° of the
    /// frontal views'); with only its connected component's number it is a pane of its
    /// own.
    #[test]
    fn views_of_one_identified_window_merge_however_far_apart() {
        let view = |[x, y]: [f64; 2], normal: [f64; 3], points: usize, identified| ViewPane {
            pane: GlassPane {
                object_id: 1,
                centroid: [x, y, 1.5],
                normal,
                area_m2: 1.5,
                width_m: 1.2,
                height_m: 1.25,
                points,
            },
            facing: 0.9,
            identified,
        };
        let turned = [0.96, -0.28, 0.0];
        let views = |identified| {
            vec![
                view([1.0, -0.15], [0.0, 1.0, 0.0], 700, identified),
                view([1.0, -0.15], [0.001, 1.0, 0.0], 500, identified),
                view([0.3, -0.55], turned, 300, identified),
            ]
        };
        let merged = merge_panes(views(true));
        assert_eq!(merged.len(), 1, "{merged:?}");
        let n = Vector3::from(merged[0].normal);
        assert!(n.angle(&Vector3::y()).to_degrees() < 0.1, "{n:?}");
        assert_eq!(merged[0].centroid[1], -0.15);
        assert_eq!(merge_panes(views(false)).len(), 2);
    }

    /// A window whose mask stops a few pixels short of the image's edge may be cut off
    /// there: within the band's outer reach it is left out.
    #[test]
    fn a_mask_within_its_band_of_the_image_edge_counts_as_cut_off() {
        let square = |x0: u32| {
            Mask::from_fn(100, 100, |x, y| {
                (x0..x0 + 40).contains(&x) && (30..70).contains(&y)
            })
        };
        assert!(near_border(&square(0), 4.0));
        assert!(near_border(&square(3), 4.0));
        assert!(!near_border(&square(4), 4.0));
        assert!(near_border(&square(57), 4.0));
        assert!(!near_border(&square(56), 4.0));
    }
}
