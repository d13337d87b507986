//! Saving, autosaving and exporting from the workspace.
//!
//! Ctrl+S writes the project folder (atomically, by `io::project`); while there are
//! unsaved changes an autosave snapshot is written every [`AUTOSAVE_EVERY`] outside the
//! project, and cleared after a save or a clean exit, so a crash leaves it behind for the
//! start screen to offer. Saves, autosaves and exports are written on a worker thread
//! ([`WriteJob`]), one at a time; a save records which changes it holds, so edits made
//! while it is written stay unsaved.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use super::Workspace;
use crate::export::{ExportFormat, export_project};
use crate::io::project::{Autosave, AutosaveKey, PROJECT_EXTENSION, save_project};
use crate::model::Project;
use crate::ui::jobs::writing::WriteJob;
use crate::ui::project_io::to_project;

/// How often unsaved work is autosaved.
pub const AUTOSAVE_EVERY: Duration = Duration::from_secs(120);

/// Autosave bookkeeping of a workspace.
pub struct AutosaveState {
    /// The store (`None` when no state folder can be found).
    pub store: Option<Autosave>,
    /// This session's key.
    pub key: AutosaveKey,
    /// The lock held while the project is open.
    pub lock: Option<crate::io::project::SessionLock>,
    /// When the last autosave was written.
    pub last: Instant,
}

impl AutosaveState {
    /// Autosaves under `key`, else for a project at `project` (or a new unsaved one).
    pub fn new(store: Option<Autosave>, key: Option<AutosaveKey>, project: Option<&Path>) -> Self {
        let key = key.unwrap_or_else(|| {
            project.map_or_else(AutosaveKey::new_unsaved, AutosaveKey::for_project)
        });
        let lock = store.as_ref().and_then(|s| s.lock_session(&key).ok());
        Self {
            store,
            key,
            lock,
            last: Instant::now(),
        }
    }
}

impl Workspace {
    /// The project as it stands.
    pub fn project(&self) -> Project {
        to_project(
            &self.scene,
            self.source.clone(),
            &self.doc,
            &self.panel.controls,
        )
    }

    /// Starts saving the project to `dir` (a `NAME.ashlar` folder) in the background; once
    /// it is written, the folder is the project's home and the changes it holds count as
    /// saved (later ones stay unsaved). Refused while another write runs.
    pub fn save_to(&mut self, dir: &Path, ctx: &egui::Context) {
        if let Some(job) = &self.writing {
            self.status = format!("wait for the {} to finish", job.what);
            return;
        }
        let dir = if dir.extension().is_some_and(|e| e == PROJECT_EXTENSION) {
            dir.to_path_buf()
        } else {
            dir.with_extension(PROJECT_EXTENSION)
        };
        let (project, target) = (self.project(), dir.clone());
        let work = move || {
            save_project(&target, &project)
                .map(|()| format!("saved {}", target.display()))
                .map_err(|e| format!("could not save: {e}"))
        };
        self.start_writing(format!("save to {}", dir.display()), work, ctx);
        if self.writing.is_some() {
            self.saving = Some((dir, self.changes));
        }
    }

    /// Takes the answer of the write in flight: a save that succeeded makes its folder the
    /// project's home (and ends the old autosave).
    pub(super) fn finish_writing(&mut self, answer: Result<String, String>) {
        self.writing = None;
        let saved = self.saving.take().filter(|_| answer.is_ok());
        self.status = answer.unwrap_or_else(|e| e);
        let Some((dir, changes)) = saved else {
            return;
        };
        if let Some(store) = &self.autosave.store {
            let _ = store.clear_autosave(&self.autosave.key);
        }
        self.autosave = AutosaveState::new(self.autosave.store.take(), None, Some(&dir));
        self.project_path = Some(dir);
        self.saved_changes = changes;
    }

    /// Ctrl+S: saves where the project lives, else asks for a folder name.
    pub fn save(&mut self, ask: bool, ctx: &egui::Context) {
        let target = match (&self.project_path, ask) {
            (Some(path), false) => Some(path.clone()),
            _ => rfd::FileDialog::new()
                .set_title("Save the project as")
                .set_file_name(format!("{}.{PROJECT_EXTENSION}", self.scene.name))
                .save_file(),
        };
        if let Some(target) = target {
            self.save_to(&target, ctx);
        }
    }

    /// Writes an autosave snapshot when due, and wakes the UI when the next one is (an
    /// idle window does not repaint by itself).
    pub(super) fn autosave_tick(&mut self, ctx: &egui::Context) {
        if !self.is_dirty() {
            return;
        }
        let elapsed = self.autosave.last.elapsed();
        if elapsed < AUTOSAVE_EVERY {
            ctx.request_repaint_after(AUTOSAVE_EVERY - elapsed);
            return;
        }
        if self.writing.is_some() {
            return;
        }
        self.autosave.last = Instant::now();
        let Some(store) = self.autosave.store.clone() else {
            return;
        };
        let (key, project) = (self.autosave.key.clone(), self.project());
        let work = move || {
            store
                .write_autosave(&key, &project)
                .map(|()| "autosaved".to_owned())
                .map_err(|e| format!("autosave failed: {e}"))
        };
        self.start_writing("autosave".into(), work, ctx);
    }

    /// Whether an autosave or export is being written.
    pub fn is_writing(&self) -> bool {
        self.writing.is_some()
    }

    fn start_writing(
        &mut self,
        what: String,
        work: impl FnOnce() -> Result<String, String> + Send + 'static,
        ctx: &egui::Context,
    ) {
        let wake = ctx.clone();
        match WriteJob::spawn(what, work, move || wake.request_repaint()) {
            Ok(job) => {
                self.status = format!("writing the {}…", job.what);
                self.writing = Some(job);
            }
            Err(e) => self.status = e,
        }
    }

    /// Removes this session's autosave (after a save or a discard on exit).
    pub fn clear_autosave(&mut self) {
        if let Some(store) = &self.autosave.store {
            let _ = store.clear_autosave(&self.autosave.key);
        }
        self.autosave.lock = None;
    }

    /// Exports in `format`, asking where.
    pub fn export(&mut self, format: ExportFormat, ctx: &egui::Context) {
        let dialog = rfd::FileDialog::new().set_title("Export");
        let stem = &self.scene.name;
        let target: Option<PathBuf> = match format {
            ExportFormat::Ply => dialog.set_file_name(format!("{stem}.ply")).save_file(),
            ExportFormat::Las => dialog.set_file_name(format!("{stem}.las")).save_file(),
            ExportFormat::Coco => dialog.set_file_name(format!("{stem}.json")).save_file(),
            ExportFormat::Split | ExportFormat::Masks => dialog.pick_folder(),
        };
        if let Some(target) = target {
            self.export_to(format, target, ctx);
        }
    }

    /// Starts exporting in `format` to `target` in the background (what the Export menu
    /// does once a place is chosen); the status line says when it is done. Refused while
    /// another write runs.
    pub fn export_to(&mut self, format: ExportFormat, target: PathBuf, ctx: &egui::Context) {
        if let Some(job) = &self.writing {
            self.status = format!("wait for the {} to finish", job.what);
            return;
        }
        let (project, scene) = (self.project(), self.scene.clone());
        let what = format!("export to {}", target.display());
        let work = move || {
            export_project(&project, Some(&scene), format, &target)
                .map(|files| format!("exported {} file(s) to {}", files.len(), target.display()))
                .map_err(|e| format!("export failed: {e}"))
        };
        self.start_writing(what, work, ctx);
    }
}
