//! The Damage tab in the workspace: runs the review on the current instance labels in the
//! background, colours the 3D view by grade with ghost markers on the missing objects,
//! flies to a clicked object, and writes the table and the report.

use std::path::PathBuf;
use std::sync::Arc;

use glam::DVec3;

use super::Workspace;
use crate::algo::damage::{DamageReport, ObjectGeometry, ObjectStatus};
use crate::export::damage_report::{ReportViews, write_damage_report};
use crate::io::damage_table::{write_damage_csv, write_damage_json};
use crate::render::{
    DamageGeometry, Marker, MarkerShape, grade_classes, grade_palette, report_closeups,
};
use crate::ui::damage_panel::{DamageAction, DamageExport, DamagePanel};
use crate::ui::jobs::damage::DamageJob;

/// Which tool set the side panel shows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SideTab {
    /// Prompts, tools and Propagate.
    #[default]
    Annotate,
    /// The damage review.
    Damage,
}

/// The world bounding box of an object.
fn bounds(object: &ObjectGeometry) -> Option<(DVec3, DVec3)> {
    let mut it = object.positions().iter();
    let first = it.next()?;
    let start = DVec3::new(first.x, first.y, first.z);
    Some(it.fold((start, start), |(lo, hi), p| {
        let q = DVec3::new(p.x, p.y, p.z);
        (lo.min(q), hi.max(q))
    }))
}

impl Workspace {
    /// The Damage tab's state.
    pub fn damage(&self) -> &DamagePanel {
        &self.damage
    }

    /// Shows the Damage tab (or the annotation tools) in the side panel.
    pub fn set_side_tab(&mut self, tab: SideTab) {
        if self.side_tab != tab {
            self.side_tab = tab;
            self.refresh_damage_view();
        }
    }

    /// The tab's panel and what its buttons ask for.
    pub(super) fn damage_tab(&mut self, ui: &mut egui::Ui) {
        // Scanning every point each frame would stall the UI on a large cloud: the answer
        // is kept until the labels change.
        let (scene, labels) = (&self.scene, &self.doc.point_labels);
        let can_run = *self.damage.has_objects.get_or_insert_with(|| {
            scene.cloud.is_some() && labels.instance.iter().any(|&i| i != 0)
        });
        let colours_before = self.damage.color_by_grade;
        let action = self.damage.ui(ui, can_run);
        if self.damage.color_by_grade != colours_before {
            self.refresh_damage_view();
        }
        match action {
            Some(DamageAction::Run) => self.run_damage(ui.ctx()),
            Some(DamageAction::Select(id)) => self.select_object(id),
            Some(DamageAction::Export(kind)) => self.export_damage_dialog(kind, ui.ctx()),
            None => {}
        }
    }

    /// Starts the review on the labels being edited.
    pub fn run_damage(&mut self, ctx: &egui::Context) {
        if self.damage.job.is_some() {
            return;
        }
        let wake = ctx.clone();
        match DamageJob::spawn(
            self.scene.clone(),
            self.doc.point_labels.instance.clone(),
            self.damage.params(),
            move || wake.request_repaint(),
        ) {
            Ok(job) => {
                self.damage.job = Some(job);
                self.damage.error = None;
                self.status = "reviewing the damage…".into();
            }
            Err(e) => self.damage.error = Some(e),
        }
    }

    /// Takes a finished review.
    pub(super) fn poll_damage(&mut self) {
        let Some(answer) = self.damage.job.as_ref().and_then(DamageJob::poll) else {
            return;
        };
        self.damage.job = None;
        match answer {
            Ok(run) => {
                let stats = &run.report.statistics;
                self.status = format!(
                    "damage review: {} objects, {} missing",
                    stats.total,
                    stats.rows.last().map_or(0, |r| r.count)
                );
                self.damage.result = Some(*run);
                self.damage.stale = false;
                self.refresh_damage_view();
            }
            Err(e) => {
                self.status = format!("damage review failed: {e}");
                self.damage.error = Some(e);
            }
        }
    }

    /// Grade colours and ghost markers in the 3D view while the Damage tab shows a
    /// review with "colour by grade" on; the labels otherwise.
    fn refresh_damage_view(&mut self) {
        let shown = self.side_tab == SideTab::Damage && self.damage.color_by_grade;
        let review = self.damage.result.as_ref().filter(|_| shown);
        let classes = review.map(|run| grade_classes(&run.instances, &run.report));
        self.view3d
            .set_class_override(classes, &grade_palette(), &self.scene.labels);
        let markers = review.map_or_else(Vec::new, |run| self.damage_markers(&run.report));
        self.view3d.set_markers(markers);
    }

    /// Ghost rings on the missing objects and a ring on the selected one.
    fn damage_markers(&self, report: &DamageReport) -> Vec<Marker> {
        let origin = self.view3d.render_origin();
        let local = |c: [f64; 3]| (DVec3::from(c) - origin).as_vec3();
        let mut markers: Vec<Marker> = report
            .rows
            .iter()
            .filter(|r| r.status == ObjectStatus::Missing)
            .map(|r| Marker {
                position: local(r.centroid),
                color: [94, 53, 177, 220],
                size_px: 28.0,
                shape: MarkerShape::Ghost,
            })
            .collect();
        if let Some(row) = self
            .damage
            .selected
            .and_then(|id| report.rows.iter().find(|r| r.object_id == id))
        {
            markers.push(Marker {
                position: local(row.centroid),
                color: [255, 230, 60, 255],
                size_px: 36.0,
                shape: MarkerShape::Ring,
            });
        }
        markers
    }

    /// Flies the 3D view to object `id` and highlights it.
    pub fn select_object(&mut self, id: u32) {
        let Some(run) = &self.damage.result else {
            return;
        };
        let Some(row) = run.report.rows.iter().find(|r| r.object_id == id) else {
            return;
        };
        let box_of = run
            .objects
            .iter()
            .find(|o| o.id == id)
            .and_then(bounds)
            .unwrap_or_else(|| {
                // A missing object: a box of the median object's size around its slot.
                let c = DVec3::from(row.centroid);
                let half = run
                    .objects
                    .first()
                    .and_then(bounds)
                    .map_or(DVec3::splat(0.5), |(lo, hi)| 0.5 * (hi - lo));
                (c - half, c + half)
            });
        self.view3d.fly_to(box_of.0, box_of.1);
        self.damage.selected = Some(id);
        self.status = format!(
            "object {id}: {} {}",
            row.shape,
            row.grade.map_or("ungraded", |g| g.as_str())
        );
        self.refresh_damage_view();
    }

    /// Asks where to write an export, then writes it in the background.
    fn export_damage_dialog(&mut self, kind: DamageExport, ctx: &egui::Context) {
        let (name, filter) = match kind {
            DamageExport::Csv => ("damage.csv", "csv"),
            DamageExport::Json => ("damage.json", "json"),
            DamageExport::Report => ("damage-report.html", "html"),
        };
        if let Some(target) = rfd::FileDialog::new()
            .set_title("Export the damage review")
            .set_file_name(name)
            .add_filter(filter, &[filter])
            .save_file()
        {
            self.export_damage_to(kind, target, ctx);
        }
    }

    /// Writes the last review as `kind` to `target` in the background (the report with
    /// close-ups rendered headless); the status line says when it is done.
    pub fn export_damage_to(&mut self, kind: DamageExport, target: PathBuf, ctx: &egui::Context) {
        let Some(run) = &self.damage.result else {
            self.status = "run the damage review first".into();
            return;
        };
        let report = run.report.clone();
        let objects = run.objects.clone();
        let scene = Arc::clone(&self.scene);
        let instances = run.instances.clone();
        let what = format!("damage export to {}", target.display());
        let work = move || {
            let written = match kind {
                DamageExport::Csv => write_damage_csv(&target, &report),
                DamageExport::Json => write_damage_json(&target, &report),
                DamageExport::Report => {
                    let views = closeups(&scene, instances, &report, &objects);
                    write_damage_report(&target, &scene.name, &report, &objects, &views)
                }
            };
            written
                .map(|()| format!("wrote {}", target.display()))
                .map_err(|e| format!("damage export failed: {e}"))
        };
        self.status = self.save_state.write_in_background(what, work, ctx);
    }
}

/// Close-ups of the damaged objects on the scene's cloud with the reviewed object ids.
fn closeups(
    scene: &crate::model::Scene,
    instances: Vec<u32>,
    report: &DamageReport,
    objects: &[ObjectGeometry],
) -> ReportViews {
    let labelled = scene.cloud.as_ref().map(|c| {
        let mut c = c.clone();
        c.labels.instance = instances;
        c
    });
    let geometry = DamageGeometry {
        cloud: labelled.as_ref(),
        mesh: scene.mesh.as_ref(),
    };
    report_closeups(&geometry, report, objects)
}
