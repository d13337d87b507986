//! Per-image rendering of the photo, the class mask, the instance mask and a depth map,
//! all from the same rays through the same camera model.
//!
//! How it works:
//! 1. **Undistortion map** ([`RayMap`], cached per sensor): every output pixel centre
//!    `(col + ½, row + ½)` is unprojected with [`Camera::unproject`] to its undistorted
//!    normalized coordinates `(x, y)` (ray `(x, y, 1)` in the camera frame).
//! 2. **Lookup raster** (in `raycast`): the mesh is projected with a distortion-free pinhole onto a
//!    buffer covering the bounds of all those `(x, y)` at `f` pixels per unit (about the
//!    photo's own resolution), triangles clipped against `z = 0.1 m`, and rasterized to
//!    nearest-triangle ids.
//! 3. **Exact hit**: for each output pixel, the ids in the 3 × 3 buffer cells around its
//!    ray are intersected exactly with the ray (Möller–Trumbore); the nearest valid hit
//!    gives the 3-D point, its triangle and its depth. The raster's own sampling therefore
//!    never decides what a pixel shows — the continuous ray does, through the distortion.
//! 4. **Evaluation** at that point: class and instance by the labelling rule (masks),
//!    albedo by the materials, and for the photo Lambert sun light with shadows plus sky
//!    ambient, a little aerial haze, vignetting and Gaussian sensor noise. Rays that hit
//!    nothing get sky, class 0 and instance 0.
//!
//! Rows are shaded in parallel; per-pixel noise comes from a stream keyed by image and
//! pixel, so images are bit-identical for a seed.

use nalgebra::Vector3;
use rayon::prelude::*;

use super::raster::NO_TRIANGLE;
use super::raycast::{hit, view_of_mesh};
use super::shadow::ShadowMap;
use super::site::Site;
use crate::model::Camera;
use crate::model::camera::UnprojectError;
use crate::util::rng::{hash, mix64};

/// Stream tag of sensor noise.
const TAG_SENSOR: u64 = 0x5345_4E53;
/// Sensor noise, fraction of full scale.
const SENSOR_SIGMA: f64 = 0.011;

/// Undistorted normalized coordinates of every pixel centre of one sensor.
#[derive(Clone, Debug, PartialEq)]
pub struct RayMap {
    /// Image width.
    pub width: usize,
    /// Image height.
    pub height: usize,
    /// `(x, y)` per pixel, row-major.
    pub xy: Vec<[f64; 2]>,
    /// `[x_min, y_min, x_max, y_max]` over all pixels.
    pub bounds: [f64; 4],
}

impl RayMap {
    /// Unprojects every pixel centre of `camera`.
    pub fn new(camera: &Camera) -> Result<Self, UnprojectError> {
        let (w, h) = (camera.width as usize, camera.height as usize);
        let rows: Vec<Vec<[f64; 2]>> = (0..h)
            .into_par_iter()
            .map(|row| {
                (0..w)
                    .map(|col| {
                        let d = camera.unproject([col as f64 + 0.5, row as f64 + 0.5])?;
                        Ok([d.x / d.z, d.y / d.z])
                    })
                    .collect::<Result<Vec<_>, UnprojectError>>()
            })
            .collect::<Result<_, _>>()?;
        let xy: Vec<[f64; 2]> = rows.into_iter().flatten().collect();
        let mut bounds = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        for p in &xy {
            bounds[0] = bounds[0].min(p[0]);
            bounds[1] = bounds[1].min(p[1]);
            bounds[2] = bounds[2].max(p[0]);
            bounds[3] = bounds[3].max(p[1]);
        }
        Ok(Self {
            width: w,
            height: h,
            xy,
            bounds,
        })
    }
}

/// The rendered buffers of one view.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderedView {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// sRGB photo, 3 bytes per pixel.
    pub photo: Vec<u8>,
    /// Class id per pixel.
    pub class: Vec<u8>,
    /// Instance id per pixel.
    pub instance: Vec<u16>,
    /// Camera-frame depth `z` of the hit (0 where the ray hits nothing).
    pub depth: Vec<f32>,
    /// Hit triangle per pixel ([`NO_TRIANGLE`] for sky).
    pub triangle: Vec<u32>,
}

impl RenderedView {
    /// Empty buffers with room for `width × height` pixels.
    fn with_capacity(width: usize, height: usize) -> Self {
        let n = width * height;
        Self {
            width,
            height,
            photo: Vec::with_capacity(3 * n),
            class: Vec::with_capacity(n),
            instance: Vec::with_capacity(n),
            depth: Vec::with_capacity(n),
            triangle: Vec::with_capacity(n),
        }
    }
}

/// Renders view `index` of `site` through `camera` with its sensor's `map`.
pub fn render_view(
    site: &Site,
    camera: &Camera,
    map: &RayMap,
    shadow: &ShadowMap,
    index: u64,
) -> RenderedView {
    let pose = &camera.camera_from_world;
    let (cam, lookup) = view_of_mesh(site, camera, map);
    let eye = camera.center_in_world();
    let materials = site.materials();
    let focal = camera.focal_px();
    let (w, h) = (map.width, map.height);
    let rows: Vec<RenderedView> = (0..h)
        .into_par_iter()
        .map(|row| {
            let mut out = RenderedView::with_capacity(w, 1);
            for col in 0..w {
                let [x, y] = map.xy[row * w + col];
                let pixel_key = hash(&[site.seed, TAG_SENSOR, index, (row * w + col) as u64]);
                let ray = Vector3::new(x, y, 1.0);
                let vignette = 1.0 - 0.18 * (x * x + y * y);
                let (rgb, class, instance, depth, tri) = match hit(site, &cam, &lookup, &ray) {
                    Some((t, bary, z)) => {
                        let [a, b, c] = site.mesh.corners(t);
                        let p = a + (b - a) * bary[0] + (c - a) * bary[1];
                        let info = site.mesh.info[t];
                        let label = site.label(t, &p);
                        let mut n = site.shading_normal(t, bary);
                        let to_eye = eye - p;
                        let dist = to_eye.norm();
                        if n.dot(&to_eye) < 0.0 {
                            n = -n;
                        }
                        let cos_view = (n.dot(&to_eye) / dist).max(0.25);
                        let footprint = (dist / focal / cos_view).min(0.2);
                        let albedo =
                            materials.albedo(info.structure, info.face, &p, &n, &label, footprint);
                        let sun = shadow.sun();
                        let light = 0.5 * (0.8 + 0.2 * n.z)
                            + 0.8 * n.dot(&sun).max(0.0) * shadow.lit(&p, &n);
                        let haze = 1.0 - (-dist / 260.0).exp();
                        let lit =
                            [0, 1, 2].map(|k| albedo[k] * light * (1.0 - haze) + HAZE[k] * haze);
                        (
                            lit,
                            label.class as u8,
                            label.instance as u16,
                            z as f32,
                            t as u32,
                        )
                    }
                    None => (
                        sky(&pose.direction_to_world(&ray).normalize()),
                        0,
                        0,
                        0.0,
                        NO_TRIANGLE,
                    ),
                };
                for (channel, v) in rgb.into_iter().enumerate() {
                    let noisy = v * vignette
                        + SENSOR_SIGMA * approx_gaussian(mix64(pixel_key ^ channel as u64));
                    out.photo
                        .push((noisy * 255.0).round().clamp(0.0, 255.0) as u8);
                }
                out.class.push(class);
                out.instance.push(instance);
                out.depth.push(depth);
                out.triangle.push(tri);
            }
            out
        })
        .collect();
    let mut view = RenderedView::with_capacity(w, h);
    for row in rows {
        view.photo.extend(row.photo);
        view.class.extend(row.class);
        view.instance.extend(row.instance);
        view.depth.extend(row.depth);
        view.triangle.extend(row.triangle);
    }
    view
}

/// An approximately standard normal deviate from 64 random bits: the sum of four 16-bit
/// uniforms (Irwin–Hall, variance 4/12), centred and scaled to unit variance.
fn approx_gaussian(bits: u64) -> f64 {
    let sum: u64 = (0..4).map(|k| (bits >> (16 * k)) & 0xFFFF).sum();
    (sum as f64 / 65536.0 - 2.0) * 3f64.sqrt()
}

/// Colour of distant haze.
const HAZE: [f64; 3] = [0.74, 0.78, 0.83];

/// Sky colour along a world direction.
fn sky(dir: &Vector3<f64>) -> [f64; 3] {
    let t = dir.z.clamp(0.0, 1.0).sqrt();
    [0, 1, 2].map(|k| HAZE[k] + ([0.45, 0.60, 0.85][k] - HAZE[k]) * t)
}
