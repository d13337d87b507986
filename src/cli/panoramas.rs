//! `ashlar panoramas`: per scanner station, an equirectangular panorama and virtual
//! pinhole views synthesized from its points, each with its pixel ↔ point index, written
//! as an ordinary scene (SPEC §6, seed 001 §3.1).
//!
//! Output: `scene.json` (with `"pixel_index": "index"`), `classes.json`, `cameras.json`
//! (the panoramas as `equirectangular`, the views as undistorted `opencv` cameras),
//! `images/KEY.png`, `index/KEY.pxi` and `cloud.ply` (every station's points, in the
//! scene's order, so the indices' point ids are its rows).

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use image::ImageEncoder;
use image::codecs::png::PngEncoder;
use indicatif::{ProgressBar, ProgressStyle};

use super::SceneArgs;
use super::demo::parse_size;
use crate::algo::panorama::{
    SynthesisParams, ViewParams, default_panorama_size, default_view_params, index_image,
    panorama_camera, render_rgb, view_key, virtual_views,
};
use crate::io::pixel_index::{PIXEL_INDEX_EXTENSION, write_pixel_index};
use crate::io::ply::{PlyWriteOptions, PositionType, write_point_cloud};
use crate::io::{CalibratedImage, FormatError, write_atomically, write_cameras_json};
use crate::model::{Camera, PointCloud, Scene};

/// Arguments of `ashlar panoramas`.
#[derive(Debug, clap::Args)]
pub struct PanoramasArgs {
    /// The scan scene (an `.e57` file, a folder of them, or a scene naming one).
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Output scene folder (replaced if it exists).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Panorama size WIDTHxHEIGHT (default: the scan's grid, else one pixel per point).
    #[arg(long, value_parser = parse_size)]
    pub size: Option<(u32, u32)>,
    /// Yaw step of the virtual views, degrees (0: panoramas only).
    #[arg(long, value_name = "DEG", default_value_t = 45.0)]
    pub views: f64,
    /// Horizontal field of view of the virtual views, degrees.
    #[arg(long, value_name = "DEG", default_value_t = 90.0)]
    pub fov: f64,
    /// Virtual view size WIDTHxHEIGHT (default: the panorama's resolution, portrait 3:4).
    #[arg(long, value_parser = parse_size)]
    pub view_size: Option<(u32, u32)>,
    /// Empty pixels within this many pixels of a point show it.
    #[arg(long, value_name = "PX", default_value_t = SynthesisParams::default().fill_radius_px)]
    pub fill: u32,
}

/// Runs `ashlar panoramas`.
pub fn run(args: &PanoramasArgs) -> anyhow::Result<()> {
    let start = Instant::now();
    let scene = args.scene.load()?;
    let Some(cloud) = scene.cloud.as_ref() else {
        bail!(
            "{}: the scene has no point cloud",
            args.scene.scene.display()
        );
    };
    if scene.stations.is_empty() {
        bail!(
            "{}: the scene has no scanner stations (panoramas are made from E57 scans, \
             which record where each scan was taken)",
            args.scene.scene.display()
        );
    }
    if args.size.is_some_and(|(w, h)| w < 2 || h < 1) || !(0.0..=360.0).contains(&args.views) {
        bail!("--size must be at least 2x1 and --views within 0–360");
    }
    if !(1.0..179.0).contains(&args.fov) {
        bail!("--fov must be between 1 and 179 degrees");
    }
    let images = planned_images(&scene, args);
    let bar = ProgressBar::new(images.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{msg:>12} [{bar:40}] {pos}/{len} {elapsed}")
            .context("progress bar template")?
            .progress_chars("=> "),
    );
    bar.set_message("synthesizing");
    let params = SynthesisParams {
        fill_radius_px: args.fill,
    };
    crate::io::write_dir_atomically(&args.out, |dir| {
        for sub in ["images", "index"] {
            let path = dir.join(sub);
            std::fs::create_dir_all(&path).map_err(|e| FormatError::io(&path, &e))?;
        }
        let mut calibrated = Vec::new();
        for planned in &images {
            let station = &scene.stations[planned.station];
            let index = index_image(cloud, station.points.clone(), &planned.camera, &params);
            let rgb = render_rgb(&index, cloud);
            let name = format!("{}.png", planned.key);
            write_png(&dir.join("images").join(&name), &planned.camera, &rgb)?;
            let index_path = dir
                .join("index")
                .join(format!("{}.{PIXEL_INDEX_EXTENSION}", planned.key));
            write_pixel_index(&index_path, &index)?;
            calibrated.push(CalibratedImage {
                name,
                camera: planned.camera.clone(),
            });
            bar.inc(1);
        }
        write_cameras_json(&dir.join("cameras.json"), &calibrated)?;
        bar.set_message("cloud");
        write_cloud(&dir.join("cloud.ply"), cloud)?;
        write_text(&dir.join("classes.json"), &labels_json(&scene))?;
        write_text(&dir.join("scene.json"), &manifest(&scene.name))
    })?;
    bar.finish_and_clear();
    let panoramas = scene.stations.len();
    println!(
        "wrote {panoramas} panoramas and {} virtual views of {} points to {} in {:.1} s",
        images.len() - panoramas,
        cloud.len(),
        args.out.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

/// One image to synthesize.
struct PlannedImage {
    station: usize,
    key: String,
    camera: Camera,
}

/// Each station's panorama, then its views.
fn planned_images(scene: &Scene, args: &PanoramasArgs) -> Vec<PlannedImage> {
    let mut out = Vec::new();
    for (k, station) in scene.stations.iter().enumerate() {
        let (w, h) = args.size.unwrap_or_else(|| default_panorama_size(station));
        out.push(PlannedImage {
            station: k,
            key: station.name.clone(),
            camera: panorama_camera(station, w, h),
        });
        let defaults = default_view_params(w);
        let (vw, vh) = args.view_size.unwrap_or((defaults.width, defaults.height));
        let views = ViewParams {
            step_deg: args.views,
            fov_deg: args.fov,
            width: vw,
            height: vh,
        };
        for (yaw, camera) in virtual_views(station, &views) {
            out.push(PlannedImage {
                station: k,
                key: view_key(&station.name, yaw),
                camera,
            });
        }
    }
    out
}

fn write_png(path: &Path, camera: &Camera, rgb: &[u8]) -> Result<(), FormatError> {
    write_atomically(path, |w| {
        PngEncoder::new(w)
            .write_image(
                rgb,
                camera.width,
                camera.height,
                image::ExtendedColorType::Rgb8,
            )
            .map_err(std::io::Error::other)
    })
}

fn write_cloud(path: &Path, cloud: &PointCloud) -> Result<(), FormatError> {
    let mut plain = cloud.clone();
    plain.labels = crate::model::PointLabels::default();
    let options = PlyWriteOptions {
        positions: PositionType::Auto,
        ..PlyWriteOptions::default()
    };
    write_point_cloud(path, &plain, &options)
}

fn write_text(path: &Path, text: &str) -> Result<(), FormatError> {
    use std::io::Write as _;
    write_atomically(path, |w| w.write_all(text.as_bytes()))
}

fn labels_json(scene: &Scene) -> String {
    let text = serde_json::to_string_pretty(&scene.labels).expect("a label set serializes");
    format!("{text}\n")
}

fn manifest(name: &str) -> String {
    let value = serde_json::json!({
        "format": "ashlar-scene", "version": 1, "name": format!("{name} panoramas"),
        "images": "images", "cameras": "cameras.json", "cloud": "cloud.ply",
        "labels": "classes.json", "pixel_index": "index",
    });
    format!("{value:#}\n")
}
