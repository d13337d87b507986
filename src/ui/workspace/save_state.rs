//! The workspace's save state: where the project lives, which changes a save holds, the
//! autosave and the one background write (save, autosave or export) in flight.
//!
//! Ctrl+S writes the project folder (atomically, by `io::project`); while there are
//! unsaved changes an autosave snapshot is written every [`AUTOSAVE_EVERY`] outside the
//! project, and cleared after a save or a clean exit, so a crash leaves it behind for the
//! start screen to offer. Saves, autosaves and exports are written on a worker thread
//! ([`WriteJob`]), one at a time; a save records which changes it holds, so edits made
//! while it is written stay unsaved.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::export::{ExportFormat, export_project};
use crate::io::project::{Autosave, AutosaveKey, PROJECT_EXTENSION, SessionLock, save_project};
use crate::model::{Project, Scene};
use crate::ui::jobs::writing::WriteJob;

/// How often unsaved work is autosaved.
pub const AUTOSAVE_EVERY: Duration = Duration::from_secs(120);

/// Autosave bookkeeping.
struct AutosaveState {
    /// The store (`None` when no state folder can be found).
    store: Option<Autosave>,
    /// This session's key.
    key: AutosaveKey,
    /// The lock held while the project is open.
    lock: Option<SessionLock>,
    /// When the last autosave was written.
    last: Instant,
}

impl AutosaveState {
    /// Autosaves under `key`, else for a project at `project` (or a new unsaved one).
    fn new(store: Option<Autosave>, key: Option<AutosaveKey>, project: Option<&Path>) -> Self {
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

/// Saving, autosaving and exporting, with the change counter that says what is unsaved.
pub struct SaveState {
    autosave: AutosaveState,
    /// The save, autosave or export being written in the background, if any.
    writing: Option<WriteJob>,
    /// Changes made since opening (a counter, so a save that runs in the background knows
    /// which of them it wrote).
    changes: u64,
    /// The value of `changes` the last finished save wrote.
    saved_changes: u64,
    /// The save in flight: where to, and the `changes` it holds.
    saving: Option<(PathBuf, u64)>,
    /// Where the project was last saved or loaded from.
    project_path: Option<PathBuf>,
}

impl SaveState {
    /// The state of a project at `project_path` (or a new one), autosaving to `store`
    /// under `recovered` (an autosave being recovered) or a fresh key.
    pub fn new(
        store: Option<Autosave>,
        recovered: Option<AutosaveKey>,
        project_path: Option<PathBuf>,
    ) -> Self {
        Self {
            autosave: AutosaveState::new(store, recovered, project_path.as_deref()),
            writing: None,
            changes: 0,
            saved_changes: 0,
            saving: None,
            project_path,
        }
    }

    /// Where the project was last saved or loaded from.
    pub fn project_path(&self) -> Option<&Path> {
        self.project_path.as_deref()
    }

    /// Whether there are changes no save has written yet.
    pub fn is_dirty(&self) -> bool {
        self.changes != self.saved_changes
    }

    /// Records a change: the project is unsaved.
    pub fn mark_changed(&mut self) {
        self.changes += 1;
    }

    /// Whether a save, autosave or export is being written.
    pub fn is_writing(&self) -> bool {
        self.writing.is_some()
    }

    /// Starts saving `project` to `dir` (a `NAME.ashlar` folder); once it is written,
    /// the folder is the project's home and the changes it holds count as saved. The
    /// status line's message.
    pub fn save_to(&mut self, dir: &Path, project: Project, ctx: &egui::Context) -> String {
        if let Some(job) = &self.writing {
            return format!("wait for the {} to finish", job.what);
        }
        let dir = if dir.extension().is_some_and(|e| e == PROJECT_EXTENSION) {
            dir.to_path_buf()
        } else {
            dir.with_extension(PROJECT_EXTENSION)
        };
        let target = dir.clone();
        let work = move || {
            save_project(&target, &project)
                .map(|()| format!("saved {}", target.display()))
                .map_err(|e| format!("could not save: {e}"))
        };
        let status = self.start_writing(format!("save to {}", dir.display()), work, ctx);
        if self.writing.is_some() {
            self.saving = Some((dir, self.changes));
        }
        status
    }

    /// Starts exporting `project` over `scene` in `format` to `target`; the status
    /// line's message.
    pub fn export_to(
        &mut self,
        format: ExportFormat,
        target: PathBuf,
        project: Project,
        scene: Arc<Scene>,
        ctx: &egui::Context,
    ) -> String {
        if let Some(job) = &self.writing {
            return format!("wait for the {} to finish", job.what);
        }
        let what = format!("export to {}", target.display());
        let work = move || {
            export_project(&project, Some(&scene), format, &target)
                .map(|files| format!("exported {} file(s) to {}", files.len(), target.display()))
                .map_err(|e| format!("export failed: {e}"))
        };
        self.start_writing(what, work, ctx)
    }

    /// Writes an autosave snapshot of `project()` when one is due, and wakes the UI when
    /// the next one is (an idle window does not repaint by itself); the status line's
    /// message when one was started.
    pub fn autosave_tick(
        &mut self,
        ctx: &egui::Context,
        project: impl FnOnce() -> Project,
    ) -> Option<String> {
        if !self.is_dirty() {
            return None;
        }
        let elapsed = self.autosave.last.elapsed();
        if elapsed < AUTOSAVE_EVERY {
            ctx.request_repaint_after(AUTOSAVE_EVERY - elapsed);
            return None;
        }
        if self.writing.is_some() {
            return None;
        }
        self.autosave.last = Instant::now();
        let store = self.autosave.store.clone()?;
        let (key, project) = (self.autosave.key.clone(), project());
        let work = move || {
            store
                .write_autosave(&key, &project)
                .map(|()| "autosaved".to_owned())
                .map_err(|e| format!("autosave failed: {e}"))
        };
        Some(self.start_writing("autosave".into(), work, ctx))
    }

    /// Takes the answer of the write in flight, if it has come: a save that succeeded
    /// makes its folder the project's home (and ends the old autosave). The status line's
    /// message.
    pub fn poll(&mut self) -> Option<String> {
        let answer = self.writing.as_ref().and_then(WriteJob::poll)?;
        self.writing = None;
        let saved = self.saving.take().filter(|_| answer.is_ok());
        let status = answer.unwrap_or_else(|e| e);
        if let Some((dir, changes)) = saved {
            if let Some(store) = &self.autosave.store {
                let _ = store.clear_autosave(&self.autosave.key);
            }
            self.autosave = AutosaveState::new(self.autosave.store.take(), None, Some(&dir));
            self.project_path = Some(dir);
            self.saved_changes = changes;
        }
        Some(status)
    }

    /// Removes this session's autosave (after a save or a discard on exit).
    pub fn clear_autosave(&mut self) {
        if let Some(store) = &self.autosave.store {
            let _ = store.clear_autosave(&self.autosave.key);
        }
        self.autosave.lock = None;
    }

    /// Runs a write the user asked for (a damage export) in the background, unless another
    /// write runs; the status line's message.
    pub fn write_in_background(
        &mut self,
        what: String,
        work: impl FnOnce() -> Result<String, String> + Send + 'static,
        ctx: &egui::Context,
    ) -> String {
        if let Some(job) = &self.writing {
            return format!("wait for the {} to finish", job.what);
        }
        self.start_writing(what, work, ctx)
    }

    fn start_writing(
        &mut self,
        what: String,
        work: impl FnOnce() -> Result<String, String> + Send + 'static,
        ctx: &egui::Context,
    ) -> String {
        let wake = ctx.clone();
        match WriteJob::spawn(what, work, move || wake.request_repaint()) {
            Ok(job) => {
                let status = format!("writing the {}…", job.what);
                self.writing = Some(job);
                status
            }
            Err(e) => e,
        }
    }
}
