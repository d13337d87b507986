//! Mask folders (SPEC §8): one PNG per image with the image's stem, pixel = class id
//! (8- or 16-bit greyscale, 0 = unlabeled), and optional `instances/` PNGs of the same
//! stems holding instance ids (0 = none).
//!
//! Masks may exist for only some images (seed 002 labels a few). A mask without an image,
//! of the wrong size, or with a class id the label set does not know is an error naming
//! the file (and the first offending pixel).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::mask_png::read_label_png;
use super::{FormatError, extension};
use crate::model::{LabelImage, LabelSet, Scene};

/// The masks of one image.
#[derive(Clone, Debug, PartialEq)]
pub struct ImageMasks {
    /// Index of the image in [`Scene::images`].
    pub image: usize,
    /// Class ids, if the folder has a class mask for this image.
    pub classes: Option<LabelImage>,
    /// Instance ids, if `instances/` has a mask for this image.
    pub instances: Option<LabelImage>,
}

/// Reads the masks folder for `scene`, in image order. Class ids are checked against `labels`.
pub fn read_mask_dir(
    dir: &Path,
    scene: &Scene,
    labels: &LabelSet,
) -> Result<Vec<ImageMasks>, FormatError> {
    if !dir.is_dir() {
        return Err(FormatError::file(dir, "masks folder does not exist"));
    }
    let mut found: BTreeMap<usize, ImageMasks> = BTreeMap::new();
    for (path, is_instance) in png_files(dir)?.into_iter().map(|p| (p, false)).chain(
        png_files(&dir.join("instances"))
            .unwrap_or_default()
            .into_iter()
            .map(|p| (p, true)),
    ) {
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let Some(index) = scene.images.iter().position(|i| i.stem() == stem) else {
            return Err(FormatError::file(
                &path,
                format!("mask has no image: the scene has no image with stem \"{stem}\""),
            ));
        };
        let (width, height, values) = read_label_png(&path)?;
        let mask = LabelImage {
            width,
            height,
            values,
        };
        let camera = &scene.images[index].camera;
        if (mask.width, mask.height) != (camera.width, camera.height) {
            return Err(FormatError::file(
                &path,
                format!(
                    "mask is {}×{} but image {} is {}×{}",
                    mask.width, mask.height, scene.images[index].name, camera.width, camera.height
                ),
            ));
        }
        if !is_instance {
            check_classes(&path, &mask, labels)?;
        }
        let entry = found.entry(index).or_insert_with(|| ImageMasks {
            image: index,
            classes: None,
            instances: None,
        });
        if is_instance {
            entry.instances = Some(mask);
        } else {
            entry.classes = Some(mask);
        }
    }
    Ok(found.into_values().collect())
}

/// Checks that every pixel's class id is defined by `labels` (0 always is); the error
/// names the first offending pixel.
pub(crate) fn check_classes(
    path: &Path,
    mask: &LabelImage,
    labels: &LabelSet,
) -> Result<(), FormatError> {
    let mut known = [false; 1 << 16];
    for class in &labels.classes {
        known[usize::from(class.id)] = true;
    }
    known[0] = true;
    if let Some(i) = mask.values.iter().position(|&v| !known[usize::from(v)]) {
        let (col, row) = (i % mask.width as usize, i / mask.width as usize);
        return Err(FormatError::file(
            path,
            format!(
                "pixel ({col}, {row}) has class id {}, which the class list does not define",
                mask.values[i]
            ),
        ));
    }
    Ok(())
}

/// The PNG files directly in `dir`, sorted.
fn png_files(dir: &Path) -> Result<Vec<PathBuf>, FormatError> {
    let entries = std::fs::read_dir(dir).map_err(|e| FormatError::io(dir, &e))?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && extension(p) == "png")
        .collect();
    files.sort();
    Ok(files)
}
