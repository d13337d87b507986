//! The loading screen's picture of a cloud still being read: the loader's samples of the
//! points read so far ([`crate::ui::jobs::loading::LoadMessage::Preview`]) in a 3D view,
//! so a 50 M-point LAZ shows its site within seconds instead of after its whole read.

use std::sync::Arc;
use std::time::{Duration, Instant};

use egui_wgpu::RenderState;

use crate::model::{PointLabels, Scene};
use crate::ui::view3d::View3d;

/// How long a sample stays on screen before a newer one replaces it. A new sample blanks
/// the view while it is uploaded (the renderer holds one scene), so samples are taken in
/// seldom: the picture shows the site's shape, not every point read.
const HOLD: Duration = Duration::from_secs(3);

/// The sample on screen, and the next one waiting for it to be uploaded.
pub struct LoadPreview {
    scene: Arc<Scene>,
    labels: PointLabels,
    view: View3d,
    /// When the sample on screen was first drawn (`None` while it is uploaded).
    drawn_since: Option<Instant>,
    /// A newer sample, shown once the one on screen has been drawn for [`HOLD`]:
    /// replacing a view whose upload is still running would restart the upload with every
    /// sample, and nothing would ever be drawn.
    next: Option<Arc<Scene>>,
}

impl LoadPreview {
    /// A preview of the sample `scene`, uploaded through `gpu`.
    pub fn new(scene: Arc<Scene>, gpu: Option<RenderState>, ctx: &egui::Context) -> Self {
        let view = View3d::new(&scene, &[], gpu, ctx);
        Self {
            labels: unlabeled(&scene),
            scene,
            view,
            drawn_since: None,
            next: None,
        }
    }

    /// Takes a newer sample, shown as soon as the current one is drawn.
    pub fn offer(&mut self, scene: Arc<Scene>) {
        self.next = Some(scene);
    }

    /// Points of the sample on the GPU (`None` while the first is being uploaded).
    pub fn points_drawn(&self) -> Option<usize> {
        (!self.view.is_uploading()).then_some(self.labels.class.len())
    }

    /// Draws the screen: the read's progress above the 3D view of the sample.
    pub fn ui(&mut self, ui: &mut egui::Ui, stage: &str, fraction: f32, gpu: Option<RenderState>) {
        let ctx = ui.ctx().clone();
        self.view.poll(&ctx);
        if !self.view.is_uploading() && self.drawn_since.is_none() {
            self.drawn_since = Some(Instant::now());
        }
        let held = self.drawn_since.is_some_and(|at| at.elapsed() >= HOLD);
        if held && let Some(scene) = self.next.take() {
            let mut view = View3d::new(&scene, &[], gpu, &ctx);
            view.follow(&self.view);
            self.labels = unlabeled(&scene);
            self.scene = scene;
            self.view = view;
            self.drawn_since = None;
        }
        if let (Some(at), Some(_)) = (self.drawn_since, &self.next) {
            ctx.request_repaint_after(HOLD.saturating_sub(at.elapsed()));
        }
        // No spinner: on a CPU renderer every repaint of the view takes time from the read,
        // and the progress bar moves with each message of the loader anyway.
        egui::Panel::top("opening").show(ui, |ui| {
            ui.add(egui::ProgressBar::new(fraction).text(stage));
            ui.label(format!(
                "A sample of the points read so far ({} points), drawn while the rest is read.",
                self.labels.class.len()
            ));
        });
        egui::CentralPanel::default().show(ui, |ui| {
            self.view.show(ui, &self.scene, &self.labels, None);
        });
    }
}

fn unlabeled(scene: &Scene) -> PointLabels {
    PointLabels::unlabeled(scene.cloud.as_ref().map_or(0, |c| c.len()))
}
