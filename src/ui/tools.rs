//! The image tools and their settings, and the panel that picks them.

use super::shortcuts::Action;

/// What a drag or click on the photo does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tool {
    /// SAM-style point prompts.
    Points,
    /// SAM-style box prompt.
    Box,
    /// Paint into the mask.
    Brush,
    /// Paint out of the mask.
    Eraser,
    /// Polygon lasso.
    Lasso,
    /// Pan and zoom only.
    Pan,
}

impl Tool {
    /// All tools in panel order.
    pub const ALL: [Tool; 6] = [
        Tool::Points,
        Tool::Box,
        Tool::Brush,
        Tool::Eraser,
        Tool::Lasso,
        Tool::Pan,
    ];

    /// Button label.
    pub fn label(self) -> &'static str {
        match self {
            Self::Points => "Points",
            Self::Box => "Box",
            Self::Brush => "Brush",
            Self::Eraser => "Eraser",
            Self::Lasso => "Lasso",
            Self::Pan => "Pan",
        }
    }

    /// The shortcut action selecting it.
    pub fn action(self) -> Action {
        match self {
            Self::Points => Action::ToolPoints,
            Self::Box => Action::ToolBox,
            Self::Brush => Action::ToolBrush,
            Self::Eraser => Action::ToolEraser,
            Self::Lasso => Action::ToolLasso,
            Self::Pan => Action::ToolPan,
        }
    }

    /// The tool a shortcut action selects, if it selects one.
    pub fn from_action(action: Action) -> Option<Self> {
        Self::ALL.into_iter().find(|t| t.action() == action)
    }
}

/// Tool settings shared by the image view and the panel.
#[derive(Clone, Debug, PartialEq)]
pub struct ToolSettings {
    /// The active tool.
    pub tool: Tool,
    /// Brush radius in image pixels.
    pub brush_radius_px: f32,
    /// Opacity of committed labels.
    pub opacity: f32,
    /// Draw committed labels.
    pub show_masks: bool,
    /// Draw the projected cloud points.
    pub show_points: bool,
}

impl Default for ToolSettings {
    fn default() -> Self {
        Self {
            tool: Tool::Points,
            brush_radius_px: 12.0,
            opacity: 0.45,
            show_masks: true,
            show_points: false,
        }
    }
}

impl ToolSettings {
    /// Brush size steps of `[` and `]`: ×/÷ 1.25, within 1..=400 px.
    pub fn resize_brush(&mut self, larger: bool) {
        let f = if larger { 1.25 } else { 0.8 };
        self.brush_radius_px = (self.brush_radius_px * f).clamp(1.0, 400.0);
    }

    /// The tool buttons and settings.
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("Tools");
        ui.horizontal_wrapped(|ui| {
            for tool in Tool::ALL {
                ui.selectable_value(&mut self.tool, tool, tool.label());
            }
        });
        ui.add(
            egui::Slider::new(&mut self.brush_radius_px, 1.0..=400.0)
                .logarithmic(true)
                .text("brush radius (px)"),
        );
        ui.add(egui::Slider::new(&mut self.opacity, 0.0..=1.0).text("label opacity"));
        ui.checkbox(&mut self.show_masks, "show labels (M)");
        ui.checkbox(&mut self.show_points, "show cloud points (O)");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn brush_size_steps_are_bounded_and_tools_map_to_actions() {
        let mut s = ToolSettings::default();
        s.resize_brush(true);
        assert_eq!(s.brush_radius_px, 15.0);
        for _ in 0..100 {
            s.resize_brush(false);
        }
        assert_eq!(s.brush_radius_px, 1.0);
        for t in Tool::ALL {
            assert_eq!(Tool::from_action(t.action()), Some(t));
        }
        assert_eq!(Tool::from_action(Action::Undo), None);
    }
}
