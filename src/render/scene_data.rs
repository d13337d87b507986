//! What [`super::Renderer::set_scene`] uploads once per scene.

use glam::DVec3;
use image::RgbaImage;

use crate::model::{Camera, LabelSet, Mesh, PointCloud, Scene};

/// Longest side of the frustum thumbnails, pixels.
pub const THUMBNAIL_SIDE: u32 = 128;

/// One camera drawn as a frustum.
#[derive(Clone, Debug)]
pub struct SceneCamera {
    /// Image name (for the user; picking returns the index).
    pub name: String,
    /// Calibration and pose.
    pub camera: Camera,
    /// A small thumbnail for the frustum base, if decoded.
    pub thumbnail: Option<RgbaImage>,
}

/// Everything the renderer uploads for one scene; positions are relative to `origin`.
pub struct SceneRenderData<'a> {
    /// The point cloud.
    pub cloud: Option<&'a PointCloud>,
    /// The mesh.
    pub mesh: Option<&'a Mesh>,
    /// The cameras, in scene order (their index is what picking returns).
    pub cameras: Vec<SceneCamera>,
    /// Class colours.
    pub palette: &'a LabelSet,
    /// World position of the render frame's origin (the cloud's origin by default).
    pub origin: DVec3,
}

impl<'a> SceneRenderData<'a> {
    /// The scene's cloud, mesh, palette and cameras; thumbnails are decoded from the photos
    /// when `thumbnails` is set (photos that fail to decode simply get none).
    pub fn from_scene(scene: &'a Scene, thumbnails: bool) -> Self {
        let origin = scene
            .cloud
            .as_ref()
            .map(|c| c.origin)
            .or_else(|| scene.mesh.as_ref().map(|m| m.origin))
            .unwrap_or_default();
        let cameras = scene
            .images
            .iter()
            .map(|img| SceneCamera {
                name: img.name.clone(),
                camera: img.camera.clone(),
                thumbnail: if thumbnails {
                    img.image.pixels().ok().map(|p| thumbnail(&p))
                } else {
                    None
                },
            })
            .collect();
        Self {
            cloud: scene.cloud.as_ref(),
            mesh: scene.mesh.as_ref(),
            cameras,
            palette: &scene.labels,
            origin: DVec3::new(origin.x, origin.y, origin.z),
        }
    }

    /// Bounds of the cloud (else the mesh) relative to `origin`, `None` when empty.
    pub fn bounds(&self) -> Option<(glam::Vec3, glam::Vec3)> {
        let (lo, hi) = match (self.cloud, self.mesh) {
            (Some(c), _) if !c.is_empty() => c.bounds_world()?,
            (_, Some(m)) if !m.positions.is_empty() => {
                let mut lo = m.world_position(0);
                let mut hi = lo;
                for i in 1..m.positions.len() {
                    let p = m.world_position(i);
                    lo = lo.inf(&p);
                    hi = hi.sup(&p);
                }
                (lo, hi)
            }
            _ => return None,
        };
        let rel = |p: nalgebra::Vector3<f64>| (DVec3::new(p.x, p.y, p.z) - self.origin).as_vec3();
        Some((rel(lo), rel(hi)))
    }
}

/// A photo shrunk to at most [`THUMBNAIL_SIDE`] pixels on its longer side.
pub fn thumbnail(photo: &image::RgbImage) -> RgbaImage {
    let (w, h) = photo.dimensions();
    let scale = f64::from(THUMBNAIL_SIDE) / f64::from(w.max(h).max(1));
    let tw = ((f64::from(w) * scale).round() as u32).max(1);
    let th = ((f64::from(h) * scale).round() as u32).max(1);
    let small = image::imageops::resize(photo, tw, th, image::imageops::FilterType::Triangle);
    image::DynamicImage::ImageRgb8(small).to_rgba8()
}
