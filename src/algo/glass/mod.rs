//! Glass frames from window masks on images synthesized from scans (SPEC §6, seed 001
//! §3.2.1), and the removal of points seen through glass from glass-embedded objects.
//!
//! Per window mask: the convex hull of its pixels closes an under-segmented mask, and a
//! band along the hull's boundary catches the frame ([`band`]). The band's points come
//! from the image's pixel ↔ point index; the band is cut into angular segments and the
//! points of each are clustered by depth ([`dbscan`]), keeping the nearest cluster (the
//! frame; farther clusters are the scene behind the glass). The frame points are
//! skeletonized by mean shift ([`skeleton`]) and the pane is the skeleton's outline in
//! the pane's plane: its Delaunay triangulation covers exactly the skeleton's convex
//! hull, whose area is the pane's ([`pane`]). The seed fits that plane by PCA of the
//! skeleton; here its normal is the frame points' dominant plane (RANSAC), because the
//! nearest depth cluster also holds the window reveals (perpendicular to the pane; they
//! join the frame in depth) and PCA tilts towards them (by up to 7° on the scan demo with
//! exact masks; `BENCHMARKS.md` has the dominant plane's errors).
//!
//! Scale: the band is a fixed share of the mask's size in pixels, depth clusters are a
//! share of the depth apart, and the skeleton radius follows the frame points' extent and
//! count — no length in metres.

pub mod band;
pub mod dbscan;
pub mod pane;
pub mod see_through;
pub mod skeleton;

use nalgebra::Vector3;
use serde::Serialize;

use crate::model::{Camera, Mask, PixelIndex, PointCloud};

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
    /// The mean-shift skeleton.
    pub skeleton: SkeletonParams,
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
            skeleton: SkeletonParams::default(),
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
) -> Option<GlassPane> {
    if touches_border(view.mask) {
        return None;
    }
    let frame = band::frame_points(view, cloud, params);
    if frame.len() < 10 {
        return None;
    }
    let seed = u64::from(view.instance);
    let radius = skeleton::default_radius(&frame);
    let skeleton = skeleton::mean_shift_skeleton(&frame, radius, &params.skeleton, seed);
    let centre = view.camera.center_in_world();
    let mut depths: Vec<f64> = frame.iter().map(|p| (p - centre).norm()).collect();
    let mid = depths.len() / 2;
    let median = *depths.select_nth_unstable_by(mid, f64::total_cmp).1;
    let mut rng = crate::util::rng::SplitMix64::new(seed);
    let normal = pane::dominant_normal(&frame, params.plane_tolerance_fraction * median, &mut rng)?;
    let fitted = pane::fit_pane_with_normal(&skeleton, &normal, up)?;
    Some(GlassPane {
        object_id: view.instance,
        centroid: fitted.centroid.into(),
        normal: fitted.normal.into(),
        area_m2: fitted.area,
        width_m: fitted.width,
        height_m: fitted.height,
        points: frame.len(),
    })
}

fn touches_border(mask: &crate::model::Mask) -> bool {
    let (w, h) = (i64::from(mask.width()), i64::from(mask.height()));
    (0..w).any(|x| mask.get(x, 0) || mask.get(x, h - 1))
        || (0..h).any(|y| mask.get(0, y) || mask.get(w - 1, y))
}

/// Panes of the same window from several images, merged: panes whose centres are closer
/// than half the smaller one's smaller side are one window, averaged with their frame
/// point counts as weights (normals aligned first), keeping the first one's id.
pub fn merge_panes(panes: Vec<GlassPane>) -> Vec<GlassPane> {
    let mut groups: Vec<Vec<GlassPane>> = Vec::new();
    for pane in panes {
        let centre = Vector3::from(pane.centroid);
        let size = pane.width_m.min(pane.height_m);
        let near = groups.iter_mut().find(|g| {
            let first = &g[0];
            let limit = 0.5 * size.min(first.width_m.min(first.height_m));
            (Vector3::from(first.centroid) - centre).norm() < limit
        });
        match near {
            Some(group) => group.push(pane),
            None => groups.push(vec![pane]),
        }
    }
    groups.into_iter().map(average).collect()
}

fn average(group: Vec<GlassPane>) -> GlassPane {
    let weight = |p: &GlassPane| p.points.max(1) as f64;
    let total: f64 = group.iter().map(weight).sum();
    let reference = Vector3::from(group[0].normal);
    let mut centre = Vector3::zeros();
    let mut normal = Vector3::zeros();
    let (mut area, mut width, mut height) = (0.0, 0.0, 0.0);
    for p in &group {
        let w = weight(p) / total;
        centre += Vector3::from(p.centroid) * w;
        let n = Vector3::from(p.normal);
        normal += if n.dot(&reference) < 0.0 { -n } else { n } * w;
        area += p.area_m2 * w;
        width += p.width_m * w;
        height += p.height_m * w;
    }
    GlassPane {
        object_id: group[0].object_id,
        centroid: centre.into(),
        normal: normal.try_normalize(1e-12).unwrap_or(reference).into(),
        area_m2: area,
        width_m: width,
        height_m: height,
        points: group.iter().map(|p| p.points).sum(),
    }
}
