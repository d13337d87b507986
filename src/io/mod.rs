//! File formats. One file (or folder) per format; this module is the front door that
//! picks a reader or writer by extension and returns typed errors naming the file and the
//! place.

pub mod atomic;
pub mod bundler;
pub mod cameras;
pub mod cameras_json;
pub mod colmap;
pub mod csv;
pub mod damage_table;
pub mod detections;
pub mod e57;
pub mod e57_images;
pub mod e57_write;
pub mod error;
pub mod folder_walk;
pub mod glass_table;
pub mod gltf;
pub mod image_lookup;
pub mod las;
pub mod lod_cache;
pub mod mask_png;
pub mod masks;
pub mod metashape;
pub mod obj;
pub mod photo;
pub mod pixel_index;
pub mod ply;
pub mod project;
pub mod read_listener;
pub mod realitycapture;
pub mod scene;
pub mod summary_csv;
pub mod thumbnails;

use std::path::Path;

pub use atomic::{recover_dir, write_atomically, write_dir_atomically};
pub use cameras::{CalibratedImage, CameraSet, read_cameras};
pub use cameras_json::{read_cameras_json, write_cameras_json};
pub use colmap::{read_colmap, write_colmap_text};
pub use error::{FormatError, Location};
pub use metashape::read_metashape_xml;
pub use read_listener::ReadListener;

use crate::model::{LabelSet, Mesh, PointCloud};

/// The lower-case extension of a path (`""` if none).
pub fn extension(path: &Path) -> String {
    path.extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default()
}

/// Reads a point cloud (PLY, LAS, LAZ, E57); LAS classification codes map back to classes of
/// `labels`.
pub fn read_point_cloud(path: &Path, labels: &LabelSet) -> Result<PointCloud, FormatError> {
    read_point_cloud_reporting(path, labels, &mut |_: f32| {})
}

/// [`read_point_cloud`], telling `progress` the share of the cloud read (0..=1) as it goes
/// and handing it the preview sample it asks for ([`ReadListener`]), for the loading
/// screen of a cloud of tens of millions of points.
pub fn read_point_cloud_reporting(
    path: &Path,
    labels: &LabelSet,
    progress: &mut dyn ReadListener,
) -> Result<PointCloud, FormatError> {
    match extension(path).as_str() {
        "ply" => ply::read_point_cloud_reporting(path, progress),
        "las" | "laz" => las::read_las_reporting(path, labels, progress),
        "e57" => Ok(e57::read_e57_reporting(path, false, progress)?.cloud),
        other => Err(unsupported(
            path,
            "point cloud",
            other,
            "ply, las, laz, e57",
        )),
    }
}

/// Reads a triangle mesh (GLB, glTF, OBJ, PLY).
pub fn read_mesh(path: &Path) -> Result<Mesh, FormatError> {
    match extension(path).as_str() {
        "glb" | "gltf" => gltf::read_gltf(path),
        "obj" => obj::read_obj(path),
        "ply" => ply::read_mesh(path),
        other => Err(unsupported(path, "mesh", other, "glb, gltf, obj, ply")),
    }
}

/// Writes an annotated point cloud (SPEC §8 contract): PLY (binary) or LAS/LAZ 1.4.
pub fn write_point_cloud(
    path: &Path,
    cloud: &PointCloud,
    labels: &LabelSet,
) -> Result<(), FormatError> {
    match extension(path).as_str() {
        "ply" => ply::write_point_cloud(path, cloud, &ply::PlyWriteOptions::default()),
        "las" | "laz" => las::write_las(path, cloud, labels),
        other => Err(unsupported(path, "point cloud", other, "ply, las, laz")),
    }
}

fn unsupported(path: &Path, what: &str, extension: &str, supported: &str) -> FormatError {
    let found = if extension.is_empty() {
        "no extension".to_owned()
    } else {
        format!("\".{extension}\"")
    };
    FormatError::file(
        path,
        format!("unsupported {what} format ({found}); supported: {supported}"),
    )
}
