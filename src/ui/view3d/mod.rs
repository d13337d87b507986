//! The 3D view of the cloud (and mesh, and camera frusta).
//!
//! Until the wgpu renderer is wired in, this shows a placeholder; the state the rest of
//! the workspace talks to (hovered point, selected photo, label updates) is final.

use std::ops::Range;

use crate::model::{PointLabels, Scene};

/// What happened in the 3D view this frame.
#[derive(Default)]
pub struct View3dOutput {
    /// A camera frustum was clicked: open that photo.
    pub clicked_camera: Option<usize>,
    /// A 3D lasso finished: the points inside, and whether to clear (else relabel) them.
    pub lasso: Option<(Vec<u32>, bool)>,
}

/// The 3D view's state.
pub struct View3d {
    /// The photo shown beside (its frustum is highlighted).
    pub selected_image: Option<usize>,
    /// The point under the cursor.
    pub hovered_point: Option<u32>,
    /// Whether the pointer is over the view (W A S D then fly).
    pub pointer_inside: bool,
    dirty_labels: Option<Range<usize>>,
}

impl View3d {
    /// A view of `scene` (framing it).
    pub fn new(_scene: &Scene) -> Self {
        Self {
            selected_image: None,
            hovered_point: None,
            pointer_inside: false,
            dirty_labels: None,
        }
    }

    /// Marks point labels in `range` as changed (uploaded before the next frame).
    pub fn labels_changed(&mut self, range: Option<Range<usize>>) {
        let Some(range) = range else {
            return;
        };
        self.dirty_labels = Some(match self.dirty_labels.take() {
            Some(r) => r.start.min(range.start)..r.end.max(range.end),
            None => range,
        });
    }

    /// Frames the whole scene.
    pub fn frame_scene(&mut self) {}

    /// The view's options (point size, EDL, colour mode, frusta).
    pub fn options_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("3D view");
    }

    /// Draws the view.
    pub fn show(
        &mut self,
        ui: &mut egui::Ui,
        _scene: &Scene,
        _labels: &PointLabels,
        highlight: Option<u32>,
    ) -> View3dOutput {
        let (rect, response) =
            ui.allocate_exact_size(ui.available_size(), egui::Sense::click_and_drag());
        response.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Canvas, true, "3D view"));
        self.pointer_inside = response.hovered();
        self.dirty_labels = None;
        ui.painter()
            .rect_filled(rect, 0.0, egui::Color32::from_gray(16));
        ui.painter().text(
            rect.center(),
            egui::Align2::CENTER_CENTER,
            match highlight {
                Some(p) => format!("3D view (renderer not wired yet) — point {p}"),
                None => "3D view (renderer not wired yet)".to_owned(),
            },
            egui::FontId::proportional(15.0),
            egui::Color32::GRAY,
        );
        View3dOutput::default()
    }
}
