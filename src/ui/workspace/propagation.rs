//! Propagation in the workspace: the Propagate panel, the worker that projects and grows
//! the labels, and the preview of the growing labels the views show meanwhile.

use std::ops::Range;
use std::sync::mpsc::TryRecvError;

use super::Workspace;
use crate::algo::propagate::PropagateReport;
use crate::model::PointLabels;
use crate::ui::jobs::propagation::{PropagationInput, PropagationJob, PropagationMessage};
use crate::ui::propagate_panel::{PanelAction, PropagatePanel};
use crate::util::index_runs::runs_of;

/// The propagation state of a workspace.
#[derive(Default)]
pub struct Propagation {
    /// Thresholds, the running job, live counts and the last summary.
    pub panel: PropagatePanel,
    /// The labels while the worker grows them (what the views show then).
    pub preview: Option<PointLabels>,
}

/// What a worker message did.
enum Progress {
    /// `done` of `total` photos' masks mapped.
    Mapping(usize, usize),
    /// The preview's labels in these ranges changed (where growth stands, for the status
    /// bar).
    Wave(Vec<Range<usize>>, String),
    /// The run ended (its labels and report, or why it failed).
    Done(Result<Box<(PointLabels, PropagateReport)>, String>),
    /// The worker stopped without a word.
    Lost,
}

impl Propagation {
    /// Whether a run is in progress.
    pub fn running(&self) -> bool {
        self.panel.running()
    }

    /// Pause or cancel; the status line's message.
    fn steer(&self, action: PanelAction) -> Option<String> {
        let job = self.panel.job.as_ref()?;
        match action {
            PanelAction::TogglePause => {
                let paused = !job.control.is_paused();
                job.control.set_paused(paused);
                Some(
                    if paused {
                        "propagation paused"
                    } else {
                        "propagation resumed"
                    }
                    .into(),
                )
            }
            PanelAction::Cancel => {
                job.control.cancel();
                Some("cancelling after this photo or wave…".into())
            }
            PanelAction::Run => None,
        }
    }

    /// Starts a run on `input`, previewing from `seed`.
    fn start(
        &mut self,
        input: PropagationInput,
        seed: PointLabels,
        ctx: &egui::Context,
    ) -> Result<(), String> {
        let wake = ctx.clone();
        let job = PropagationJob::spawn(input, move || wake.request_repaint())
            .map_err(|e| e.to_string())?;
        self.preview = Some(seed);
        self.panel.job = Some(job);
        self.panel.wave = 0;
        self.panel.estimate = None;
        self.panel.mapping = None;
        self.panel.counts.clear();
        self.panel.error = None;
        self.panel.warnings.clear();
        Ok(())
    }

    /// The next worker message, applied to the preview and the panel.
    fn next(&mut self) -> Option<Progress> {
        let job = self.panel.job.as_ref()?;
        let message = match job.messages.try_recv() {
            Ok(m) => m,
            Err(TryRecvError::Empty) => return None,
            Err(TryRecvError::Disconnected) => {
                self.panel.job = None;
                self.preview = None;
                self.panel.error = Some("the propagation worker stopped".into());
                return Some(Progress::Lost);
            }
        };
        Some(match message {
            PropagationMessage::Mapping { done, total } => {
                self.panel.mapping = Some((done, total));
                Progress::Mapping(done, total)
            }
            PropagationMessage::Wave {
                wave,
                changed,
                class_counts,
                estimate,
            } => {
                let mut runs = Vec::new();
                if let Some(preview) = self.preview.as_mut() {
                    let mut touched = Vec::with_capacity(changed.len());
                    for (i, class) in changed {
                        let i = i as usize;
                        if let Some(c) = preview.class.get_mut(i) {
                            *c = class;
                            touched.push(i);
                        }
                    }
                    runs = runs_of(touched, 0);
                }
                self.panel.mapping = None;
                self.panel.wave = wave;
                self.panel.estimate = estimate;
                self.panel.counts = class_counts;
                Progress::Wave(runs, self.panel.growth_status())
            }
            PropagationMessage::Done(result) => {
                self.panel.job = None;
                self.preview = None;
                Progress::Done(result)
            }
        })
    }
}

impl Workspace {
    pub(super) fn panel_action(&mut self, ctx: &egui::Context, action: PanelAction) {
        match action {
            PanelAction::Run => self.start_propagation(ctx),
            other => {
                if let Some(status) = self.propagation.steer(other) {
                    self.status = status;
                }
            }
        }
    }

    /// Projects every accepted mask into the cloud and grows the labels on a worker.
    pub fn start_propagation(&mut self, ctx: &egui::Context) {
        if self.propagation.running() {
            return;
        }
        if self.scene.cloud.is_none() {
            self.status = "the scene has no point cloud".into();
            return;
        }
        let controls = &self.propagation.panel.controls;
        let input = PropagationInput {
            scene: self.scene.clone(),
            annotations: self.doc.annotations.clone(),
            seed: self.doc.propagation_seed(),
            params: controls.params(self.gsd_m),
            min_wave: controls.min_wave(),
        };
        match self
            .propagation
            .start(input, self.doc.propagation_seed(), ctx)
        {
            Ok(()) => {
                self.view3d
                    .labels_changed(Some(0..self.doc.point_labels.class.len()));
                self.status = "projecting the masks into the cloud…".into();
            }
            Err(e) => self.status = format!("could not start propagation: {e}"),
        }
    }

    pub(super) fn poll_propagation(&mut self) {
        while let Some(progress) = self.propagation.next() {
            let all = 0..self.doc.point_labels.class.len();
            match progress {
                Progress::Mapping(done, total) => {
                    self.status = format!("mapping the masks: photo {done} of {total}");
                }
                Progress::Wave(runs, status) => {
                    self.view3d.labels_changed_in(runs);
                    self.status = status;
                    self.photo.overlay_dirty |= self.segmentation.tools.show_points;
                }
                Progress::Done(Ok(done)) => {
                    let (labels, report) = *done;
                    let cancelled = report.growing.as_ref().is_some_and(|g| g.cancelled);
                    let waves = report.growing.as_ref().map_or(0, |g| g.waves);
                    let mut edit = self.doc.set_point_labels(labels, "propagate");
                    self.status = format!(
                        "{} {} points from the photos, grown in {waves} waves{}",
                        if cancelled {
                            "cancelled:"
                        } else {
                            "propagated"
                        },
                        report.projected,
                        if cancelled { " (kept)" } else { "" }
                    );
                    self.propagation.panel.warnings =
                        report.warnings.iter().map(ToString::to_string).collect();
                    edit.summary = Some(report.summary);
                    self.record(edit);
                    self.propagation.panel.summary = self.undo.applied_summary().cloned();
                    self.view3d.labels_changed(Some(all));
                    return;
                }
                Progress::Done(Err(e)) => {
                    self.view3d.labels_changed(Some(all));
                    self.status = format!("propagation failed: {e}");
                    self.propagation.panel.error = Some(e);
                    return;
                }
                Progress::Lost => return,
            }
        }
    }
}
