//! The 3D view of the cloud (and mesh, and camera frusta), drawn by the shared GPU
//! renderer through an egui_wgpu paint callback ([`callback`]). This module is the only
//! place that joins egui and [`crate::render`].
//!
//! Each frame: changed point labels are uploaded (only their index range, so a growing
//! propagation stays smooth), mouse and keys move the camera ([`navigation`]), the pointer
//! is picked through the renderer's id buffer (a point → the crosshair in the photo, a
//! frustum click → open that photo), a Ctrl+drag lasso selects points ([`lasso`]), and the
//! callback is queued with this frame's camera and options.

mod callback;
mod lasso;
mod navigation;
mod options;

use std::ops::Range;
use std::sync::Arc;
use std::sync::mpsc::{Receiver, TryRecvError};

use egui_wgpu::RenderState;
use glam::{DVec3, Vec3, Vec4};
use image::RgbImage;

use crate::io::lod_cache::LodSource;
use crate::model::{LabelSet, PointLabels, Scene};
use crate::render::{
    ColorMode, Marker, Picked, SceneRenderData, UploadedCloud, ViewCamera, ViewOptions,
};
use crate::ui::jobs::cloud_upload::upload_in_background;
use crate::ui::jobs::lod::{LodBuilt, build_in_background};
use crate::util::index_runs::coalesce;
use callback::{SceneCallback, with_renderer};

/// What happened in the 3D view this frame.
#[derive(Default)]
pub struct View3dOutput {
    /// A camera frustum was clicked: open that photo.
    pub clicked_camera: Option<usize>,
    /// A 3D lasso finished: the points inside, and whether to clear (else relabel) them.
    pub lasso: Option<(Vec<u32>, bool)>,
}

/// Unchanged labels between two changed ranges that are uploaded with them rather than
/// split into two writes (8 bytes each: 32 KiB).
const UPLOAD_GAP: usize = 4096;

/// A strip thumbnail as a frustum base's texture.
fn frustum_thumbnail(thumbnail: &RgbImage) -> image::RgbaImage {
    image::DynamicImage::ImageRgb8(thumbnail.clone()).to_rgba8()
}

/// Where the 3D view's level of detail stands.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LodState {
    /// Not started: the cloud fits the point budget, so every point is drawn anyway.
    Unneeded,
    /// The octrees are being read or built; a uniform sample is drawn meanwhile.
    Building,
    /// The renderer draws by the octrees.
    Ready {
        /// From the cache or built.
        source: LodSource,
        /// Seconds it took.
        seconds: f64,
    },
    /// They could not be had (no thread, or they did not fit the upload): a uniform
    /// sample is drawn.
    Failed,
}

/// The 3D view's state.
pub struct View3d {
    /// The photo shown beside (its frustum is highlighted).
    pub selected_image: Option<usize>,
    /// The point under the cursor.
    pub hovered_point: Option<u32>,
    /// Whether the pointer is over the view (W A S D then fly).
    pub pointer_inside: bool,
    /// The camera frustum under the cursor (a click opens its photo).
    pub hovered_camera: Option<usize>,
    gpu: Option<RenderState>,
    origin: DVec3,
    rect: egui::Rect,
    camera: ViewCamera,
    home: ViewCamera,
    diagonal_m: f32,
    options: ViewOptions,
    has_mesh: bool,
    /// Label ranges changed since the last upload.
    dirty_labels: Vec<Range<usize>>,
    lasso: Vec<egui::Pos2>,
    last_pick: Option<(egui::Pos2, ViewCamera)>,
    /// Labels drawn instead of the document's (the damage grades), with their palette.
    class_override: Option<PointLabels>,
    /// The colour mode to go back to when the override ends.
    mode_before_override: Option<ColorMode>,
    /// The photo looked through and the eye it put the camera at: its frustum is hidden
    /// while the camera stays there.
    looking_through: Option<(usize, Vec3)>,
    /// The worker selecting the points of a finished lasso (over the whole cloud).
    lasso_job: Option<Receiver<(Vec<u32>, bool)>>,
    /// The scene drawn (the level of detail's worker reads its cloud).
    scene: Arc<Scene>,
    /// The worker uploading the cloud, until it is done.
    upload_job: Option<Receiver<Option<UploadedCloud>>>,
    lod: LodState,
    lod_job: Option<Receiver<LodBuilt>>,
}

impl View3d {
    /// A view of `scene` framing it; uploads the scene to the GPU renderer of `gpu`
    /// (`None`: the view says that no GPU is available), the cloud on a worker that wakes
    /// `ctx` when it is done. `thumbnails` (the image strip's) texture the frustum bases.
    pub fn new(
        scene: &Arc<Scene>,
        thumbnails: &[Option<RgbImage>],
        gpu: Option<RenderState>,
        ctx: &egui::Context,
    ) -> Self {
        let mut data = SceneRenderData::from_scene(scene, false);
        for (camera, thumbnail) in data.cameras.iter_mut().zip(thumbnails) {
            camera.thumbnail = thumbnail.as_ref().map(frustum_thumbnail);
        }
        let (lo, hi) = data
            .bounds()
            .unwrap_or((Vec3::splat(-1.0), Vec3::splat(1.0)));
        let upload_job = gpu.as_ref().and_then(|gpu| {
            let uploader = with_renderer(gpu, |renderer, device, queue| {
                renderer.set_scene_deferring_cloud(device, queue, &data)
            });
            let wake = ctx.clone();
            upload_in_background(Arc::clone(scene), uploader, data.origin, move || {
                wake.request_repaint();
            })
        });
        let home = ViewCamera::framing(lo, hi);
        let points = scene.cloud.as_ref().map_or(0, |c| c.len());
        Self {
            selected_image: None,
            hovered_point: None,
            pointer_inside: false,
            hovered_camera: None,
            origin: data.origin,
            rect: egui::Rect::NOTHING,
            gpu,
            camera: home.clone(),
            home,
            diagonal_m: (hi - lo).length().max(1e-3),
            // The site's own colours with the labels the user edits tinted over them; eye-dome
            // lighting gives a cloud without normals its shape; a mesh under a cloud would
            // hide its points.
            options: ViewOptions {
                color_mode: ColorMode::Tint,
                edl: scene.cloud.as_ref().is_some_and(|c| c.normals.is_none()),
                show_mesh: scene.cloud.is_none(),
                ..ViewOptions::default()
            },
            has_mesh: scene.mesh.is_some(),
            dirty_labels: std::iter::once(0..points).collect(),
            lasso: Vec::new(),
            last_pick: None,
            class_override: None,
            mode_before_override: None,
            looking_through: None,
            lasso_job: None,
            scene: Arc::clone(scene),
            upload_job,
            lod: LodState::Unneeded,
            lod_job: None,
        }
    }

    /// Takes over the camera of `earlier`, a view of part of the same cloud, when the user
    /// moved it (otherwise this view keeps framing all of its own points). The clip
    /// planes stay this view's: they cover the larger part.
    pub fn follow(&mut self, earlier: &View3d) {
        if earlier.camera == earlier.home {
            return;
        }
        let shift = (earlier.origin - self.origin).as_vec3();
        self.camera.eye = earlier.camera.eye + shift;
        self.camera.target = earlier.camera.target + shift;
        self.camera.up = earlier.camera.up;
    }

    /// Textures camera `camera`'s frustum with the strip's `thumbnail` (made after the view).
    pub fn set_thumbnail(&self, camera: usize, thumbnail: &RgbImage) {
        if let Some(gpu) = &self.gpu {
            let rgba = frustum_thumbnail(thumbnail);
            with_renderer(gpu, |renderer, _, queue| {
                renderer.set_camera_thumbnail(queue, camera, &rgba);
            });
        }
    }

    /// Whether the cloud is on the GPU and its octree, if it needs one, is set (or could not
    /// be had): the view's own work is done.
    pub fn is_ready(&self) -> bool {
        self.upload_job.is_none() && self.lod_job.is_none()
    }

    /// Points of the scene's cloud.
    fn points(&self) -> usize {
        self.scene.cloud.as_ref().map_or(0, |c| c.len())
    }

    /// Whether the cloud is still being uploaded to the GPU.
    pub fn is_uploading(&self) -> bool {
        self.upload_job.is_some()
    }

    /// Takes the workers' results (the uploaded cloud, the octrees) and starts the octrees'
    /// worker when it is needed; called every frame, whether the view is shown or not.
    pub fn poll(&mut self, ctx: &egui::Context) {
        if let Some(gpu) = self.gpu.clone() {
            self.poll_upload(&gpu);
        }
        self.update_lod(ctx);
    }

    /// Hands the cloud to the renderer once its worker has uploaded it; its labels are
    /// then uploaded again (the document's may differ from the file's).
    fn poll_upload(&mut self, gpu: &RenderState) {
        let Some(job) = &self.upload_job else {
            return;
        };
        let cloud = match job.try_recv() {
            Ok(cloud) => cloud,
            Err(TryRecvError::Empty) => return,
            Err(TryRecvError::Disconnected) => None,
        };
        self.upload_job = None;
        with_renderer(gpu, |renderer, _, _| renderer.set_uploaded_cloud(cloud));
        self.labels_changed(Some(0..self.points()));
    }

    /// Starts the octrees' job once the cloud is on the GPU and larger than the point
    /// budget, and hands them to the renderer when they are ready.
    fn update_lod(&mut self, ctx: &egui::Context) {
        let Some(gpu) = self.gpu.clone() else {
            return;
        };
        if self.upload_job.is_some() {
            return;
        }
        if let Some(job) = &self.lod_job {
            self.lod = match job.try_recv() {
                Ok(built) => {
                    let taken = with_renderer(&gpu, |renderer, _, queue| {
                        renderer.set_point_lod(queue, &built.trees)
                    });
                    match taken {
                        Ok(()) => LodState::Ready {
                            source: built.source,
                            seconds: built.seconds,
                        },
                        Err(_) => LodState::Failed,
                    }
                }
                Err(TryRecvError::Empty) => return,
                Err(TryRecvError::Disconnected) => LodState::Failed,
            };
            self.lod_job = None;
            return;
        }
        if self.lod == LodState::Unneeded && self.points() > self.options.point_budget {
            let ranges = with_renderer(&gpu, |renderer, _, _| renderer.point_chunk_ranges());
            let ctx = ctx.clone();
            self.lod_job = build_in_background(Arc::clone(&self.scene), ranges, move || {
                ctx.request_repaint();
            });
            self.lod = if self.lod_job.is_some() {
                LodState::Building
            } else {
                LodState::Failed
            };
        }
    }

    /// Where the level of detail stands.
    pub fn lod_state(&self) -> LodState {
        self.lod
    }

    /// Draws at most `budget` points per frame.
    pub fn set_point_budget(&mut self, budget: usize) {
        self.options.point_budget = budget.max(1);
    }

    /// Draws the points with these classes and `palette` instead of the labels being
    /// edited (the Damage tab's grade colours), or, with `None`, the labels again in the
    /// scene's `scene_palette`. Switches to the class colour mode while an override is set,
    /// and back to the mode before it when it ends.
    pub fn set_class_override(
        &mut self,
        classes: Option<Vec<u16>>,
        palette: &LabelSet,
        scene_palette: &LabelSet,
    ) {
        let points = match (&classes, &self.class_override) {
            (Some(c), _) => c.len(),
            (None, Some(old)) => old.class.len(),
            (None, None) => return,
        };
        self.class_override = classes.map(|class| PointLabels {
            class,
            ..PointLabels::unlabeled(points)
        });
        if self.class_override.is_some() {
            self.mode_before_override
                .get_or_insert(self.options.color_mode);
            self.options.color_mode = ColorMode::Class;
        } else if let Some(mode) = self.mode_before_override.take() {
            self.options.color_mode = mode;
        }
        if let Some(gpu) = &self.gpu {
            let shown = if self.class_override.is_some() {
                palette
            } else {
                scene_palette
            };
            with_renderer(gpu, |renderer, _, queue| renderer.set_palette(queue, shown));
        }
        self.labels_changed(Some(0..points));
    }

    /// World-space markers drawn over the scene (the Damage tab's ghosts and selection).
    pub fn set_markers(&mut self, markers: Vec<Marker>) {
        self.options.markers = markers;
    }

    /// Moves the camera to look at the world box `lo..hi` from the current direction, at a
    /// distance that frames it.
    pub fn fly_to(&mut self, lo: DVec3, hi: DVec3) {
        let centre = (0.5 * (lo + hi) - self.origin).as_vec3();
        let radius = (0.5 * (hi - lo).length()).max(1e-3) as f32;
        let direction = (self.camera.eye - self.camera.target).normalize_or(Vec3::Z);
        let distance = 2.5 * radius / (0.5 * self.camera.fov_y_rad).tan().max(0.05);
        self.camera.target = centre;
        self.camera.eye = centre + direction * distance;
        self.camera.near = (0.01 * distance).max(1e-4);
        self.camera.far = self.camera.far.max(distance * 20.0);
    }

    /// The point the camera looks at, world coordinates.
    pub fn camera_target(&self) -> DVec3 {
        self.origin + self.camera.target.as_dvec3()
    }

    /// The world position of a scene-origin-relative render position.
    pub fn render_origin(&self) -> DVec3 {
        self.origin
    }

    /// Marks point labels in `range` as changed (uploaded before the next frame).
    pub fn labels_changed(&mut self, range: Option<Range<usize>>) {
        self.dirty_labels.extend(range);
    }

    /// Marks the point labels in `ranges` as changed: only they are uploaded (a growth
    /// wave's scattered points, not the span between them).
    pub fn labels_changed_in(&mut self, ranges: Vec<Range<usize>>) {
        self.dirty_labels.extend(ranges);
    }

    /// Frames the whole scene.
    pub fn frame_scene(&mut self) {
        self.camera = self.home.clone();
    }

    /// Looks through the camera of `image` of `scene` (orbiting about the scene's centre
    /// seen along it).
    pub fn look_through(&mut self, scene: &Scene, image: usize) {
        if let Some(photo) = scene.images.get(image) {
            self.camera = ViewCamera::through_photo(
                &photo.camera,
                self.origin,
                self.home.target,
                0.5 * self.diagonal_m,
            );
            self.looking_through = Some((image, self.camera.eye));
        }
    }

    /// The view's options (point size, EDL, colour mode, frusta); "Look through photo"
    /// looks through `current`'s camera.
    pub fn options_ui(&mut self, ui: &mut egui::Ui, scene: &Scene, current: usize) {
        let points = self.points();
        match options::ui(ui, &mut self.options, self.has_mesh, points, self.lod) {
            Some(options::ViewRequest::FrameScene) => self.frame_scene(),
            Some(options::ViewRequest::LookThroughPhoto) => self.look_through(scene, current),
            None => {}
        }
    }

    /// Draws the view of `scene` with `labels`; `highlight` is the point under the cursor
    /// in the photo, drawn enlarged.
    pub fn show(
        &mut self,
        ui: &mut egui::Ui,
        scene: &Scene,
        labels: &PointLabels,
        highlight: Option<u32>,
    ) -> View3dOutput {
        let (rect, response) =
            ui.allocate_exact_size(ui.available_size(), egui::Sense::click_and_drag());
        response.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Canvas, true, "3D view"));
        self.pointer_inside = response.hovered();
        self.rect = rect;
        let Some(gpu) = self.gpu.clone() else {
            self.no_gpu(ui, rect);
            return View3dOutput::default();
        };

        if !self.dirty_labels.is_empty() {
            let dirty = coalesce(std::mem::take(&mut self.dirty_labels), UPLOAD_GAP);
            let shown = self.class_override.as_ref().unwrap_or(labels);
            with_renderer(&gpu, |renderer, _, queue| {
                for range in dirty {
                    renderer.update_point_labels(queue, shown, range);
                }
            });
        }
        navigation::navigate(ui, &response, &mut self.camera, self.diagonal_m);
        let ppp = ui.pixels_per_point();
        let size_px = [
            (rect.width() * ppp).round().max(1.0) as u32,
            (rect.height() * ppp).round().max(1.0) as u32,
        ];
        if self.lasso_job.is_none() {
            self.lasso_gesture(ui, &response, scene, size_px);
        }
        let mut out = View3dOutput {
            lasso: self.poll_lasso(),
            clicked_camera: None,
        };
        let to_px = |p: egui::Pos2| {
            let v = (p - rect.min) * ppp;
            [v.x.max(0.0) as u32, v.y.max(0.0) as u32]
        };
        if response.clicked()
            && let Some(pos) = response.interact_pointer_pos()
            && let Some(Picked::Camera(k)) = self.pick(&gpu, to_px(pos))
        {
            out.clicked_camera = Some(k);
        }
        self.hover(&gpu, &response, to_px);
        self.options.highlight_point = highlight.or(self.hovered_point);
        self.options.selected_image = self.selected_image;
        let eye = self.camera.eye;
        self.options.hidden_camera = self
            .looking_through
            .filter(|(_, at)| at.distance(eye) <= 1e-6 * self.diagonal_m)
            .map(|(image, _)| image);
        ui.painter().add(egui_wgpu::Callback::new_paint_callback(
            rect,
            SceneCallback {
                camera: self.camera.clone(),
                options: self.options.clone(),
                size_px,
            },
        ));
        self.decorate(ui, rect, scene);
        out
    }

    /// Where the world point `world` appears in the view (screen points), if it lies
    /// between the clip planes; for tests and overlays.
    pub fn screen_pos(&self, world: DVec3) -> Option<egui::Pos2> {
        let rect = self.rect;
        if !rect.is_positive() {
            return None;
        }
        let p = (world - self.origin).as_vec3();
        let clip_from_world =
            self.camera.clip_from_view(rect.aspect_ratio()) * self.camera.view_from_world();
        let clip = clip_from_world * Vec4::new(p.x, p.y, p.z, 1.0);
        let ndc = clip.truncate() / clip.w;
        if clip.w <= 0.0 || !(0.0..=1.0).contains(&ndc.z) {
            return None;
        }
        let (x, y) = (ndc.x, ndc.y);
        Some(
            rect.min
                + egui::vec2(
                    0.5 * (x + 1.0) * rect.width(),
                    0.5 * (1.0 - y) * rect.height(),
                ),
        )
    }

    /// What is under viewport pixel `px` in the last drawn frame.
    fn pick(&self, gpu: &RenderState, px: [u32; 2]) -> Option<Picked> {
        with_renderer(gpu, |renderer, device, queue| {
            renderer.pick(device, queue, px)
        })
    }

    /// Picks the point under a resting pointer (once per pointer position and camera, as
    /// each pick waits for the GPU).
    fn hover(
        &mut self,
        gpu: &RenderState,
        response: &egui::Response,
        to_px: impl Fn(egui::Pos2) -> [u32; 2],
    ) {
        let Some(pos) = response.hover_pos().filter(|_| !response.dragged()) else {
            self.hovered_point = None;
            self.hovered_camera = None;
            self.last_pick = None;
            return;
        };
        if self
            .last_pick
            .as_ref()
            .is_some_and(|(at, cam)| *at == pos && *cam == self.camera)
        {
            return;
        }
        let picked = self.pick(gpu, to_px(pos));
        self.hovered_point = match picked {
            Some(Picked::Point(i)) => Some(i),
            _ => None,
        };
        self.hovered_camera = match picked {
            Some(Picked::Camera(k)) => Some(k),
            _ => None,
        };
        self.last_pick = Some((pos, self.camera.clone()));
    }

    /// Ctrl+drag draws a lasso; on release a worker selects the points inside over the
    /// whole cloud ([`View3d::poll_lasso`] hands them over with whether to clear them, Shift
    /// held, instead of relabelling).
    fn lasso_gesture(
        &mut self,
        ui: &egui::Ui,
        response: &egui::Response,
        scene: &Scene,
        size_px: [u32; 2],
    ) {
        let modifiers = ui.input(|i| i.modifiers);
        if response.dragged_by(egui::PointerButton::Primary) && modifiers.command {
            if let Some(pos) = response.interact_pointer_pos()
                && self
                    .lasso
                    .last()
                    .is_none_or(|last| last.distance(pos) > 2.0)
            {
                self.lasso.push(pos);
            }
            return;
        }
        if !response.drag_stopped() || self.lasso.is_empty() {
            self.lasso.clear();
            return;
        }
        let ppp = ui.pixels_per_point();
        let polygon: Vec<[f64; 2]> = self
            .lasso
            .drain(..)
            .map(|p| {
                let v = (p - response.rect.min) * ppp;
                [f64::from(v.x), f64::from(v.y)]
            })
            .collect();
        if scene.cloud.is_none() {
            return;
        }
        let aspect = size_px[0] as f32 / size_px[1] as f32;
        let clip_from_world = self.camera.clip_from_view(aspect) * self.camera.view_from_world();
        let (tx, rx) = std::sync::mpsc::channel();
        let (scene, clear, wake) = (Arc::clone(&self.scene), modifiers.shift, ui.ctx().clone());
        let spawned = std::thread::Builder::new()
            .name("ashlar-lasso".into())
            .spawn(move || {
                if let Some(cloud) = &scene.cloud {
                    let inside = lasso::points_in_lasso(
                        &cloud.positions,
                        clip_from_world,
                        size_px,
                        &polygon,
                    );
                    let _ = tx.send((inside, clear));
                }
                wake.request_repaint();
            });
        self.lasso_job = spawned.ok().map(|_| rx);
    }

    /// The points of the lasso whose worker has finished, and whether to clear them.
    fn poll_lasso(&mut self) -> Option<(Vec<u32>, bool)> {
        let job = self.lasso_job.as_ref()?;
        let result = match job.try_recv() {
            Ok(result) => Some(result),
            Err(TryRecvError::Empty) => return None,
            Err(TryRecvError::Disconnected) => None,
        };
        self.lasso_job = None;
        result
    }

    /// Whether a lasso's points are still being selected.
    pub fn is_selecting(&self) -> bool {
        self.lasso_job.is_some()
    }

    /// The lasso in progress, the name of the hovered camera and a one-line hint on the
    /// controls.
    fn decorate(&self, ui: &egui::Ui, rect: egui::Rect, scene: &Scene) {
        let painter = ui.painter_at(rect);
        if let Some(image) = self.hovered_camera.and_then(|k| scene.images.get(k))
            && let Some(pos) = ui.ctx().pointer_hover_pos()
        {
            painter.text(
                pos + egui::vec2(12.0, -4.0),
                egui::Align2::LEFT_BOTTOM,
                format!("{} — click to open", image.name),
                egui::FontId::proportional(13.0),
                egui::Color32::from_rgb(255, 220, 60),
            );
        }
        if self.lasso.len() > 1 {
            let mut line = self.lasso.clone();
            line.push(self.lasso[0]);
            painter.add(egui::Shape::line(
                line,
                egui::Stroke::new(1.5, egui::Color32::from_rgb(255, 220, 60)),
            ));
        }
        if self.lasso_job.is_some() {
            painter.text(
                rect.center_top() + egui::vec2(0.0, 12.0),
                egui::Align2::CENTER_TOP,
                "selecting the points inside the lasso…",
                egui::FontId::proportional(13.0),
                egui::Color32::from_rgb(255, 220, 60),
            );
        }
        if self.upload_job.is_some() {
            painter.text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                format!("uploading {} points to the GPU…", self.points()),
                egui::FontId::proportional(15.0),
                egui::Color32::GRAY,
            );
        }
        painter.text(
            rect.left_bottom() + egui::vec2(6.0, -6.0),
            egui::Align2::LEFT_BOTTOM,
            "drag orbit · right drag pan · wheel zoom · W A S D fly · Ctrl+drag lasso",
            egui::FontId::proportional(11.0),
            egui::Color32::from_gray(170),
        );
    }

    fn no_gpu(&self, ui: &egui::Ui, rect: egui::Rect) {
        ui.painter()
            .rect_filled(rect, 0.0, egui::Color32::from_gray(16));
        ui.painter().text(
            rect.center(),
            egui::Align2::CENTER_CENTER,
            "no GPU renderer: run the app with the wgpu backend",
            egui::FontId::proportional(15.0),
            egui::Color32::GRAY,
        );
    }
}
