//! Rendering the scene exactly as a photo sees it, lens distortion included.
//!
//! A rasterizer projects straight lines to straight lines, which a distorted lens does not.
//! So (the same construction as the demo's ground truth, `demo/render.rs`):
//! 1. every photo pixel centre `(col + ½, row + ½)` is unprojected with
//!    [`Camera::unproject`] to its undistorted normalized coordinates `(x, y) = (X/Z, Y/Z)`;
//! 2. an off-centre pinhole [`ImageWindow`] covering all of them is rendered at
//!    `oversample ×` the photo's focal length (pinhole pixel `c` covers
//!    `[x_min + c/f, x_min + (c+1)/f)`);
//! 3. each photo pixel takes the pinhole pixel its ray falls in (nearest, so class colours
//!    stay exact). The ray is off by at most half a pinhole pixel, `0.5 / oversample` photo
//!    pixels. Pixels outside the model's invertible domain get the background.

use image::RgbaImage;

use super::{
    GpuContext, ImageWindow, RenderError, Renderer, ViewCamera, ViewOptions, render_to_image,
};
use crate::model::{Camera, CameraModel};

/// Which pinhole pixel each photo pixel samples.
#[derive(Clone, Debug)]
pub struct PhotoLookup {
    /// The pinhole window (OpenCV normalized coordinates).
    pub window: ImageWindow,
    /// Pinhole render size, pixels.
    pub pinhole_size: [u32; 2],
    /// Photo size, pixels.
    pub photo_size: [u32; 2],
    /// Per photo pixel (row-major), the pinhole pixel index, `u32::MAX` outside the domain.
    map: Vec<u32>,
}

impl PhotoLookup {
    /// The lookup of a frame camera at `oversample` pinhole pixels per photo pixel.
    pub fn new(camera: &Camera, oversample: f64) -> Result<Self, RenderError> {
        if matches!(camera.model, CameraModel::Equirectangular) {
            return Err(RenderError::Unsupported(
                "a panorama cannot be rendered through a pinhole; pick a frame camera".into(),
            ));
        }
        let (w, h) = (camera.width, camera.height);
        let normalized: Vec<Option<[f64; 2]>> = (0..h)
            .flat_map(|row| (0..w).map(move |col| (col, row)))
            .map(|(col, row)| {
                let pixel = [f64::from(col) + 0.5, f64::from(row) + 0.5];
                camera
                    .unproject(pixel)
                    .ok()
                    .filter(|d| d.z > 1e-9)
                    .map(|d| [d.x / d.z, d.y / d.z])
            })
            .collect();
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for &[x, y] in normalized.iter().flatten() {
            lo = [lo[0].min(x), lo[1].min(y)];
            hi = [hi[0].max(x), hi[1].max(y)];
        }
        if !(lo[0] < hi[0] && lo[1] < hi[1]) {
            return Err(RenderError::Unsupported(
                "no pixel of this camera can be unprojected".into(),
            ));
        }
        let f = camera.focal_px() * oversample.max(0.25);
        // A margin of 1.5 pinhole pixels puts the first photo ray on a pinhole pixel centre.
        let x_min = lo[0] - 1.5 / f;
        let y_min = lo[1] - 1.5 / f;
        let pw = ((hi[0] - x_min) * f).ceil() as u32 + 2;
        let ph = ((hi[1] - y_min) * f).ceil() as u32 + 2;
        let window = ImageWindow {
            x_min: x_min as f32,
            x_max: (x_min + f64::from(pw) / f) as f32,
            y_min: y_min as f32,
            y_max: (y_min + f64::from(ph) / f) as f32,
        };
        let map = normalized
            .iter()
            .map(|p| match p {
                Some([x, y]) => {
                    let c = (((x - x_min) * f).floor() as u32).min(pw - 1);
                    let r = (((y - y_min) * f).floor() as u32).min(ph - 1);
                    r * pw + c
                }
                None => u32::MAX,
            })
            .collect();
        Ok(Self {
            window,
            pinhole_size: [pw, ph],
            photo_size: [w, h],
            map,
        })
    }

    /// The photo-sized image sampled from a pinhole render of `pinhole_size`.
    pub fn resample(&self, pinhole: &RgbaImage, background: [u8; 4]) -> RgbaImage {
        let raw = pinhole.as_raw();
        let mut out = RgbaImage::new(self.photo_size[0], self.photo_size[1]);
        for (px, &src) in out.pixels_mut().zip(&self.map) {
            let at = src as usize * 4;
            px.0 = raw
                .get(at..at + 4)
                .map_or(background, |s| [s[0], s[1], s[2], s[3]]);
        }
        out
    }
}

/// Renders `renderer`'s scene from a photo's camera at the photo's size, distortion
/// included (see the module docs). `origin` is the scene data's origin.
pub fn render_photo_view(
    ctx: &GpuContext,
    renderer: &mut Renderer,
    camera: &Camera,
    origin: glam::DVec3,
    options: &ViewOptions,
) -> Result<RgbaImage, RenderError> {
    let lookup = PhotoLookup::new(camera, 2.0)?;
    let view = ViewCamera::from_photo(camera, origin, lookup.window);
    let pinhole = render_to_image(ctx, renderer, &view, options, lookup.pinhole_size)?;
    let [r, g, b] = options.background;
    Ok(lookup.resample(&pinhole, [r, g, b, 255]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Pose;
    use crate::model::camera::test_support::pinhole;
    use nalgebra::Vector3;

    /// Without distortion the lookup is the identity scaled by `oversample`: photo pixel
    /// (col, row) has x = (col + ½ − cx)/fx, which falls in pinhole column
    /// ⌊(x − x_min)·2f⌋ = ⌊2·col + 1.5⌋ = 2·col + 1 (the ray at that pinhole pixel's centre).
    #[test]
    fn pinhole_lookup_without_distortion_is_a_scaled_identity() {
        let pose = Pose::look_at(Vector3::zeros(), Vector3::z(), -Vector3::y());
        let camera = pinhole((40, 30), 50.0, [20.0, 15.0], pose);
        let lookup = PhotoLookup::new(&camera, 2.0).unwrap();
        let pw = lookup.pinhole_size[0];
        for (row, col) in [(0u32, 0u32), (7, 13), (29, 39)] {
            let src = lookup.map[(row * 40 + col) as usize];
            let (c, r) = (src % pw, src / pw);
            assert_eq!((c, r), (2 * col + 1, 2 * row + 1), "{row} {col}");
        }
    }
}
