//! `ashlar demo --scan`: the scanner scene of SPEC §6 with full ground truth (seed 001).
//!
//! A room with windows, doors (one with a glass panel), boards and signs, and the street
//! outside ([`building`]), scanned from two stations ([`scanner`]) and written as one
//! structured E57 file per station, so the folder is a scene for every command:
//!
//! `scene.json`, `classes.json` (the building palette), `station_01.e57`,
//! `station_02.e57`, and under `gt/`: `cloud_labels.ply` (the scans' points in reading
//! order with `class`, `instance` and `through_glass`, the glass instance a beam passed
//! before its return, 0 for none), `windows.csv` (each pane's centre, normal, area and
//! size in the glass CSV's columns), `objects.csv` (doors, boards, signs: centroid of
//! their own points), and `masks/` with `masks/instances/`: what a perfect segmenter draws
//! on the images `ashlar panoramas` synthesizes at its default sizes — every pixel's ray
//! cast through the building, labelled with the window or door whose glass it passes,
//! else with what it hits.

pub mod building;
pub mod scanner;

use std::fmt::Write as _;
use std::path::PathBuf;

use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use rayon::prelude::*;

use self::building::{Building, building};
use self::scanner::{Return, cast, grid_rows, scan};
use super::DemoError;
use super::write::SceneWriter;
use crate::algo::panorama::{
    default_panorama_size, default_view_params, panorama_camera, view_key, virtual_views,
};
use crate::io::e57_write::{E57Point, E57Scan, write_e57};
use crate::io::mask_png::write_label_png;
use crate::io::ply::{PlyWriteOptions, PositionType, write_point_cloud};
use crate::model::labels::building_class_id::{DOOR, GLASS};
use crate::model::{
    Camera, ExtraProperty, LabelSet, PointCloud, PointLabels, Pose, ScalarArray, ScanGrid,
    ScanStation,
};
use crate::util::rng::stream;

/// Options of the scan demo.
#[derive(Clone, Debug, PartialEq)]
pub struct ScanDemoParams {
    /// Folder to write.
    pub out: PathBuf,
    /// About how many points all stations together return.
    pub points: usize,
    /// Seed of every placement and every noise draw.
    pub seed: u64,
}

/// What was written.
#[derive(Clone, Debug, PartialEq)]
pub struct ScanDemoSummary {
    /// The scene folder.
    pub out: PathBuf,
    /// Stations (E57 files).
    pub stations: usize,
    /// Points over all stations.
    pub points: usize,
    /// Windows (glass panes).
    pub windows: usize,
    /// Doors, boards and signs.
    pub objects: usize,
}

/// Writes the scan demo.
pub fn generate_scan(params: &ScanDemoParams) -> Result<ScanDemoSummary, DemoError> {
    let site = building(params.seed);
    let per_station = params.points.max(1_000) / site.stations.len();
    // rows = columns · 150/360, so columns² · 150/360 ≈ the station's points.
    let columns = ((per_station as f64 * 360.0 / 150.0).sqrt().round() as u32).next_multiple_of(8);
    let writer = SceneWriter::create_with(&params.out, &["gt/masks/instances"])?;
    let mut all: Vec<Return> = Vec::new();
    let mut stations = Vec::new();
    for (k, &(centre, yaw)) in site.stations.iter().enumerate() {
        let name = format!("station_{:02}", k + 1);
        let returns = scan(&site, centre, yaw, columns, params.seed, k as u64);
        let e57 = e57_scan(&name, centre, yaw, columns, &returns, params.seed, k as u64);
        write_e57(&writer.path(&format!("{name}.e57")), &[e57])?;
        let first = all.len();
        all.extend(returns);
        stations.push(station(name, centre, yaw, columns, first..all.len()));
    }
    write_truth_cloud(&writer, &all)?;
    for station in &stations {
        write_truth_masks(&writer, &site, station)?;
    }
    writer.write_text("gt/windows.csv", &windows_csv(&site, &all))?;
    writer.write_text("gt/objects.csv", &objects_csv(&site, &all))?;
    writer.write_text("gt/README.txt", README)?;
    let classes = serde_json::to_string_pretty(&LabelSet::building_default())
        .map_err(|e| DemoError::Format(crate::io::FormatError::file(&params.out, e.to_string())))?;
    writer.write_text("classes.json", &format!("{classes}\n"))?;
    writer.write_text("scene.json", &manifest())?;
    let out = writer.finish()?;
    Ok(ScanDemoSummary {
        out,
        stations: stations.len(),
        points: all.len(),
        windows: site.panes.len(),
        objects: site.objects.len(),
    })
}

const README: &str = "Ground truth of the Ashlar scan demo (`ashlar demo --scan`).\n\
cloud_labels.ply: the stations' points in the order the scene reads them, with class, \
instance and through_glass (the window or door instance whose glass the beam passed).\n\
windows.csv: each window pane (object_id = the window's instance), in the columns of \
`ashlar glass`.\n\
objects.csv: doors, boards and signs with the centroid of their own points.\n\
masks/: class and instance masks of the panoramas and virtual views that `ashlar \
panoramas` writes at its default sizes.\n";

fn manifest() -> String {
    let value = serde_json::json!({
        "format": "ashlar-scene", "version": 1, "name": "ashlar-scan-demo",
        "cloud": ".", "labels": "classes.json",
    });
    format!("{value:#}\n")
}

/// The station as the scene reader will see it.
fn station(
    name: String,
    centre: Vector3<f64>,
    yaw: f64,
    columns: u32,
    points: std::ops::Range<usize>,
) -> ScanStation {
    let rotation = *Rotation3::from_axis_angle(&Vector3::z_axis(), -yaw).matrix();
    ScanStation {
        name,
        scanner_from_world: Pose {
            translation: -(rotation * centre),
            rotation,
        },
        points,
        grid: Some(ScanGrid {
            rows: grid_rows(columns),
            columns,
        }),
    }
}

fn e57_scan(
    name: &str,
    centre: Vector3<f64>,
    yaw: f64,
    columns: u32,
    returns: &[Return],
    seed: u64,
    station: u64,
) -> E57Scan {
    let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw);
    E57Scan {
        name: name.to_owned(),
        rotation_wxyz: [q.w, q.i, q.j, q.k],
        translation: centre.into(),
        rows: grid_rows(columns),
        columns,
        points: returns
            .iter()
            .enumerate()
            .map(|(i, r)| E57Point {
                xyz: r.in_scanner.into(),
                rgb: point_colour(r, seed, station, i),
                intensity: r.hit.surface.intensity,
                row: r.row,
                column: r.column,
            })
            .collect(),
    }
}

/// The surface colour with a little per-point noise (stable per seed, station and point).
fn point_colour(r: &Return, seed: u64, station: u64, i: usize) -> [u8; 3] {
    let mut rng = stream(seed ^ 0xC010, station, i as u64);
    let shade = rng.range(-8.0, 8.0);
    r.hit
        .surface
        .colour
        .map(|c| (f64::from(c) + shade).clamp(0.0, 255.0) as u8)
}

fn write_truth_cloud(writer: &SceneWriter, all: &[Return]) -> Result<(), DemoError> {
    let world: Vec<[f64; 3]> = all.iter().map(|r| r.in_world.into()).collect();
    let mut cloud = PointCloud::from_world_positions(&world);
    let mut labels = PointLabels::unlabeled(all.len());
    labels.class = all.iter().map(|r| r.hit.surface.class).collect();
    labels.instance = all.iter().map(|r| r.hit.surface.instance).collect();
    cloud.labels = labels;
    cloud.extras.push(ExtraProperty {
        name: "through_glass".into(),
        values: ScalarArray::U32(all.iter().map(|r| r.hit.through).collect()),
    });
    let options = PlyWriteOptions {
        positions: PositionType::Double,
        ..PlyWriteOptions::default()
    };
    Ok(write_point_cloud(
        &writer.path("gt/cloud_labels.ply"),
        &cloud,
        &options,
    )?)
}

/// The class of what a pixel shows: the window or door whose glass its ray passes, else
/// the surface it hits (0 for nothing).
fn pixel_truth(site: &Building, camera: &Camera, col: u32, row: u32) -> (u16, u16) {
    let Ok(ray) = camera.ray_in_world([f64::from(col) + 0.5, f64::from(row) + 0.5]) else {
        return (0, 0);
    };
    let hit = cast(site, &ray.origin, &ray.direction, || false);
    let glass_owner = |instance: u32| {
        if site.panes.iter().any(|p| p.instance == instance) {
            GLASS
        } else {
            DOOR
        }
    };
    match hit {
        Some(h) if h.through != 0 => (glass_owner(h.through), h.through as u16),
        Some(h) => (h.surface.class, h.surface.instance as u16),
        None => (0, 0),
    }
}

fn write_truth_masks(
    writer: &SceneWriter,
    site: &Building,
    station: &ScanStation,
) -> Result<(), DemoError> {
    let (w, h) = default_panorama_size(station);
    let mut images = vec![(station.name.clone(), panorama_camera(station, w, h))];
    for (yaw, camera) in virtual_views(station, &default_view_params(w)) {
        images.push((view_key(&station.name, yaw), camera));
    }
    for (key, camera) in images {
        let (w, h) = (camera.width, camera.height);
        let truth: Vec<(u16, u16)> = (0..w * h)
            .into_par_iter()
            .map(|i| pixel_truth(site, &camera, i % w, i / w))
            .collect();
        let classes: Vec<u16> = truth.iter().map(|t| t.0).collect();
        let instances: Vec<u16> = truth.iter().map(|t| t.1).collect();
        write_label_png(&writer.path(&format!("gt/masks/{key}.png")), w, h, &classes)?;
        write_label_png(
            &writer.path(&format!("gt/masks/instances/{key}.png")),
            w,
            h,
            &instances,
        )?;
    }
    Ok(())
}

/// `gt/windows.csv`: the panes, in `ashlar glass`'s columns; `points` counts the
/// window's own returns (frame and pane).
fn windows_csv(site: &Building, all: &[Return]) -> String {
    let mut out = String::from(crate::io::glass_table::GLASS_HEADER);
    out.push('\n');
    for pane in &site.panes {
        let own = all
            .iter()
            .filter(|r| r.hit.surface.instance == pane.instance)
            .count();
        let (c, n) = (pane.centre, pane.normal);
        let _ = writeln!(
            out,
            "{},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{own}",
            pane.instance,
            c.x,
            c.y,
            c.z,
            n.x,
            n.y,
            n.z,
            pane.width * pane.height,
            pane.width,
            pane.height,
        );
    }
    out
}

/// `gt/objects.csv`: `object_id,class,has_glass,centroid_x,centroid_y,centroid_z,points`.
fn objects_csv(site: &Building, all: &[Return]) -> String {
    let mut out =
        String::from("object_id,class,has_glass,centroid_x,centroid_y,centroid_z,points\n");
    for object in &site.objects {
        let own: Vec<&Vector3<f64>> = all
            .iter()
            .filter(|r| r.hit.surface.instance == object.instance)
            .map(|r| &r.in_world)
            .collect();
        let centroid = own.iter().fold(Vector3::zeros(), |s, p| s + *p) / own.len().max(1) as f64;
        let _ = writeln!(
            out,
            "{},{},{},{:.6},{:.6},{:.6},{}",
            object.instance,
            object.class,
            u8::from(object.has_glass),
            centroid.x,
            centroid.y,
            centroid.z,
            own.len()
        );
    }
    out
}
