//! The start screen: open a scene or project (dialog, drag & drop, recent list) or the demo.

use std::path::PathBuf;

/// What the user chose.
#[derive(Clone, Debug, PartialEq)]
pub enum StartChoice {
    /// Open this folder.
    Open(PathBuf),
    /// Ask for a folder with the native dialog.
    Browse,
    /// Open the built-in demo scene.
    Demo,
    /// Recover the n-th autosave a crashed session left.
    Recover(usize),
}

/// One line about an autosave left behind ("project X, autosaved 3 min ago").
pub fn describe_autosave(autosave: &crate::io::project::RecoverableAutosave) -> String {
    let ago = autosave
        .saved_at
        .elapsed()
        .map_or("recently".to_owned(), |d| {
            format!("{} min ago", d.as_secs() / 60)
        });
    match &autosave.project_hint {
        Some(p) => format!("{} (autosaved {ago})", p.display()),
        None => format!("an unsaved project (autosaved {ago})"),
    }
}

/// Draws the start screen: `recoverable` describes autosaves of crashed sessions,
/// `error` is the last failure to show.
pub fn ui(
    ui: &mut egui::Ui,
    recent: &[PathBuf],
    recoverable: &[String],
    error: Option<&str>,
) -> Option<StartChoice> {
    let mut choice = None;
    ui.vertical_centered(|ui| {
        ui.add_space(ui.available_height() * 0.12);
        ui.heading(egui::RichText::new("Ashlar").size(34.0));
        ui.label("Annotate photos, watch the labels spread through the point cloud.");
        ui.add_space(24.0);
        if ui
            .add(egui::Button::new(
                egui::RichText::new("Open the demo scene").size(18.0),
            ))
            .clicked()
        {
            choice = Some(StartChoice::Demo);
        }
        ui.add_space(8.0);
        if ui
            .button("Open a scene or project folder… (Ctrl+O)")
            .clicked()
        {
            choice = Some(StartChoice::Browse);
        }
        ui.label(
            egui::RichText::new("or drop a scene folder, scene.json or project folder here").weak(),
        );
        if !recoverable.is_empty() {
            ui.add_space(16.0);
            ui.strong("Ashlar did not close properly last time. Recover the unsaved work?");
            for (k, line) in recoverable.iter().enumerate() {
                if ui.button(format!("Recover {line}")).clicked() {
                    choice = Some(StartChoice::Recover(k));
                }
            }
        }
        if let Some(error) = error {
            ui.add_space(12.0);
            ui.colored_label(egui::Color32::from_rgb(255, 120, 100), error);
        }
        if !recent.is_empty() {
            ui.add_space(24.0);
            ui.strong("Recent");
            for path in recent {
                if ui.link(path.display().to_string()).clicked() {
                    choice = Some(StartChoice::Open(path.clone()));
                }
            }
        }
    });
    choice
}
