//! Images synthesized from a laser scan (seed 001 §3.1): an equirectangular panorama per
//! station and virtual pinhole views from the scanner's optic centre, each with its exact
//! pixel ↔ point index.
//!
//! Every point of the station is projected through the image's camera; a pixel shows the
//! nearest point that fell in it (all points of one station are first returns seen from
//! that centre, so points sharing a pixel are angular neighbours, not occluded ones).
//! Pixels that no point fell in take the point of the nearest pixel that has one, within
//! [`SynthesisParams::fill_radius_px`] (the seed's nearest-neighbour fill); farther ones
//! stay empty (sky through a window, beyond the scanner's range). The index keeps both
//! directions, so a mask drawn on the image labels exactly the points that fell in its
//! pixels ([`PixelIndex::point_pixel`]) and a pixel names the point it shows.

pub mod fill;
pub mod views;

use std::ops::Range;

use rayon::prelude::*;

use crate::model::{Camera, NO_POINT, PixelIndex, PointCloud};

pub use views::{
    ViewParams, default_panorama_size, default_view_params, panorama_camera, view_key,
    virtual_views,
};

/// Options of [`index_image`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SynthesisParams {
    /// Empty pixels within this many pixels of one that shows a point take its point.
    pub fill_radius_px: u32,
}

impl Default for SynthesisParams {
    fn default() -> Self {
        // Two pixels close the gaps of a scan sampled at about the image's resolution
        // without bridging the openings (windows onto the sky) that real scans have.
        Self { fill_radius_px: 2 }
    }
}

/// The pixel ↔ point index of `camera`'s image over the cloud points `points` (one
/// station's scan).
pub fn index_image(
    cloud: &PointCloud,
    points: Range<usize>,
    camera: &Camera,
    params: &SynthesisParams,
) -> PixelIndex {
    let (w, h) = (camera.width, camera.height);
    let projector = camera.projector().with_origin(&cloud.origin);
    let centre = camera.center_in_world() - cloud.origin;
    let hits: Vec<(u32, u32, f32)> = cloud.positions[points.clone()]
        .par_iter()
        .enumerate()
        .filter_map(|(k, p)| {
            let local = nalgebra::Vector3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
            let [u, v] = projector.project(&local)?;
            let (col, row) = ((u as u32).min(w - 1), (v as u32).min(h - 1));
            let range = (local - centre).norm() as f32;
            Some(((points.start + k) as u32, row * w + col, range))
        })
        .collect();
    let mut nearest = vec![(f32::INFINITY, NO_POINT); w as usize * h as usize];
    for &(point, pixel, range) in &hits {
        let slot = &mut nearest[pixel as usize];
        if range < slot.0 {
            *slot = (range, point);
        }
    }
    let mut pixel_point: Vec<u32> = nearest.into_iter().map(|(_, p)| p).collect();
    fill::fill_nearest(
        &mut pixel_point,
        w,
        h,
        params.fill_radius_px,
        camera.model.is_panorama(),
    );
    PixelIndex {
        width: w,
        height: h,
        cloud_len: cloud.len() as u64,
        pixel_point,
        point_pixel: hits.into_iter().map(|(p, px, _)| (p, px)).collect(),
    }
}

/// The RGB image an index shows: each pixel the colour of its point (grey for a cloud
/// without colours), black where it shows none.
pub fn render_rgb(index: &PixelIndex, cloud: &PointCloud) -> Vec<u8> {
    index
        .pixel_point
        .par_iter()
        .flat_map_iter(|&p| {
            let rgb = match (p, &cloud.colors) {
                (NO_POINT, _) => [0, 0, 0],
                (p, Some(colors)) => colors[p as usize],
                (_, None) => [180, 180, 180],
            };
            rgb.into_iter()
        })
        .collect()
}

#[cfg(test)]
mod tests;
