//! The status bar: the last message, the running task's progress, the segmenter in use.

/// Draws the bar: `message` on the left, `progress` (label, fraction) and `right` on the right.
pub fn ui(ui: &mut egui::Ui, message: &str, progress: Option<(&str, f32)>, right: &str) {
    ui.horizontal(|ui| {
        ui.label(message);
        ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
            ui.label(right);
            if let Some((label, fraction)) = progress {
                ui.add(
                    egui::ProgressBar::new(fraction)
                        .desired_width(180.0)
                        .text(label),
                );
            }
        });
    });
}
