//! The desktop app (SPEC §7, feature `app`): egui/eframe on wgpu.
//!
//! Layers: [`app`] is the eframe shell and screen state machine; [`workspace`] lays out
//! one opened scene in parts that own their state and routes input; the state without
//! widgets is plain Rust in [`state`] (document, undo, prompt, project conversion,
//! settings) with unit tests; long work runs in [`jobs`] threads. The 3D view
//! ([`view3d`]) is the only place that joins egui and the renderer.

pub mod app;
pub mod damage_panel;
pub mod frame_log;
mod help;
pub mod image_strip;
pub mod image_view;
pub mod jobs;
pub mod load_preview;
pub mod palette;
pub mod propagate_panel;
pub mod shortcuts;
pub mod start_screen;
pub mod state;
pub mod status_bar;
pub mod tools;
pub mod view3d;
pub mod workspace;

pub use app::{AppOptions, AshlarApp};
pub use jobs::loading::OpenRequest;

/// Opens the app window and runs until it is closed.
pub fn run(options: AppOptions) -> anyhow::Result<()> {
    if !display_available() {
        anyhow::bail!(
            "no display: set DISPLAY or WAYLAND_DISPLAY, or run under a virtual display \
             (`Xvfb :99 & DISPLAY=:99 ashlar …`); without a window use `ashlar demo --headless`, \
             `ashlar propagate` or `ashlar segment`"
        );
    }
    let native = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("Ashlar")
            .with_inner_size([1500.0, 920.0])
            .with_min_inner_size([800.0, 500.0])
            .with_drag_and_drop(true),
        renderer: eframe::Renderer::Wgpu,
        ..eframe::NativeOptions::default()
    };
    eframe::run_native(
        "Ashlar",
        native,
        Box::new(move |cc| Ok(Box::new(AshlarApp::new(cc, options)))),
    )
    .map_err(|e| anyhow::anyhow!("the app window failed: {e}"))
}

/// Whether a window can be opened here: an X11 or Wayland display is set (`ashlar demo`
/// falls back to writing the scene only when there is none).
pub fn display_available() -> bool {
    ["DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET"]
        .iter()
        .any(|var| std::env::var_os(var).is_some())
}
