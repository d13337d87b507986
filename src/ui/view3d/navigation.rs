//! Mouse and keyboard → the 3D camera: left drag orbits, right or middle drag pans, the
//! wheel zooms towards the target, W A S D (plus Q / E down / up) fly while the pointer is
//! over the view. Ctrl+drag is left to the lasso.

use crate::render::ViewCamera;

/// Radians of orbit per dragged point.
const ORBIT_RAD_PER_POINT: f32 = 0.008;
/// Zoom factor per scrolled point (`exp(−k · dy)`).
const ZOOM_PER_POINT: f32 = 0.0025;
/// Flying speed, in scene diagonals per second.
const FLY_DIAGONALS_PER_SEC: f32 = 0.25;

/// Applies this frame's drags, scrolling and fly keys to `camera`; returns whether the
/// camera moved. `diagonal_m` scales the flying speed to the scene.
pub fn navigate(
    ui: &egui::Ui,
    response: &egui::Response,
    camera: &mut ViewCamera,
    diagonal_m: f32,
) -> bool {
    let before = camera.clone();
    let lasso = ui.input(|i| i.modifiers.command);
    let delta = response.drag_delta();
    if response.dragged_by(egui::PointerButton::Primary) && !lasso {
        camera.orbit(
            -delta.x * ORBIT_RAD_PER_POINT,
            -delta.y * ORBIT_RAD_PER_POINT,
        );
    }
    if response.dragged_by(egui::PointerButton::Secondary)
        || response.dragged_by(egui::PointerButton::Middle)
    {
        camera.pan(delta.x, delta.y, response.rect.height());
    }
    if response.hovered() {
        let (scroll, zoom) = ui.input(|i| (i.smooth_scroll_delta.y, i.zoom_delta()));
        if scroll != 0.0 {
            camera.zoom((-scroll * ZOOM_PER_POINT).exp());
        }
        if zoom != 1.0 {
            camera.zoom(1.0 / zoom);
        }
        let (forward, right, dt) = ui.input(|i| {
            let axis = |plus: egui::Key, minus: egui::Key| {
                f32::from(u8::from(i.key_down(plus))) - f32::from(u8::from(i.key_down(minus)))
            };
            (
                axis(egui::Key::W, egui::Key::S),
                axis(egui::Key::D, egui::Key::A),
                i.stable_dt.min(0.1),
            )
        });
        if (forward, right) != (0.0, 0.0) && !ui.ctx().egui_wants_keyboard_input() {
            let step = FLY_DIAGONALS_PER_SEC * diagonal_m * dt;
            camera.fly(forward * step, right * step, 0.0);
            ui.ctx().request_repaint();
        }
    }
    *camera != before
}
