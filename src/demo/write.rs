//! The output folder, written completely or not at all.
//!
//! Everything goes into a sibling `DIR.tmp-<pid>` first; [`SceneWriter::finish`] then
//! swaps it into place (an existing scene at `DIR` is moved aside and deleted only after
//! the new one is in place). A folder that exists but is neither empty nor an Ashlar
//! scene (no `scene.json` with `"format": "ashlar-scene"`) is never replaced. If the run
//! fails or is interrupted, dropping the writer removes the temporary folder.
//!
//! Layout (read by the scene loader through `scene.json`):
//! `scene.json`, `images/IMG_0001.jpg…`, `cameras.json`, `sparse/0/{cameras,images,points3D}.txt`,
//! `cloud.ply` (label columns all zero), `mesh.glb` (triangle labels in extras),
//! `gt/masks/NAME.png` (8-bit class ids), `gt/masks/instances/NAME.png` (16-bit instance
//! ids), `gt/cloud_labels.ply`, `gt/objects.json`, `gt/objects.csv`, `gt/boxes.json`,
//! `gt/README.txt`.

use std::io::Write;
use std::path::{Path, PathBuf};

use image::ExtendedColorType;
use image::ImageEncoder;
use image::codecs::jpeg::JpegEncoder;
use image::codecs::png::{CompressionType, FilterType, PngEncoder};

use super::DemoError;
use super::render::RenderedView;
use crate::io::gltf::write_glb;
use crate::io::ply::{PlyWriteOptions, PositionType, write_point_cloud};
use crate::io::{
    CalibratedImage, FormatError, write_atomically, write_cameras_json, write_colmap_text,
};
use crate::model::{Mesh, PointCloud, PointLabels};

/// JPEG quality of the photos.
const JPEG_QUALITY: u8 = 92;

/// Writes one scene folder atomically.
pub struct SceneWriter {
    target: PathBuf,
    temp: PathBuf,
    finished: bool,
}

impl SceneWriter {
    /// Prepares `DIR.tmp-<pid>` beside `target` (after checking `target` may be replaced)
    /// with the photo scene's folders.
    pub fn create(target: &Path) -> Result<Self, DemoError> {
        Self::create_with(target, &["images", "sparse/0", "gt/masks/instances"])
    }

    /// [`Self::create`] with the given sub-folders.
    pub fn create_with(target: &Path, folders: &[&str]) -> Result<Self, DemoError> {
        if target.exists() && !replaceable(target) {
            return Err(DemoError::NotAScene(target.to_owned()));
        }
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "ashlar-demo".to_owned());
        let temp = target.with_file_name(format!("{name}.tmp-{}", std::process::id()));
        if temp.exists() {
            std::fs::remove_dir_all(&temp).map_err(|e| io_error(&temp, &e))?;
        }
        for sub in folders {
            let dir = temp.join(sub);
            std::fs::create_dir_all(&dir).map_err(|e| io_error(&dir, &e))?;
        }
        Ok(Self {
            target: target.to_owned(),
            temp,
            finished: false,
        })
    }

    /// Path of a file inside the scene being written.
    pub fn path(&self, relative: &str) -> PathBuf {
        self.temp.join(relative)
    }

    /// Writes the photo (`images/STEM.jpg`) and both masks of one view.
    pub fn write_view(&self, stem: &str, view: &RenderedView) -> Result<(), DemoError> {
        let (w, h) = (view.width as u32, view.height as u32);
        let photo = self.path(&format!("images/{stem}.jpg"));
        encode(&photo, |out| {
            JpegEncoder::new_with_quality(out, JPEG_QUALITY).write_image(
                &view.photo,
                w,
                h,
                ExtendedColorType::Rgb8,
            )
        })?;
        let class = self.path(&format!("gt/masks/{stem}.png"));
        encode(&class, |out| {
            mask_encoder(out).write_image(&view.class, w, h, ExtendedColorType::L8)
        })?;
        let instance = self.path(&format!("gt/masks/instances/{stem}.png"));
        encode(&instance, |out| {
            mask_encoder(out).write_image(
                bytemuck::cast_slice(&view.instance),
                w,
                h,
                ExtendedColorType::L16,
            )
        })
    }

    /// Writes `cloud.ply` (labels zeroed) and `gt/cloud_labels.ply` (same points, labels).
    pub fn write_cloud(&self, cloud: &mut PointCloud) -> Result<(), DemoError> {
        // The site is within a few hundred metres of the origin: `float` keeps 0.1 mm.
        let options = PlyWriteOptions {
            positions: PositionType::Float,
            ..PlyWriteOptions::default()
        };
        write_point_cloud(&self.path("gt/cloud_labels.ply"), cloud, &options)?;
        let labels = std::mem::take(&mut cloud.labels);
        let result = write_point_cloud(&self.path("cloud.ply"), cloud, &options);
        cloud.labels = labels;
        Ok(result?)
    }

    /// Writes `mesh.glb`.
    pub fn write_mesh(&self, mesh: &Mesh) -> Result<(), DemoError> {
        Ok(write_glb(&self.path("mesh.glb"), mesh)?)
    }

    /// Writes `cameras.json` and the COLMAP text model with `sparse` as `points3D`.
    pub fn write_cameras(
        &self,
        images: &[CalibratedImage],
        sparse: &PointCloud,
    ) -> Result<(), DemoError> {
        write_cameras_json(&self.path("cameras.json"), images)?;
        let mut points = sparse.clone();
        points.labels = PointLabels::default();
        write_colmap_text(&self.path("sparse/0"), images, Some(&points))?;
        Ok(())
    }

    /// Writes a text file.
    pub fn write_text(&self, relative: &str, text: &str) -> Result<(), DemoError> {
        Ok(write_atomically(&self.path(relative), |w| {
            w.write_all(text.as_bytes())
        })?)
    }

    /// Moves the finished scene into place and returns its path.
    pub fn finish(mut self) -> Result<PathBuf, DemoError> {
        let target = self.target.clone();
        if target.exists() {
            let old = self.temp.with_extension("old");
            std::fs::rename(&target, &old).map_err(|e| io_error(&target, &e))?;
            std::fs::rename(&self.temp, &target).map_err(|e| io_error(&target, &e))?;
            std::fs::remove_dir_all(&old).map_err(|e| io_error(&old, &e))?;
        } else {
            std::fs::rename(&self.temp, &target).map_err(|e| io_error(&target, &e))?;
        }
        self.finished = true;
        Ok(target)
    }
}

impl Drop for SceneWriter {
    fn drop(&mut self) {
        if !self.finished {
            let _ = std::fs::remove_dir_all(&self.temp);
        }
    }
}

/// The `scene.json` manifest.
pub fn scene_manifest() -> String {
    let value = serde_json::json!({
        "format": "ashlar-scene", "version": 1, "name": "ashlar-demo",
        "images": "images", "cameras": "cameras.json", "cloud": "cloud.ply", "mesh": "mesh.glb",
    });
    format!("{value:#}\n")
}

/// Whether `dir` may be replaced: empty, or an Ashlar scene.
fn replaceable(dir: &Path) -> bool {
    if !dir.is_dir() {
        return false;
    }
    let empty = std::fs::read_dir(dir).is_ok_and(|mut d| d.next().is_none());
    empty
        || std::fs::read_to_string(dir.join("scene.json"))
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .is_some_and(|v| v["format"] == "ashlar-scene")
}

/// A PNG encoder for masks: fast deflate (masks are large flat regions, so it still
/// compresses them well) with adaptive filtering.
fn mask_encoder<W: std::io::Write>(out: W) -> PngEncoder<W> {
    PngEncoder::new_with_quality(out, CompressionType::Fast, FilterType::Adaptive)
}

/// Encodes an image file atomically.
fn encode(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> image::ImageResult<()>,
) -> Result<(), DemoError> {
    Ok(write_atomically(path, |w| {
        write(w).map_err(std::io::Error::other)
    })?)
}

/// An OS error on a path.
fn io_error(path: &Path, error: &std::io::Error) -> DemoError {
    DemoError::Format(FormatError::io(path, error))
}
