//! ASTM E57 scans (FARO, Leica, Trimble and most other terrestrial scanners export it): every
//! scan of the file, or of every `.e57` file of a folder, as one cloud in the file's world
//! frame — each scan's pose (rotation quaternion and translation) applied, spherical
//! coordinates converted, colours normalized by the scan's colour limits, and intensity as
//! grey where a scan has no colour (the `e57` crate's simple reader does each of these).
//!
//! Points whose Cartesian and spherical coordinates are both invalid, or give only a
//! direction (a return without range), are left out and counted in the scene's notes.

use std::path::{Path, PathBuf};

use super::FormatError;
use crate::model::PointCloud;

/// The grey of a point in a cloud where some scans have colour and this one has neither
/// colour nor intensity.
const NO_COLOUR: [u8; 3] = [235, 235, 235];

/// A cloud read from E57, and what the user should know about it.
#[derive(Debug)]
pub struct E57Cloud {
    /// Every valid point of every scan, scans in file order.
    pub cloud: PointCloud,
    /// Points left out (no valid position).
    pub skipped: u64,
}

/// The `.e57` files of a folder, sorted by name.
pub fn e57_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .filter_map(Result::ok)
                .map(|e| e.path())
                .filter(|p| p.is_file() && super::extension(p) == "e57")
                .collect()
        })
        .unwrap_or_default();
    files.sort();
    files
}

/// Reads `path`: an `.e57` file, or a folder whose `.e57` files are read in name order.
pub fn read_e57(path: &Path) -> Result<E57Cloud, FormatError> {
    let files = if path.is_dir() {
        e57_files(path)
    } else {
        vec![path.to_owned()]
    };
    if files.is_empty() {
        return Err(FormatError::file(path, "no .e57 files in this folder"));
    }
    let (mut world, mut colours): (Vec<[f64; 3]>, Vec<Option<[u8; 3]>>) = (Vec::new(), Vec::new());
    let mut skipped = 0u64;
    for file in &files {
        let bad =
            |e: ::e57::Error| FormatError::file(file, format!("not a readable E57 file: {e}"));
        let mut reader = ::e57::E57Reader::from_file(file).map_err(bad)?;
        for scan in &reader.pointclouds() {
            let points = reader.pointcloud_simple(scan).map_err(bad)?;
            for point in points {
                let point = point.map_err(bad)?;
                let ::e57::CartesianCoordinate::Valid { x, y, z } = point.cartesian else {
                    skipped += 1;
                    continue;
                };
                world.push([x, y, z]);
                let channel = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
                colours.push(
                    point
                        .color
                        .map(|c| [channel(c.red), channel(c.green), channel(c.blue)]),
                );
            }
        }
    }
    if world.is_empty() {
        return Err(FormatError::file(
            path,
            "the E57 holds no point with a valid position",
        ));
    }
    let mut cloud = PointCloud::from_world_positions(&world);
    if colours.iter().any(Option::is_some) {
        cloud.colors = Some(
            colours
                .into_iter()
                .map(|c| c.unwrap_or(NO_COLOUR))
                .collect(),
        );
    }
    Ok(E57Cloud { cloud, skipped })
}
