//! ASTM E57 scans (FARO, Leica, Trimble and most other terrestrial scanners export it): every
//! scan of the file, or of every `.e57` file of a folder, as one cloud in the file's world
//! frame — each scan's pose (rotation quaternion and translation) applied, spherical
//! coordinates converted, colours normalized by the scan's colour limits, and intensity as
//! grey where a scan has no colour (the `e57` crate's simple reader does each of these).
//!
//! Each scan also becomes a [`ScanStation`]: its pose, its range of the cloud and its
//! row/column grid size, which is what panoramas are synthesized from. The files' embedded
//! pinhole and spherical photos come with their cameras ([`super::e57_images`]).
//!
//! Points whose Cartesian and spherical coordinates are both invalid, or give only a
//! direction (a return without range), are left out and counted in the scene's notes.

use std::path::{Path, PathBuf};

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use super::e57_images::EmbeddedImages;
use super::read_listener::{hand_sample, preview_stride};
use super::{FormatError, ReadListener};
use crate::model::{PointCloud, Pose, ScanGrid, ScanStation};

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
    /// One per scan, in cloud order.
    pub stations: Vec<ScanStation>,
    /// The files' embedded photos ([`super::e57_images`]) and what was left out of them.
    pub images: EmbeddedImages,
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

/// Reads `path`: an `.e57` file, or a folder whose `.e57` files are read in name order;
/// their embedded photos too when `with_photos` (written to the cache as they are read).
pub fn read_e57(path: &Path, with_photos: bool) -> Result<E57Cloud, FormatError> {
    read_e57_reporting(path, with_photos, &mut |_: f32| {})
}

/// Points between two reports of [`read_e57_reporting`].
const REPORT_POINTS: u64 = 1 << 20;

/// [`read_e57`], telling `progress` the share read (0..=1) every [`REPORT_POINTS`] points
/// and after each scan, with the preview sample of the points read since: each file counts
/// alike, its scans by their record counts.
pub fn read_e57_reporting(
    path: &Path,
    with_photos: bool,
    progress: &mut dyn ReadListener,
) -> Result<E57Cloud, FormatError> {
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
    let mut stations = Vec::new();
    let mut images = EmbeddedImages::default();
    let (mut stride, mut previewed) = (None, 0);
    for (file_index, file) in files.iter().enumerate() {
        let bad =
            |e: ::e57::Error| FormatError::file(file, format!("not a readable E57 file: {e}"));
        let mut reader = ::e57::E57Reader::from_file(file).map_err(bad)?;
        let scans = reader.pointclouds();
        let records = scans.iter().map(|s| s.records).sum::<u64>().max(1);
        // The files of a folder are taken to be alike in size: the sample's stride is set
        // by the first one.
        let stride = *stride.get_or_insert_with(|| {
            preview_stride(records as usize * files.len(), progress.preview_budget())
        });
        let mut read = 0u64;
        let mut report =
            |read: u64, progress: &mut dyn ReadListener, world: &[_], colours: &[_]| {
                if let Some(stride) = stride {
                    hand_over(progress, stride, world, colours, &mut previewed);
                }
                let within = read.min(records) as f32 / records as f32;
                progress.progress((file_index as f32 + within) / files.len() as f32);
            };
        for (index, scan) in scans.iter().enumerate() {
            let first = world.len();
            let points = reader.pointcloud_simple(scan).map_err(bad)?;
            for point in points {
                let point = point.map_err(bad)?;
                read += 1;
                if read.is_multiple_of(REPORT_POINTS) {
                    report(read, progress, &world, &colours);
                }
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
            report(read, progress, &world, &colours);
            let name = station_name(file, scan, index, scans.len());
            stations.push(ScanStation {
                name: unique_name(&stations, name),
                scanner_from_world: scanner_from_world(scan.transform.as_ref()),
                points: first..world.len(),
                grid: grid(scan),
            });
        }
        if with_photos {
            images.read_from(file, &mut reader)?;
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
    Ok(E57Cloud {
        cloud,
        skipped,
        stations,
        images,
    })
}

/// Hands `listener` the sample among the points read (`world`, `colours`) after
/// `previewed`, which moves to the end.
fn hand_over(
    listener: &mut dyn ReadListener,
    stride: usize,
    world: &[[f64; 3]],
    colours: &[Option<[u8; 3]>],
    previewed: &mut usize,
) {
    let range = *previewed..world.len();
    *previewed = world.len();
    hand_sample(listener, stride, range, |i| (world[i], colours[i]));
}

/// The scan's own name, else the file stem (with the scan's number when the file holds
/// several).
fn station_name(file: &Path, scan: &::e57::PointCloud, index: usize, scans: usize) -> String {
    if let Some(name) = scan
        .name
        .as_deref()
        .map(str::trim)
        .filter(|n| !n.is_empty())
    {
        return name.to_owned();
    }
    let stem = file
        .file_stem()
        .map_or_else(|| "scan".into(), |s| s.to_string_lossy().into_owned());
    if scans > 1 {
        format!("{stem}_{}", index + 1)
    } else {
        stem
    }
}

/// `name`, or `name_2`, `name_3`… when an earlier station has it.
fn unique_name(stations: &[ScanStation], name: String) -> String {
    let taken = |n: &str| stations.iter().any(|s| s.name == n);
    if !taken(&name) {
        return name;
    }
    (2..)
        .map(|k| format!("{name}_{k}"))
        .find(|n| !taken(n))
        .expect("an unused suffix exists")
}

/// E57 poses map scanner coordinates to world ones (`x_world = R · x_scan + t`); a scan
/// without a pose is in world coordinates.
fn scanner_from_world(transform: Option<&::e57::Transform>) -> Pose {
    let Some(t) = transform else {
        return Pose::identity();
    };
    let q = &t.rotation;
    let world_from_scanner = UnitQuaternion::from_quaternion(Quaternion::new(q.w, q.x, q.y, q.z))
        .to_rotation_matrix()
        .into_inner();
    let rotation = world_from_scanner.transpose();
    let translation = Vector3::new(t.translation.x, t.translation.y, t.translation.z);
    Pose {
        translation: -(rotation * translation),
        rotation,
    }
}

/// The row/column grid size from the scan's index bounds.
fn grid(scan: &::e57::PointCloud) -> Option<ScanGrid> {
    if !scan.has_row_column() {
        return None;
    }
    let bounds = scan.index_bounds.as_ref()?;
    let span = |lo: Option<i64>, hi: Option<i64>| {
        let (lo, hi) = (lo?, hi?);
        u32::try_from(hi.checked_sub(lo)?.checked_add(1)?).ok()
    };
    Some(ScanGrid {
        rows: span(bounds.row_min, bounds.row_max)?,
        columns: span(bounds.column_min, bounds.column_max)?,
    })
}
