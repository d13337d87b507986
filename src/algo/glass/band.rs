//! The frame points of a window view: the index's points in the band along the mask's
//! convex hull, per angular segment of the band the nearest depth cluster (seed 001); and
//! the same of the ring beyond the band, the wall the window sits in.

use nalgebra::Vector3;

use super::dbscan::dbscan_1d;
use super::{GlassParams, PaneOutline, WindowView};
use crate::algo::segment::edit::dilate;
use crate::algo::segment::edit::hull::{band_and_inside, convex_hull_mask};
use crate::model::{Mask, PointCloud};

/// How far the band reaches outside the hull, in multiples of its reach inside, for the
/// mask's outline. A mask that stops short of its frame (eroded by 3 px against a 2 px
/// reach on the scan demo's panoramas) otherwise leaves the frame out of the band, whose
/// nearest depth cluster is then what the window shows behind it (the pane was placed
/// 17 m out, or lost). Seed 001's skeleton outline keeps the seed's even band: the
/// skeleton follows the band outwards.
const OUTWARD_BANDS: f64 = 2.0;

/// How far the band reaches into and out of a mask's hull of `area` pixels, in pixels.
pub fn band_reach(area: usize, params: &GlassParams) -> (f64, f64) {
    let inward = (params.band_fraction * (area as f64).sqrt()).max(params.min_band_px);
    let outward = match params.outline {
        PaneOutline::Mask => OUTWARD_BANDS * inward,
        PaneOutline::Skeleton => inward,
    };
    (inward, outward)
}

/// A point of the band.
struct BandPoint {
    position: Vector3<f64>,
    depth: f64,
}

/// A window view's frame points, the wall around them and what lies inside its band.
pub struct WindowBand {
    /// World positions of the frame points.
    pub frame: Vec<Vector3<f64>>,
    /// World positions of the wall the window sits in: the ring beyond the band, out to
    /// `surround_fraction` of the hull's equivalent diameter, whose plane is the pane's
    /// orientation (per angular segment the nearest depth cluster, as the frame's).
    pub surround: Vec<Vector3<f64>>,
    /// The mask's hull inside the band (where the glass is, away from the frame).
    pub inside: Mask,
}

/// The frame points of `view`, the wall around them, and its hull inside the band.
pub fn frame_points(view: &WindowView<'_>, cloud: &PointCloud, params: &GlassParams) -> WindowBand {
    let hull = convex_hull_mask(view.mask);
    let area = hull.area();
    if area == 0 {
        return WindowBand {
            frame: Vec::new(),
            surround: Vec::new(),
            inside: hull,
        };
    }
    let side = (area as f64).sqrt();
    let (band_px, outward_px) = band_reach(area, params);
    let (band, inside) = band_and_inside(&hull, band_px as f32, outward_px as f32);
    let far_px = (params.surround_fraction * side).max(outward_px + 1.0);
    let far = dilate(&hull, far_px as f32);
    // The band and what it encloses are the hull widened by the band: the ring is beyond.
    let ring: Vec<u8> = (far.as_slice().iter())
        .zip(band.as_slice().iter().zip(inside.as_slice()))
        .map(|(&f, (&b, &i))| f & (1 - (b | i)))
        .collect();
    let centre = pixel_centroid(&hull);
    let frame = nearest_in(&band, centre, view, cloud, params);
    let surround = Mask::from_binary(hull.width(), hull.height(), ring)
        .map(|ring| nearest_in(&ring, centre, view, cloud, params))
        .unwrap_or_default();
    WindowBand {
        frame,
        surround,
        inside,
    }
}

/// The mean pixel position (pixel centres) of a non-empty mask.
fn pixel_centroid(mask: &Mask) -> (f64, f64) {
    let w = mask.width() as usize;
    let (mut sx, mut sy) = (0.0, 0.0);
    for (i, _) in mask.as_slice().iter().enumerate().filter(|(_, v)| **v != 0) {
        sx += (i % w) as f64 + 0.5;
        sy += (i / w) as f64 + 0.5;
    }
    let area = mask.area().max(1) as f64;
    (sx / area, sy / area)
}

/// The index's points under `region`, cut into angular segments around the hull's pixel
/// centre `(cx, cy)`, keeping the nearest depth cluster of each segment.
fn nearest_in(
    region: &Mask,
    (cx, cy): (f64, f64),
    view: &WindowView<'_>,
    cloud: &PointCloud,
    params: &GlassParams,
) -> Vec<Vector3<f64>> {
    let w = region.width() as usize;
    let centre = view.camera.center_in_world();
    let segments = params.segments.max(1);
    let mut by_segment: Vec<Vec<BandPoint>> = (0..segments).map(|_| Vec::new()).collect();
    let in_region = region.as_slice();
    let segment_of = |pixel: usize| {
        let (px, py) = ((pixel % w) as f64 + 0.5, (pixel / w) as f64 + 0.5);
        let angle = (py - cy).atan2(px - cx) + std::f64::consts::PI;
        ((angle / std::f64::consts::TAU * segments as f64) as usize).min(segments - 1)
    };
    for &(point, pixel) in &view.index.point_pixel {
        if in_region.get(pixel as usize).is_none_or(|&b| b == 0) {
            continue;
        }
        let position = cloud.world_position(point as usize);
        by_segment[segment_of(pixel as usize)].push(BandPoint {
            position,
            depth: (position - centre).norm(),
        });
    }
    let mut nearest = Vec::new();
    for points in by_segment.iter().filter(|s| !s.is_empty()) {
        let depths: Vec<f64> = points.iter().map(|p| p.depth).collect();
        let mut sorted = depths.clone();
        let mid = sorted.len() / 2;
        let median = *sorted.select_nth_unstable_by(mid, f64::total_cmp).1;
        let eps = params.depth_eps_fraction * median;
        if let Some(cluster) = dbscan_1d(&depths, eps, params.min_points)
            .into_iter()
            .next()
        {
            nearest.extend(cluster.iter().map(|&k| points[k].position));
        }
    }
    nearest
}
