//! Exporting a project (SPEC §2 export, §8 `ashlar export`): the annotated cloud as PLY
//! or LAS 1.4, one cloud per class, the masks as a `--masks` folder, and COCO JSON; and the
//! damage review's and the evaluation's HTML reports ([`damage_report`],
//! [`evaluation_report`]); a scan's panoramas and virtual views as a scene
//! ([`panorama_scene`]).
//!
//! Cloud exports put the project's point labels on the scene's cloud (same points, same
//! order) and write it with [`crate::io::write_point_cloud`], so they follow the same
//! SPEC §8 contract as `ashlar propagate --out`. Every output is written atomically: a
//! file through a temporary sibling, a folder built aside and swapped in.

pub mod coco;
pub mod damage_report;
pub mod evaluation_report;
pub mod html;
pub mod masks;
pub mod panorama_scene;
pub mod split;

use std::path::{Path, PathBuf};

pub use coco::{CocoDocument, coco_document, write_coco};
pub use masks::write_masks;
pub use split::write_split_classes;

use crate::io::ply::{LabelNaming, PlyWriteOptions};
use crate::io::project::check_images;
use crate::io::{FormatError, extension, write_point_cloud};
use crate::model::{PointCloud, Project, Scene};

/// What to export.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ExportFormat {
    /// The annotated cloud as binary PLY (`OUT.ply`).
    Ply,
    /// The annotated cloud as binary PLY with CloudCompare's scalar-field names
    /// (`scalar_class` …, floats), which CloudCompare opens without asking (`OUT.ply`).
    Cloudcompare,
    /// The annotated cloud as LAS 1.4 (`OUT.las` or `OUT.laz`).
    Las,
    /// One PLY cloud per class into the folder `OUT`.
    Split,
    /// The masks as a SPEC §8 masks folder `OUT` (`--masks DIR` layout).
    Masks,
    /// The masks as COCO instance-segmentation JSON (`OUT.json`).
    Coco,
}

impl ExportFormat {
    /// Whether the export reads the scene's point cloud.
    pub fn needs_cloud(self) -> bool {
        matches!(
            self,
            Self::Ply | Self::Cloudcompare | Self::Las | Self::Split
        )
    }
}

/// Why an export could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The project has no point labels to put on the cloud.
    #[error("the project has no point labels yet (propagate or label points first)")]
    NoPointLabels,
    /// The scene has no point cloud.
    #[error("the scene has no point cloud")]
    NoCloud,
    /// The point labels do not belong to this cloud.
    #[error("the project labels {labels} points but the scene cloud has {cloud}")]
    PointCountMismatch {
        /// Points in the project's labels.
        labels: usize,
        /// Points in the scene's cloud.
        cloud: usize,
    },
    /// The output name does not fit the format.
    #[error("{}: --format {format} writes {expected}", path.display())]
    WrongExtension {
        /// The output path.
        path: PathBuf,
        /// The format's name.
        format: &'static str,
        /// What it writes.
        expected: &'static str,
    },
    /// A file could not be written.
    #[error(transparent)]
    Format(#[from] FormatError),
}

/// Writes `format` to `out` and returns the files written. Cloud formats need the
/// `scene` (with its cloud); masks and COCO use it, when given, to check stems and sizes
/// and to name the images.
pub fn export_project(
    project: &Project,
    scene: Option<&Scene>,
    format: ExportFormat,
    out: &Path,
) -> Result<Vec<PathBuf>, ExportError> {
    let wrong = |format, expected| ExportError::WrongExtension {
        path: out.to_owned(),
        format,
        expected,
    };
    match format {
        ExportFormat::Cloudcompare => {
            if extension(out) != "ply" {
                return Err(wrong("cloudcompare", "a .ply file"));
            }
            let cloud = annotated_cloud(project, scene)?;
            let options = PlyWriteOptions {
                labels: LabelNaming::CloudCompare,
                ..PlyWriteOptions::default()
            };
            crate::io::ply::write_point_cloud(out, &cloud, &options)?;
            Ok(vec![out.to_owned()])
        }
        ExportFormat::Ply | ExportFormat::Las => {
            let ext = extension(out);
            match format {
                ExportFormat::Ply if ext != "ply" => return Err(wrong("ply", "a .ply file")),
                ExportFormat::Las if ext != "las" && ext != "laz" => {
                    return Err(wrong("las", "a .las or .laz file"));
                }
                _ => {}
            }
            let cloud = annotated_cloud(project, scene)?;
            write_point_cloud(out, &cloud, &project.labels)?;
            Ok(vec![out.to_owned()])
        }
        ExportFormat::Split => {
            let cloud = annotated_cloud(project, scene)?;
            Ok(write_split_classes(out, &cloud, &project.labels, "ply")?)
        }
        ExportFormat::Masks => Ok(write_masks(out, project, scene)?),
        ExportFormat::Coco => {
            if extension(out) != "json" {
                return Err(wrong("coco", "a .json file"));
            }
            if let Some(scene) = scene {
                check_images(project, scene)?;
            }
            write_coco(out, project, scene)?;
            Ok(vec![out.to_owned()])
        }
    }
}

/// The scene's cloud carrying the project's point labels.
pub fn annotated_cloud(
    project: &Project,
    scene: Option<&Scene>,
) -> Result<PointCloud, ExportError> {
    let labels = project
        .point_labels
        .as_ref()
        .ok_or(ExportError::NoPointLabels)?;
    let cloud = scene
        .and_then(|s| s.cloud.as_ref())
        .ok_or(ExportError::NoCloud)?;
    if labels.class.len() != cloud.len() {
        return Err(ExportError::PointCountMismatch {
            labels: labels.class.len(),
            cloud: cloud.len(),
        });
    }
    let mut annotated = cloud.clone();
    annotated.labels = labels.clone();
    Ok(annotated)
}

#[cfg(test)]
mod tests;
