//! The built-in synthetic heritage scene with full ground truth (SPEC §10).
//!
//! A wall segment on a ridge — gently curved, sloping, with a walkway between two
//! parapets — carries two rows of repetitive merlons of the two shapes of seed 000
//! (convex and long bar). Some merlons are eroded by known volume fractions covering the
//! three damage grades, some are missing (one pair on both sides, one on each side alone).
//! Beside it stands a small bridge with a barrel vault (the curved surface of seed 002's
//! bridge). Stone blocks and bricks with mortar joints carry patches of seed 002's
//! anomaly classes with irregular outlines, some across corners and on the vault, some
//! hidden from some views.
//!
//! From that one triangle mesh ([`site::Site`]) the generator derives everything with
//! exact ground truth:
//! the mesh (GLB, per-triangle class and instance), a noisy point cloud with uneven
//! density (PLY; labels in a separate GT file), oblique drone photos (and one under the
//! arch, [`cameras`]) through real lens distortion with class and instance masks
//! rendered through the same rays ([`render`]), cameras (COLMAP text and `cameras.json`)
//! and the merlon table ([`ground_truth`]). World frame: metres, z up, right-handed.
//! Class ids and colours are [`crate::model::LabelSet::heritage_default`]; the labelling
//! rule is in [`patches`].
//!
//! Determinism: every random choice comes from [`crate::util::rng`] streams keyed by the seed and the
//! item (point, pixel, merlon, view), so the output bytes depend only on the parameters.

pub mod arch;
pub mod cache;
pub mod cameras;
pub mod click_loop;
pub mod export;
pub mod ground_truth;
pub mod materials;
pub mod merlons;
pub mod noise;
pub mod params;
pub mod patches;
pub mod perturb;
pub mod polyhedron;
pub mod raster;
pub mod raycast;
pub mod refine;
pub mod render;
pub mod robustness;
pub mod sampling;
pub mod scan;
pub mod shadow;
pub mod site;
pub mod surface;
pub mod visibility;
pub mod wall;
pub mod write;

#[cfg(test)]
mod tests;

use std::path::PathBuf;
use std::sync::mpsc::sync_channel;
use std::time::Instant;

use nalgebra::Vector3;

pub use params::{Contrast, DemoParams};

use crate::io::FormatError;
use crate::model::CameraModel;
use crate::model::camera::UnprojectError;
use render::{RayMap, RenderedView, render_view};

/// Direction towards the sun (azimuth −60°, elevation 40°), lighting the outer face.
pub fn sun_direction() -> Vector3<f64> {
    let (az, el) = ((-60f64).to_radians(), 40f64.to_radians());
    Vector3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin())
}

/// What the generator is doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// Building the geometry.
    Geometry,
    /// Sampling the point cloud.
    Cloud,
    /// Writing the mesh.
    Mesh,
    /// Rendering photos and masks.
    Images,
    /// Writing cameras and ground truth.
    Finishing,
}

impl Stage {
    /// Short label for progress displays.
    pub fn label(self) -> &'static str {
        match self {
            Self::Geometry => "geometry",
            Self::Cloud => "point cloud",
            Self::Mesh => "mesh",
            Self::Images => "photos",
            Self::Finishing => "ground truth",
        }
    }
}

/// A progress report: `done` of `total` units of `stage`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Progress {
    /// Current stage.
    pub stage: Stage,
    /// Units done.
    pub done: u64,
    /// Units in this stage.
    pub total: u64,
}

/// What was generated.
#[derive(Clone, Debug, PartialEq)]
pub struct DemoSummary {
    /// The scene folder.
    pub out: PathBuf,
    /// Mesh triangles.
    pub triangles: usize,
    /// Cloud points.
    pub points: usize,
    /// Photos.
    pub images: usize,
    /// Merlons present / slots.
    pub merlons_present: usize,
    /// Merlon slots.
    pub merlon_slots: usize,
    /// Seconds spent per stage.
    pub seconds: Vec<(Stage, f64)>,
}

/// Why the demo could not be generated.
#[derive(Debug, thiserror::Error)]
pub enum DemoError {
    /// A parameter is out of range.
    #[error("{0}")]
    InvalidParams(String),
    /// The output folder exists and is not an Ashlar scene, so it is not replaced.
    #[error("{} exists and is not an Ashlar scene (no scene.json); refusing to replace it", .0.display())]
    NotAScene(PathBuf),
    /// A camera could not be unprojected.
    #[error("camera of {image}: {source}")]
    Camera {
        /// Image name.
        image: String,
        /// The failure.
        source: UnprojectError,
    },
    /// A file could not be written.
    #[error(transparent)]
    Format(#[from] FormatError),
}

/// Generates the demo scene into `params.out` (see the module docs), reporting progress.
pub fn generate(
    params: &DemoParams,
    progress: &mut dyn FnMut(Progress),
) -> Result<DemoSummary, DemoError> {
    params.validate().map_err(DemoError::InvalidParams)?;
    let writer = write::SceneWriter::create(&params.out)?;
    let mut seconds = Vec::new();
    let mut clock = Instant::now();
    let mut lap = |stage: Stage, clock: &mut Instant| {
        seconds.push((stage, clock.elapsed().as_secs_f64()));
        *clock = Instant::now();
    };
    let report = |progress: &mut dyn FnMut(Progress), stage, done: usize, total: usize| {
        progress(Progress {
            stage,
            done: done as u64,
            total: total as u64,
        });
    };

    report(progress, Stage::Geometry, 0, 1);
    let mut site = site::Site::build(params.seed);
    site.contrast = params.contrast;
    let views = cameras::plan_views(
        &site,
        params.images,
        params.width,
        params.height,
        params.seed,
    );
    let images = export::calibrated_images(&views);
    report(progress, Stage::Geometry, 1, 1);
    lap(Stage::Geometry, &mut clock);

    let mut cloud = sampling::sample_cloud(&site, params.points, &mut |done| {
        report(progress, Stage::Cloud, done, params.points);
    });
    writer.write_cloud(&mut cloud)?;
    lap(Stage::Cloud, &mut clock);

    report(progress, Stage::Mesh, 0, 1);
    writer.write_mesh(&export::labelled_mesh(&site))?;
    report(progress, Stage::Mesh, 1, 1);
    lap(Stage::Mesh, &mut clock);

    let boxes = render_all(&site, &views, &images, &writer, progress)?;
    lap(Stage::Images, &mut clock);

    report(progress, Stage::Finishing, 0, 1);
    writer.write_cameras(&images, &export::sparse_points(&cloud))?;
    let truths = ground_truth::merlon_truths(&site);
    let names: Vec<String> = images.iter().map(|i| i.name.clone()).collect();
    let json = ground_truth::objects_json(&site, &truths, &names);
    writer.write_text("gt/objects.json", &format!("{json:#}\n"))?;
    writer.write_text("gt/objects.csv", &ground_truth::objects_csv(&truths))?;
    let boxes = ground_truth::boxes_coco(&boxes);
    writer.write_text("gt/boxes.json", &format!("{boxes:#}\n"))?;
    writer.write_text("gt/README.txt", GT_README)?;
    writer.write_text("scene.json", &write::scene_manifest())?;
    let out = writer.finish()?;
    report(progress, Stage::Finishing, 1, 1);
    lap(Stage::Finishing, &mut clock);
    Ok(DemoSummary {
        out,
        triangles: site.mesh.triangles.len(),
        points: cloud.len(),
        images: views.len(),
        merlons_present: site.merlons.iter().filter(|m| m.is_present()).count(),
        merlon_slots: site.merlons.len(),
        seconds,
    })
}

/// Renders every view while a second thread encodes the previous one; returns each photo's
/// merlon boxes.
fn render_all(
    site: &site::Site,
    views: &[cameras::View],
    images: &[crate::io::CalibratedImage],
    writer: &write::SceneWriter,
    progress: &mut dyn FnMut(Progress),
) -> Result<Vec<ground_truth::PhotoBoxes>, DemoError> {
    let shadow = shadow::ShadowMap::new(&site.mesh, sun_direction());
    let mut maps: Vec<(CameraModel, RayMap)> = Vec::new();
    std::thread::scope(|scope| {
        let (tx, rx) = sync_channel::<(String, RenderedView)>(1);
        let encoder = scope.spawn(
            move || -> Result<Vec<ground_truth::PhotoBoxes>, DemoError> {
                let mut boxes = Vec::new();
                for (stem, view) in rx {
                    writer.write_view(&stem, &view)?;
                    let found = ground_truth::instance_boxes(&view.instance, view.width);
                    boxes.push((format!("{stem}.jpg"), view.width, view.height, found));
                }
                Ok(boxes)
            },
        );
        let total = views.len();
        let mut result = Ok(());
        for (k, view) in views.iter().enumerate() {
            progress(Progress {
                stage: Stage::Images,
                done: k as u64,
                total: total as u64,
            });
            let camera = &view.camera;
            let map_index = match maps.iter().position(|(m, r)| {
                *m == camera.model
                    && r.width == camera.width as usize
                    && r.height == camera.height as usize
            }) {
                Some(i) => i,
                None => match RayMap::new(camera) {
                    Ok(map) => {
                        maps.push((camera.model.clone(), map));
                        maps.len() - 1
                    }
                    Err(source) => {
                        result = Err(DemoError::Camera {
                            image: images[k].name.clone(),
                            source,
                        });
                        break;
                    }
                },
            };
            let rendered = render_view(site, camera, &maps[map_index].1, &shadow, k as u64);
            if tx.send((export::image_stem(k), rendered)).is_err() {
                break;
            }
        }
        drop(tx);
        let encoded = encoder.join().unwrap_or_else(|_| {
            Err(DemoError::InvalidParams(
                "the image encoder thread panicked".into(),
            ))
        });
        progress(Progress {
            stage: Stage::Images,
            done: total as u64,
            total: total as u64,
        });
        result.and(encoded)
    })
}

/// `gt/README.txt`.
const GT_README: &str = "\
Ground truth of the Ashlar demo scene (synthetic, exact). masks/NAME.png holds one 8-bit class \
id per pixel of images/NAME.jpg (ids and colours: objects.json \"classes\"; 0 = sky/ground/none) \
and masks/instances/NAME.png one 16-bit instance id (the merlon object id, 0 = none); both were \
rendered through the same rays and lens model as the photos, with occlusion. cloud_labels.ply is \
cloud.ply point for point with the true class and instance of each point (outliers have class 0). \
objects.json and objects.csv list every merlon slot: shape (convex or long_bar), status (present \
or missing), centroid, true intact volume, true volume after erosion, reduction against the \
intact volume of its shape, damage grade (<30 % none_slight, 30-60 % moderate, >60 % severe, \
missing = destroyed) and the merlon opposite it; for missing merlons the centroid is where the \
intact merlon stood. objects.json also describes the anomaly patches, the wall and the bridge. boxes.json lists the bounding box of every merlon in every photo as COCO detections (category merlon), as a detector would give them to `ashlar segment images --boxes gt/boxes.json`.
";
