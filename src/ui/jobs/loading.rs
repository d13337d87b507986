//! Opening a scene (or generating the demo scene first) on a background thread, with
//! progress for the loading screen and, while the cloud is read, samples of the points
//! read so far for it to draw ([`LoadMessage::Preview`]).
//!
//! The demo scene is generated once per parameter set into the cache folder
//! (`$XDG_CACHE_HOME/ashlar`, else `~/.cache/ashlar`) and reused afterwards; so are the
//! panoramas of a scan opened without photos. After the scene is read, the strip's
//! thumbnails that the thumbnail cache holds are read from it; the others are made once the
//! workspace is up ([`crate::ui::jobs::thumbnails`]).

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::mpsc::{Receiver, Sender, channel};
use std::time::{Duration, Instant};

use image::RgbImage;

use crate::demo::{DemoParams, Progress, generate};
use crate::export::panorama_scene::{PanoramaOptions, write_panorama_scene};
use crate::io::ReadListener;
use crate::io::e57_images::is_embedded_photo;
use crate::io::project::{AutosaveKey, RecoverableAutosave, load_project};
use crate::io::scene::{SceneOverrides, load_scene_reporting};
use crate::model::{PointCloud, Project, Scene, SceneSource};
use crate::ui::jobs::thumbnails::cached_thumbnails;
use crate::ui::propagate_panel::GrowthControls;
use crate::ui::state::document::Document;
use crate::ui::state::project_io::from_project;
use crate::util::file_key::{file_identity, fnv1a};

/// What to open.
#[derive(Clone, Debug, PartialEq)]
pub enum OpenRequest {
    /// A scene folder, `scene.json` or project folder.
    Scene(PathBuf),
    /// The autosave a crashed session left behind.
    Recover(RecoverableAutosave),
    /// The built-in demo scene with these parameters, generated into `out` unless a scene
    /// is already there.
    Demo(DemoParams),
}

impl OpenRequest {
    /// What the loading screen says it is opening.
    pub fn describe(&self) -> String {
        match self {
            Self::Scene(path) => path.display().to_string(),
            Self::Recover(r) => format!(
                "the autosave of {}",
                r.project_hint
                    .as_ref()
                    .map_or("an unsaved project".to_owned(), |p| p.display().to_string())
            ),
            Self::Demo(p) => format!("the demo scene ({} photos, {} points)", p.images, p.points),
        }
    }
}

/// A project opened with its scene.
pub struct OpenedProject {
    /// The labels.
    pub document: Document,
    /// Its growth settings.
    pub growth: GrowthControls,
    /// Its folder (`None` for a recovered project never saved).
    pub path: Option<PathBuf>,
    /// The autosave it was recovered from: the session keeps writing (and finally
    /// clears) that one instead of leaving it to be offered again.
    pub recovered: Option<AutosaveKey>,
}

/// An opened scene with what the workspace needs at once.
pub struct LoadedScene {
    /// What the scene was opened from (recorded in saved projects).
    pub source: SceneSource,
    /// The project, when one was opened.
    pub project: Option<OpenedProject>,
    /// The scene.
    pub scene: Scene,
    /// One small RGB thumbnail per photo from the thumbnail cache (`None`: not made yet).
    pub thumbnails: Vec<Option<RgbImage>>,
    /// Median ground sampling distance in metres (growth radius unit).
    pub gsd_m: f64,
    /// The folder the scene came from (what recent lists remember).
    pub path: PathBuf,
}

/// A message from the loader.
pub enum LoadMessage {
    /// `fraction` (0..=1) of `stage` is done.
    Progress {
        /// What is happening.
        stage: String,
        /// Fraction done.
        fraction: f32,
    },
    /// A scene of nothing but a sample of the point cloud read so far, to draw while the
    /// rest is read.
    Preview(Arc<Scene>),
    /// The scene is ready.
    Done(Box<LoadedScene>),
    /// Opening failed; the message names the file and the reason.
    Failed(String),
}

/// A running load.
pub struct LoadJob {
    /// Loader messages.
    pub messages: Receiver<LoadMessage>,
    /// What is being opened.
    pub request: OpenRequest,
}

/// The user's cache folder, else one in the system temp folder.
fn cache_base() -> PathBuf {
    crate::util::cache_root::user_cache_root()
        .unwrap_or_else(|| std::env::temp_dir().join("ashlar"))
}

/// The folder the demo scene with `params` is cached in.
pub fn demo_cache_dir(params: &DemoParams) -> PathBuf {
    cache_base().join(format!(
        "demo-s{}-p{}-i{}-{}x{}",
        params.seed, params.points, params.images, params.width, params.height
    ))
}

impl LoadJob {
    /// Starts loading; `wake` is called after every message (`request_repaint`).
    pub fn spawn(request: OpenRequest, wake: impl Fn() + Send + 'static) -> std::io::Result<Self> {
        let (tx, messages) = channel();
        let job_request = request.clone();
        std::thread::Builder::new()
            .name("ashlar-load".into())
            .spawn(move || {
                let report = Reporter {
                    tx,
                    wake: Box::new(wake),
                };
                let message = match load(&job_request, &report) {
                    Ok(loaded) => LoadMessage::Done(Box::new(loaded)),
                    Err(e) => LoadMessage::Failed(e),
                };
                report.send(message);
            })?;
        Ok(Self { messages, request })
    }
}

/// Where the loader's messages go.
struct Reporter {
    tx: Sender<LoadMessage>,
    wake: Box<dyn Fn() + Send>,
}

impl Reporter {
    fn send(&self, message: LoadMessage) {
        let _ = self.tx.send(message);
        (self.wake)();
    }

    /// `fraction` of `stage` is done.
    fn stage(&self, stage: &str, fraction: f32) {
        self.send(LoadMessage::Progress {
            stage: stage.to_owned(),
            fraction,
        });
    }
}

fn load(request: &OpenRequest, report: &Reporter) -> Result<LoadedScene, String> {
    match request {
        OpenRequest::Scene(path) if path.join("project.json").is_file() => {
            report.stage("reading the project", 0.0);
            let project = load_project(path).map_err(|e| e.to_string())?;
            open_project(&project, Some(path.clone()), None, report)
        }
        OpenRequest::Scene(path) => {
            let source = SceneSource::Folder(canonical(path));
            load_scene_at(path, source, report)
        }
        OpenRequest::Recover(autosave) => {
            report.stage("reading the autosave", 0.0);
            let project = autosave.load().map_err(|e| e.to_string())?;
            open_project(
                &project,
                autosave.project_hint.clone(),
                Some(autosave.key.clone()),
                report,
            )
        }
        OpenRequest::Demo(params) => {
            // A demo in the cache is recorded by its parameters (regenerated anywhere);
            // one written elsewhere by its folder.
            let source = if params.out == demo_cache_dir(params) {
                demo_source(params)
            } else {
                SceneSource::Folder(canonical(&params.out))
            };
            let dir = demo_scene(params, report)?;
            load_scene_at(&dir, source, report)
        }
    }
}

/// How a project records the demo scene with `params`.
fn demo_source(params: &DemoParams) -> SceneSource {
    SceneSource::Demo {
        seed: params.seed,
        points: params.points,
        images: params.images,
        width: params.width,
        height: params.height,
    }
}

/// Generates the demo into `params.out` unless a scene is already there.
fn demo_scene(params: &DemoParams, report: &Reporter) -> Result<PathBuf, String> {
    if !params.out.join("scene.json").is_file() {
        generate(params, &mut |p: Progress| {
            let fraction = p.done as f32 / p.total.max(1) as f32;
            report.stage(
                &format!("generating the demo: {}", p.stage.label()),
                fraction,
            );
        })
        .map_err(|e| format!("generating the demo scene: {e}"))?;
    }
    Ok(params.out.clone())
}

/// Opens the scene of `project` and turns the project into a document over it.
fn open_project(
    project: &Project,
    path: Option<PathBuf>,
    recovered: Option<AutosaveKey>,
    report: &Reporter,
) -> Result<LoadedScene, String> {
    let mut loaded = match &project.scene_source {
        SceneSource::Folder(dir) => load_scene_at(dir, project.scene_source.clone(), report)?,
        SceneSource::Demo {
            seed,
            points,
            images,
            width,
            height,
        } => {
            let mut params = DemoParams {
                seed: *seed,
                points: *points,
                images: *images,
                width: *width,
                height: *height,
                ..DemoParams::default()
            };
            params.out = demo_cache_dir(&params);
            let dir = demo_scene(&params, report)?;
            load_scene_at(&dir, project.scene_source.clone(), report)?
        }
    };
    let (document, growth) = from_project(project, &loaded.scene)?;
    if let Some(path) = &path {
        loaded.path = canonical(path);
    }
    loaded.project = Some(OpenedProject {
        document,
        growth,
        path,
        recovered,
    });
    Ok(loaded)
}

fn load_scene_at(
    path: &Path,
    source: SceneSource,
    report: &Reporter,
) -> Result<LoadedScene, String> {
    report.stage("reading the scene", 0.0);
    let mut listener = CloudPreview::new(report, "reading the point cloud");
    let mut scene = load_scene_reporting(path, &SceneOverrides::default(), &mut listener)
        .map_err(|e| e.to_string())?;
    let scan_alone = scene.images.iter().all(|i| is_embedded_photo(&i.path));
    if scan_alone && !scene.stations.is_empty() {
        scene = panorama_scene(&scene, path, report)?;
    }
    let thumbnails = cached_thumbnails(&scene, &mut |done, total| {
        report.stage(
            "reading the cached thumbnails",
            done as f32 / total.max(1) as f32,
        );
    });
    report.stage("measuring the ground sampling distance", 1.0);
    let gsd_m = scene.gsd_median().unwrap_or(0.01);
    Ok(LoadedScene {
        source,
        project: None,
        scene,
        thumbnails,
        gsd_m,
        path: canonical(path),
    })
}

/// A scan without photos opens as its panoramas and virtual views (SPEC §6), made once into
/// the cache folder (keyed by the scan files' paths, sizes and times) and read from there.
fn panorama_scene(scan: &Scene, path: &Path, report: &Reporter) -> Result<Scene, String> {
    let dir = panorama_cache_dir(path);
    // Two loads of one scan in this process (two windows, the tests) write it once: the
    // folder swap is safe between processes, not between threads of one.
    static SYNTHESIS: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _one_at_a_time = SYNTHESIS.lock().unwrap_or_else(|e| e.into_inner());
    if !dir.join("scene.json").is_file() {
        write_panorama_scene(
            scan,
            &dir,
            &PanoramaOptions::default(),
            &mut |done, total| {
                report.stage(
                    "synthesizing the scan's panoramas",
                    done as f32 / total.max(1) as f32,
                );
            },
        )
        .map_err(|e| format!("making the panoramas of {}: {e}", path.display()))?;
    }
    report.stage("reading the panoramas", 1.0);
    let mut listener = CloudPreview::new(report, "reading the panoramas' point cloud");
    let mut scene = load_scene_reporting(&dir, &SceneOverrides::default(), &mut listener)
        .map_err(|e| e.to_string())?;
    scene.name.clone_from(&scan.name);
    scene.stations.clone_from(&scan.stations);
    Ok(scene)
}

/// The cache folder of the panoramas of the scan at `path` (a file or a folder of files).
fn panorama_cache_dir(path: &Path) -> PathBuf {
    let mut files: Vec<PathBuf> = if path.is_dir() {
        std::fs::read_dir(path)
            .map(|entries| entries.filter_map(Result::ok).map(|e| e.path()).collect())
            .unwrap_or_default()
    } else {
        vec![path.to_owned()]
    };
    files.sort();
    // The layout is part of the key (a scene of another layout is not reused): panoramas,
    // views and the scan's own photos.
    let mut key = b"panoramas, views, photos ".to_vec();
    key.extend(canonical(path).to_string_lossy().as_bytes());
    for file in files.iter().filter(|f| f.is_file()) {
        key.extend(file_identity(file).unwrap_or_default());
    }
    cache_base()
        .join("panoramas")
        .join(format!("{:016x}", fnv1a(&key)))
}

fn canonical(path: &Path) -> PathBuf {
    std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())
}

/// Points the preview of a cloud being read holds at most: few enough to copy and upload
/// every few seconds, enough to show a site's shape.
const PREVIEW_POINTS: usize = 1 << 19;

/// The shortest time between two previews sent.
const PREVIEW_EVERY: Duration = Duration::from_secs(4);

/// Hears the cloud being read: its progress goes to the loading screen as `stage`, and
/// its preview sample, every [`PREVIEW_EVERY`], as a scene of that sample alone.
struct CloudPreview<'a> {
    report: &'a Reporter,
    stage: &'static str,
    /// The sample so far, relative to the first point heard.
    cloud: PointCloud,
    /// Whether every point heard had a colour.
    coloured: bool,
    /// Points of `cloud` when the last preview was sent, and when.
    sent: (usize, Option<Instant>),
}

impl<'a> CloudPreview<'a> {
    fn new(report: &'a Reporter, stage: &'static str) -> Self {
        Self {
            report,
            stage,
            cloud: PointCloud::default(),
            coloured: true,
            sent: (0, None),
        }
    }

    /// Sends the sample as a scene, when it grew and the last one is old enough.
    fn send_preview(&mut self) {
        let (points, at) = self.sent;
        let due = at.is_none_or(|at| at.elapsed() >= PREVIEW_EVERY);
        if self.cloud.positions.len() == points || !due {
            return;
        }
        let mut cloud = PointCloud {
            origin: self.cloud.origin,
            positions: self.cloud.positions.clone(),
            colors: self.coloured.then(|| self.cloud.colors.clone()).flatten(),
            ..PointCloud::default()
        };
        cloud.labels = crate::model::PointLabels::unlabeled(cloud.positions.len());
        self.sent = (cloud.positions.len(), Some(Instant::now()));
        self.report.send(LoadMessage::Preview(Arc::new(Scene {
            cloud: Some(cloud),
            ..Scene::default()
        })));
    }
}

impl ReadListener for CloudPreview<'_> {
    fn progress(&mut self, fraction: f32) {
        self.report.stage(self.stage, fraction);
        // At the end the whole cloud is about to be drawn: a preview would only delay it.
        if fraction < 1.0 {
            self.send_preview();
        }
    }

    fn preview_budget(&self) -> usize {
        PREVIEW_POINTS
    }

    fn preview(&mut self, world: &[[f64; 3]], colors: Option<&[[u8; 3]]>) {
        let Some(first) = world.first() else {
            return;
        };
        if self.cloud.positions.is_empty() {
            self.cloud.origin = nalgebra::Vector3::from(*first);
        }
        let origin = self.cloud.origin;
        self.cloud.positions.extend(
            world
                .iter()
                .map(|p| [0, 1, 2].map(|a| (p[a] - origin[a]) as f32)),
        );
        self.coloured &= colors.is_some();
        if let (true, Some(colors)) = (self.coloured, colors) {
            self.cloud
                .colors
                .get_or_insert_with(Vec::new)
                .extend_from_slice(colors);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::read_listener::preview_stride;
    use crate::model::PointLabels;

    #[test]
    fn a_cloud_read_in_pieces_is_previewed_before_the_scene_is_ready() {
        // 1.2 M points of an annotated PLY (38 B each): three pieces of the streaming
        // reader, so samples come before the end.
        let dir = crate::testing::scratch::dir("loading-preview");
        let n = 1_200_000;
        let positions: Vec<[f32; 3]> = (0..n)
            .map(|i| {
                [
                    (i % 1000) as f32 * 0.01,
                    (i / 1000) as f32 * 0.01,
                    (i % 7) as f32,
                ]
            })
            .collect();
        let cloud = PointCloud {
            origin: nalgebra::Vector3::new(500.0, -20.0, 3.0),
            colors: Some((0..n).map(|i| [(i % 251) as u8, 7, 9]).collect()),
            labels: PointLabels::unlabeled(n),
            positions,
            ..PointCloud::default()
        };
        crate::io::ply::write_point_cloud(
            &dir.join("cloud.ply"),
            &cloud,
            &crate::io::ply::PlyWriteOptions::default(),
        )
        .unwrap();
        std::fs::write(
            dir.join("scene.json"),
            r#"{"format": "ashlar-scene", "version": 1, "cloud": "cloud.ply"}"#,
        )
        .unwrap();

        let (tx, messages) = channel();
        let report = Reporter {
            tx,
            wake: Box::new(|| {}),
        };
        let loaded = load(&OpenRequest::Scene(dir.clone()), &report).unwrap();
        drop(report);
        let read = loaded.scene.cloud.as_ref().unwrap();
        let previews: Vec<Arc<Scene>> = messages
            .try_iter()
            .filter_map(|m| match m {
                LoadMessage::Preview(scene) => Some(scene),
                _ => None,
            })
            .collect();
        assert!(!previews.is_empty(), "no preview before the end");
        let stride = preview_stride(n, PREVIEW_POINTS).unwrap();
        for preview in &previews {
            let sample = preview.cloud.as_ref().unwrap();
            assert!(
                sample.len() < n.div_ceil(stride),
                "a preview of the end is no preview"
            );
            assert_eq!(sample.labels.class.len(), sample.len());
            // The sample is every stride-th point of the file, in world coordinates.
            for k in 0..sample.len() {
                let (sampled, i) = (sample.world_position(k), k * stride);
                let gap = (sampled - read.world_position(i)).amax();
                assert!(gap < 1e-3, "point {i}: {sampled}");
            }
            let colors = sample.colors.as_ref().expect("the file has colours");
            assert!(
                colors
                    .iter()
                    .enumerate()
                    .all(|(k, c)| c[0] == ((k * stride) % 251) as u8)
            );
        }
    }
}
