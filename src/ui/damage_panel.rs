//! The Damage tab (SPEC §7, the inspector's workflow): thresholds and axes, the run button,
//! the grade statistics (seed 000 Table 4), a reference picker per shape class, the sortable
//! object table in grade colours, and the exports. It only draws and reports what the user
//! asked for; the workspace runs the job, flies the 3D view and writes the files.

use std::collections::BTreeMap;

use crate::algo::damage::grades::{
    Grade, GradeParams, ReferenceSource, ShapeReference, grade_color,
};
use crate::algo::damage::shapes::ShapeParams;
use crate::algo::damage::{DamageParams, DamageRow, ObjectStatus};

use super::jobs::damage::{DamageJob, DamageRun};

/// Which way is up for the review.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum UpChoice {
    /// Detected from the objects.
    #[default]
    Detect,
    /// +x.
    X,
    /// +y.
    Y,
    /// +z.
    Z,
}

impl UpChoice {
    const ALL: [Self; 4] = [Self::Detect, Self::X, Self::Y, Self::Z];

    fn label(self) -> &'static str {
        match self {
            Self::Detect => "detect",
            Self::X => "+x",
            Self::Y => "+y",
            Self::Z => "+z",
        }
    }

    fn vector(self) -> Option<nalgebra::Vector3<f64>> {
        match self {
            Self::Detect => None,
            Self::X => Some(nalgebra::Vector3::x()),
            Self::Y => Some(nalgebra::Vector3::y()),
            Self::Z => Some(nalgebra::Vector3::z()),
        }
    }
}

/// Scene units the panel offers, with metres per unit.
const UNITS: [(&str, f64); 4] = [("m", 1.0), ("dm", 0.1), ("cm", 0.01), ("mm", 0.001)];

/// A column of the object table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Column {
    /// Object id.
    Id,
    /// Shape class.
    Shape,
    /// Present or missing.
    Status,
    /// Volume.
    Volume,
    /// Volume reduction.
    Reduction,
    /// Grade.
    Grade,
}

/// What a damage export writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DamageExport {
    /// The SPEC §8 table.
    Csv,
    /// The whole report as JSON.
    Json,
    /// The HTML inspection report.
    Report,
}

/// What the user asked for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DamageAction {
    /// Run (or re-run) the review.
    Run,
    /// Fly to this object and highlight it.
    Select(u32),
    /// Write this export.
    Export(DamageExport),
}

/// The tab's state.
pub struct DamagePanel {
    /// Moderate from, severe above (percent).
    pub thresholds: [f64; 2],
    /// Fewest objects of a shape class.
    pub min_class_size: usize,
    /// Up axis.
    pub up: UpChoice,
    /// Index into the offered units.
    pub unit: usize,
    /// References chosen per shape class (absent: automatic).
    pub references: BTreeMap<String, u32>,
    /// Colour the 3D view by grade.
    pub color_by_grade: bool,
    /// The running review.
    pub job: Option<DamageJob>,
    /// The last finished review.
    pub result: Option<DamageRun>,
    /// The labels changed since the last review.
    pub stale: bool,
    /// Whether the labels carry instances (`None`: not looked at since they changed).
    pub has_objects: Option<bool>,
    /// The last failure.
    pub error: Option<String>,
    /// The object the view flew to.
    pub selected: Option<u32>,
    /// Table order: column and ascending.
    pub sort: (Column, bool),
}

impl Default for DamagePanel {
    fn default() -> Self {
        let grades = GradeParams::default();
        Self {
            thresholds: [grades.moderate_from_pct, grades.severe_above_pct],
            min_class_size: ShapeParams::default().min_class_size,
            up: UpChoice::Detect,
            unit: 0,
            references: BTreeMap::new(),
            color_by_grade: true,
            job: None,
            result: None,
            stale: false,
            has_objects: None,
            error: None,
            selected: None,
            sort: (Column::Id, true),
        }
    }
}

/// The egui colour of a grade (ungraded: blue-grey).
pub fn grade_color32(grade: Option<Grade>) -> egui::Color32 {
    let [r, g, b] = grade_color(grade);
    egui::Color32::from_rgb(r, g, b)
}

impl DamagePanel {
    /// The review's parameters from the panel's settings.
    pub fn params(&self) -> DamageParams {
        DamageParams {
            up: self.up.vector(),
            scene_unit_m: UNITS[self.unit.min(UNITS.len() - 1)].1,
            shapes: ShapeParams {
                min_class_size: self.min_class_size.max(1),
                ..ShapeParams::default()
            },
            grades: GradeParams {
                moderate_from_pct: self.thresholds[0],
                severe_above_pct: self.thresholds[1].max(self.thresholds[0]),
                references: self
                    .references
                    .iter()
                    .map(|(shape, &id)| ShapeReference {
                        shape: shape.clone(),
                        object_ids: vec![id],
                    })
                    .collect(),
            },
            ..DamageParams::default()
        }
    }

    /// Draws the tab; `can_run` when the cloud carries instance labels.
    pub fn ui(&mut self, ui: &mut egui::Ui, can_run: bool) -> Option<DamageAction> {
        let mut action = None;
        ui.heading("Damage review");
        ui.label("Volumes, grades and missing objects from the cloud's instance labels.");
        let before = (self.thresholds, self.min_class_size, self.up, self.unit);
        ui.add_enabled_ui(self.job.is_none(), |ui| {
            egui::Grid::new("damage_settings").show(ui, |ui| {
                ui.label("moderate from");
                ui.add(
                    egui::DragValue::new(&mut self.thresholds[0])
                        .range(0.0..=100.0)
                        .suffix(" %"),
                );
                ui.end_row();
                ui.label("severe above");
                ui.add(
                    egui::DragValue::new(&mut self.thresholds[1])
                        .range(0.0..=100.0)
                        .suffix(" %"),
                );
                ui.end_row();
                ui.label("min. class size");
                ui.add(egui::DragValue::new(&mut self.min_class_size).range(1..=50));
                ui.end_row();
                ui.label("up axis");
                egui::ComboBox::from_id_salt("damage_up")
                    .selected_text(self.up.label())
                    .show_ui(ui, |ui| {
                        for choice in UpChoice::ALL {
                            ui.selectable_value(&mut self.up, choice, choice.label());
                        }
                    });
                ui.end_row();
                ui.label("scene unit");
                egui::ComboBox::from_id_salt("damage_unit")
                    .selected_text(UNITS[self.unit].0)
                    .show_ui(ui, |ui| {
                        for (i, (name, _)) in UNITS.iter().enumerate() {
                            ui.selectable_value(&mut self.unit, i, *name);
                        }
                    });
                ui.end_row();
            });
        });
        if before != (self.thresholds, self.min_class_size, self.up, self.unit)
            && self.result.is_some()
        {
            self.stale = true;
        }
        ui.horizontal(|ui| match &self.job {
            None => {
                let label = if self.result.is_some() {
                    "Re-run damage review"
                } else {
                    "Run damage review"
                };
                if ui
                    .add_enabled(can_run, egui::Button::new(label))
                    .on_disabled_hover_text("label objects (e.g. merlons) and propagate first")
                    .clicked()
                {
                    action = Some(DamageAction::Run);
                }
            }
            Some(job) => {
                ui.spinner();
                ui.label(format!(
                    "{}… {:.0} s",
                    job.stage(),
                    job.started.elapsed().as_secs_f64()
                ));
            }
        });
        if let Some(error) = &self.error {
            ui.colored_label(egui::Color32::from_rgb(255, 120, 100), error);
        }
        if self.result.is_none() {
            return action;
        }
        if self.stale {
            ui.colored_label(
                egui::Color32::from_rgb(240, 190, 80),
                "labels or settings changed since this review: re-run it",
            );
        }
        ui.checkbox(&mut self.color_by_grade, "Colour the 3D view by grade");
        self.statistics_ui(ui);
        if let Some(a) = self.references_ui(ui) {
            action = Some(a);
        }
        ui.horizontal_wrapped(|ui| {
            for (kind, label) in [
                (DamageExport::Csv, "Export CSV…"),
                (DamageExport::Json, "Export JSON…"),
                (DamageExport::Report, "Export report…"),
            ] {
                if ui.button(label).clicked() {
                    action = Some(DamageAction::Export(kind));
                }
            }
        });
        if let Some(a) = self.table_ui(ui) {
            action = Some(a);
        }
        action
    }

    fn statistics_ui(&self, ui: &mut egui::Ui) {
        let Some(run) = &self.result else { return };
        let stats = &run.report.statistics;
        egui::Grid::new("damage_grades")
            .striped(true)
            .show(ui, |ui| {
                ui.strong("grade");
                ui.strong("objects");
                ui.strong("%");
                ui.end_row();
                for row in &stats.rows {
                    ui.colored_label(grade_color32(Some(row.grade)), row.grade.as_str());
                    ui.label(row.count.to_string());
                    ui.label(format!("{:.1}", row.percent));
                    ui.end_row();
                }
                if stats.ungraded > 0 {
                    ui.colored_label(grade_color32(None), "ungraded");
                    ui.label(stats.ungraded.to_string());
                    ui.end_row();
                }
            });
        for note in &run.report.notes {
            ui.small(note);
        }
    }

    /// One combo box per shape class: automatic, or one of its present members.
    fn references_ui(&mut self, ui: &mut egui::Ui) -> Option<DamageAction> {
        let run = self.result.as_ref()?;
        let mut action = None;
        let mut changed: Option<(String, Option<u32>)> = None;
        ui.label("Reference per shape class");
        for reference in &run.report.references {
            let shape = &reference.shape;
            let current = match &reference.source {
                ReferenceSource::Auto { object_id } => format!("automatic (object {object_id})"),
                ReferenceSource::Objects(ids) => {
                    format!("object {}", ids.first().copied().unwrap_or(0))
                }
            };
            let members: Vec<&DamageRow> = run
                .report
                .rows
                .iter()
                .filter(|r| &r.shape == shape && r.status == ObjectStatus::Present)
                .collect();
            ui.horizontal(|ui| {
                ui.label(shape);
                egui::ComboBox::from_id_salt(("damage_reference", shape))
                    .selected_text(current)
                    .show_ui(ui, |ui| {
                        if ui
                            .selectable_label(!self.references.contains_key(shape), "automatic")
                            .clicked()
                        {
                            changed = Some((shape.clone(), None));
                        }
                        for row in members {
                            let text = format!(
                                "object {} ({:.3} m³)",
                                row.object_id,
                                row.volume_m3.unwrap_or(0.0)
                            );
                            let chosen = self.references.get(shape) == Some(&row.object_id);
                            if ui.selectable_label(chosen, text).clicked() {
                                changed = Some((shape.clone(), Some(row.object_id)));
                            }
                        }
                    });
            });
        }
        if let Some((shape, id)) = changed {
            match id {
                Some(id) => self.references.insert(shape, id),
                None => self.references.remove(&shape),
            };
            action = Some(DamageAction::Run);
        }
        action
    }

    /// The object table: headers sort, an id click selects.
    fn table_ui(&mut self, ui: &mut egui::Ui) -> Option<DamageAction> {
        let run = self.result.as_ref()?;
        let mut rows: Vec<&DamageRow> = run.report.rows.iter().collect();
        let (column, ascending) = self.sort;
        rows.sort_by(|a, b| {
            let order = match column {
                Column::Id => a.object_id.cmp(&b.object_id),
                Column::Shape => a.shape.cmp(&b.shape),
                Column::Status => a.status.as_str().cmp(b.status.as_str()),
                Column::Volume => a
                    .volume_m3
                    .unwrap_or(-1.0)
                    .total_cmp(&b.volume_m3.unwrap_or(-1.0)),
                Column::Reduction => a
                    .volume_reduction_pct
                    .unwrap_or(101.0)
                    .total_cmp(&b.volume_reduction_pct.unwrap_or(101.0)),
                Column::Grade => a.grade.cmp(&b.grade),
            }
            .then(a.object_id.cmp(&b.object_id));
            if ascending { order } else { order.reverse() }
        });
        let mut action = None;
        let mut sort = self.sort;
        egui::Grid::new("damage_objects")
            .striped(true)
            .show(ui, |ui| {
                for (c, name) in [
                    (Column::Id, "id"),
                    (Column::Shape, "shape"),
                    (Column::Status, "status"),
                    (Column::Volume, "m³"),
                    (Column::Reduction, "loss %"),
                    (Column::Grade, "grade"),
                ] {
                    let arrow = match (sort.0 == c, sort.1) {
                        (true, true) => " ^",
                        (true, false) => " v",
                        _ => "",
                    };
                    if ui.button(format!("{name}{arrow}")).clicked() {
                        sort = (c, if sort.0 == c { !sort.1 } else { true });
                    }
                }
                ui.end_row();
                for row in rows {
                    let selected = self.selected == Some(row.object_id);
                    if ui
                        .selectable_label(selected, format!("object {}", row.object_id))
                        .clicked()
                    {
                        action = Some(DamageAction::Select(row.object_id));
                    }
                    ui.label(&row.shape);
                    ui.label(row.status.as_str());
                    ui.label(
                        row.volume_m3
                            .map_or_else(String::new, |v| format!("{v:.3}")),
                    );
                    ui.label(
                        row.volume_reduction_pct
                            .map_or_else(String::new, |v| format!("{v:.0}")),
                    );
                    ui.colored_label(
                        grade_color32(row.grade),
                        row.grade.map_or("ungraded", Grade::as_str),
                    );
                    ui.end_row();
                }
            });
        self.sort = sort;
        action
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_map_onto_the_review_parameters() {
        let mut panel = DamagePanel {
            thresholds: [25.0, 70.0],
            min_class_size: 4,
            up: UpChoice::Y,
            unit: 2,
            ..DamagePanel::default()
        };
        panel.references.insert("merlon".into(), 7);
        let p = panel.params();
        assert_eq!(p.up, Some(nalgebra::Vector3::y()));
        assert_eq!(p.scene_unit_m, 0.01);
        assert_eq!(
            (p.grades.moderate_from_pct, p.grades.severe_above_pct),
            (25.0, 70.0)
        );
        assert_eq!(p.shapes.min_class_size, 4);
        assert_eq!(p.grades.references[0].object_ids, vec![7]);
        assert_eq!(DamagePanel::default().params().up, None);
    }
}
