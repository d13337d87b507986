//! The F1 / ? overlay listing every shortcut from [`super::shortcuts::SHORTCUTS`].

use super::shortcuts::{SHORTCUTS, describe_keys};

/// Draws the overlay window while `open`.
pub fn ui(ctx: &egui::Context, open: &mut bool) {
    egui::Window::new("Keyboard shortcuts")
        .open(open)
        .collapsible(false)
        .resizable(false)
        .anchor(egui::Align2::CENTER_CENTER, egui::Vec2::ZERO)
        .show(ctx, |ui| {
            egui::Grid::new("shortcuts").striped(true).show(ui, |ui| {
                for row in SHORTCUTS {
                    ui.monospace(describe_keys(ctx, row));
                    ui.label(row.help);
                    ui.end_row();
                }
                ui.monospace("1 … 9");
                ui.label("pick a class");
                ui.end_row();
                ui.monospace("left / right click");
                ui.label("Points tool: object / background");
                ui.end_row();
                ui.monospace("wheel, middle drag");
                ui.label("zoom, pan (photo and 3D view)");
                ui.end_row();
                ui.monospace("3D: left / right drag, W A S D");
                ui.label("orbit / pan, fly");
                ui.end_row();
                ui.monospace("3D: hover, click a camera");
                ui.label("crosshair at the point's pixel in the photo / open that photo");
                ui.end_row();
                ui.monospace("3D: Ctrl+drag, Ctrl+Shift+drag");
                ui.label("lasso: relabel points as the class / clear them");
                ui.end_row();
            });
        });
}
