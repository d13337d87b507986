//! A scene: calibrated images plus an optional point cloud and mesh, and a label set.

use std::path::PathBuf;

use super::{Camera, Instance, LabelSet, Mesh, PointCloud, ScanStation};

/// One photo of the scene with its calibrated camera.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneImage {
    /// The image's path relative to the images folder, `/`-separated
    /// (`100MEDIA/DJI_0001.JPG`): two flight folders may hold the same file name.
    pub name: String,
    /// The image file (decoded on demand through `io::photo`).
    pub path: PathBuf,
    /// The pixel grid of the file that the calibration, and so the masks, refer to.
    pub grid: PixelGrid,
    /// Calibration and pose.
    pub camera: Camera,
}

/// Which pixel grid of a photo file a calibration refers to. SfM tools calibrate the grid
/// as stored, ignoring the EXIF orientation tag (COLMAP reads pixels with `reorient = 0`),
/// so that is the default; a calibration of the turned image (its size matches only once
/// the orientation is applied) refers to the upright grid.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum PixelGrid {
    /// The pixels as stored in the file.
    #[default]
    Stored,
    /// The pixels turned by the file's EXIF orientation.
    Upright,
}

impl SceneImage {
    /// What masks, projects and exports key this image by: its relative path without the
    /// extension (`100MEDIA/DJI_0001`; a photo at the top of the folder: its stem).
    pub fn key(&self) -> &str {
        without_extension(&self.name)
    }

    /// The file stem, which is what the user reads in lists (the key disambiguates).
    pub fn display_name(&self) -> &str {
        let key = self.key();
        key.rsplit_once('/').map_or(key, |(_, stem)| stem)
    }
}

/// A `/`-separated relative path without the extension of its last component (a leading
/// dot is not one): an image's key from its path.
pub fn without_extension(path: &str) -> &str {
    let file_start = path.rfind('/').map_or(0, |i| i + 1);
    match path[file_start..].rfind('.') {
        Some(dot) if dot > 0 => &path[..file_start + dot],
        _ => path,
    }
}

/// Whether `key` can be an image key and so a path inside a masks or project folder:
/// `/`-separated components, none empty, hidden (`.`, `..`, `.x`) or holding `\` or NUL.
pub fn is_image_key(key: &str) -> bool {
    !key.is_empty()
        && key
            .split('/')
            .all(|c| !c.is_empty() && !c.starts_with('.') && !c.contains(['\\', '\0']))
}

/// Everything Ashlar knows about one site.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scene {
    /// Display name.
    pub name: String,
    /// Folder or manifest the scene was loaded from.
    pub source: PathBuf,
    /// The detected layout (`colmap`, `metashape`, `scene.json`, `files`).
    pub layout: String,
    /// Calibrated photos.
    pub images: Vec<SceneImage>,
    /// Point cloud, if any.
    pub cloud: Option<PointCloud>,
    /// Mesh, if any.
    pub mesh: Option<Mesh>,
    /// Classes used by masks and labels.
    pub labels: LabelSet,
    /// Known object instances.
    pub instances: Vec<Instance>,
    /// Laser-scanner set-ups whose points make up the cloud (E57 scans), in cloud order.
    pub stations: Vec<ScanStation>,
    /// The folder of pixel ↔ point indices of images synthesized from scans
    /// (`KEY.pxi`, `io::pixel_index`): masks on those images map through them.
    pub pixel_index: Option<PathBuf>,
    /// What loading left out and why (cameras of unsupported models, unaligned ones), one
    /// line each, for the user.
    pub notes: Vec<String>,
}

impl Default for LabelSet {
    fn default() -> Self {
        Self::heritage_default()
    }
}

impl Scene {
    /// The image with this relative path or key, else the only one with this display name.
    pub fn image(&self, name: &str) -> Option<&SceneImage> {
        self.images
            .iter()
            .find(|i| i.name == name || i.key() == name)
            .or_else(|| {
                let mut named = self.images.iter().filter(|i| i.display_name() == name);
                named.next().filter(|_| named.next().is_none())
            })
    }

    /// The pixel ↔ point index file of an image, when the scene has one for it.
    pub fn pixel_index_path(&self, image: &SceneImage) -> Option<PathBuf> {
        let path = super::pixel_index_file(self.pixel_index.as_ref()?, image.key());
        path.is_file().then_some(path)
    }

    /// The index of the image with this key.
    pub fn image_index(&self, key: &str) -> Option<usize> {
        self.images.iter().position(|i| i.key() == key)
    }

    /// World points of the geometry (cloud, else mesh vertices), subsampled to at most `max`.
    pub fn sample_points(&self, max: usize) -> Vec<nalgebra::Vector3<f64>> {
        let (len, at): (usize, Box<dyn Fn(usize) -> nalgebra::Vector3<f64>>) =
            match (&self.cloud, &self.mesh) {
                (Some(c), _) if !c.is_empty() => (c.len(), Box::new(|i| c.world_position(i))),
                (_, Some(m)) => (m.positions.len(), Box::new(|i| m.world_position(i))),
                _ => return Vec::new(),
            };
        let step = len.div_ceil(max.max(1)).max(1);
        (0..len).step_by(step).map(at).collect()
    }

    /// Ground sampling distance (metres per pixel) of each image that sees the geometry:
    /// the median depth of the visible geometry divided by the focal length.
    pub fn gsd_per_image(&self) -> Vec<f64> {
        let points = self.sample_points(20_000);
        self.images
            .iter()
            .filter_map(|img| image_gsd(&img.camera, &points))
            .collect()
    }

    /// The smallest and largest per-image GSD.
    pub fn gsd_range(&self) -> Option<(f64, f64)> {
        let gsds = self.gsd_per_image();
        let lo = gsds.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = gsds.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (!gsds.is_empty()).then_some((lo, hi))
    }

    /// The median per-image GSD (what region growing's radius is measured in).
    pub fn gsd_median(&self) -> Option<f64> {
        let mut gsds = self.gsd_per_image();
        if gsds.is_empty() {
            return None;
        }
        let mid = gsds.len() / 2;
        let (_, median, _) = gsds.select_nth_unstable_by(mid, f64::total_cmp);
        Some(*median)
    }
}

/// The GSD of one camera over a sample of world points (median visible depth / focal).
pub fn image_gsd(camera: &Camera, points: &[nalgebra::Vector3<f64>]) -> Option<f64> {
    let mut depths: Vec<f64> = points
        .iter()
        .filter(|p| camera.project(p).is_some())
        .map(|p| (p - camera.center_in_world()).norm())
        .collect();
    if depths.is_empty() {
        return None;
    }
    let mid = depths.len() / 2;
    let (_, median, _) = depths.select_nth_unstable_by(mid, f64::total_cmp);
    Some(camera.gsd_at(*median))
}
