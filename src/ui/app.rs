//! The eframe app: a small state machine — start screen → loading (with progress) →
//! workspace — plus what is global to all screens: the menu bar, the shortcut overlay,
//! drag & drop, the recent list and the unsaved-changes prompt on close.

use std::path::PathBuf;

use crate::demo::DemoParams;
use crate::export::ExportFormat;
use crate::io::project::{Autosave, RecoverableAutosave};

use super::help;
use super::jobs::loading::{LoadJob, LoadMessage, OpenRequest, demo_cache_dir};
use super::load_preview::LoadPreview;
use super::shortcuts::{Action, SHORTCUTS};
use super::start_screen::{self, StartChoice};
use super::state::settings::Settings;
use super::workspace::Workspace;

/// Interface scales the settings may hold (egui's own zoom limits are wider).
const MIN_UI_SCALE: f32 = 0.5;
const MAX_UI_SCALE: f32 = 3.0;

/// How the app starts.
#[derive(Clone, Debug, PartialEq)]
pub struct AppOptions {
    /// Open this at once (else the start screen).
    pub open: Option<OpenRequest>,
    /// The demo scene "Open the demo scene" generates.
    pub demo: DemoParams,
    /// Where settings (the recent list) live; `None` keeps them in memory only.
    pub settings_path: Option<PathBuf>,
    /// Where autosaves go (and crashed sessions' autosaves are found); `None` turns
    /// autosave off.
    pub autosave_dir: Option<PathBuf>,
    /// Where to log every frame's times ([`super::frame_log`]; default `$ASHLAR_FRAME_LOG`).
    pub frame_log: Option<PathBuf>,
}

impl Default for AppOptions {
    fn default() -> Self {
        let mut demo = DemoParams {
            points: 250_000,
            images: 8,
            width: 1000,
            height: 750,
            ..DemoParams::default()
        };
        demo.out = demo_cache_dir(&demo);
        Self {
            open: None,
            demo,
            settings_path: Settings::default_path(),
            autosave_dir: Autosave::default_location().map(|a| a.root().to_path_buf()),
            frame_log: std::env::var_os(super::frame_log::FRAME_LOG_VAR)
                .filter(|v| !v.is_empty())
                .map(PathBuf::from),
        }
    }
}

/// Which screen is up.
enum Screen {
    Start {
        error: Option<String>,
    },
    Loading {
        job: LoadJob,
        stage: String,
        fraction: f32,
        /// The cloud read so far, once the reader has sent a sample.
        preview: Option<Box<LoadPreview>>,
    },
    Workspace(Box<Workspace>),
}

/// The Ashlar desktop app.
pub struct AshlarApp {
    screen: Screen,
    options: AppOptions,
    settings: Settings,
    show_help: bool,
    /// Where leaving the workspace (quitting, or opening something else) stands.
    exit: Exit,
    recoverable: Vec<RecoverableAutosave>,
    gpu: Option<egui_wgpu::RenderState>,
    frame_log: Option<super::frame_log::FrameLog>,
}

impl AshlarApp {
    /// Builds the app (dark theme) and starts opening `options.open`, if given.
    pub fn new(cc: &eframe::CreationContext<'_>, options: AppOptions) -> Self {
        cc.egui_ctx.set_theme(egui::Theme::Dark);
        let settings = options
            .settings_path
            .as_deref()
            .map(Settings::load)
            .unwrap_or_default();
        let recoverable = options
            .autosave_dir
            .as_ref()
            .map(|dir| Autosave::new(dir).find_recoverable_autosaves())
            .unwrap_or_default();
        let frame_log = options
            .frame_log
            .as_deref()
            .and_then(super::frame_log::FrameLog::create);
        let mut app = Self {
            frame_log,
            recoverable,
            gpu: cc.wgpu_render_state.clone(),
            screen: Screen::Start { error: None },
            options,
            settings,
            show_help: false,
            exit: Exit::Idle,
        };
        cc.egui_ctx
            .set_zoom_factor(app.settings.ui_scale.clamp(MIN_UI_SCALE, MAX_UI_SCALE));
        if let Some(request) = app.options.open.clone() {
            app.open(&cc.egui_ctx, request);
        }
        app
    }

    /// The workspace, once a scene is open.
    pub fn workspace(&self) -> Option<&Workspace> {
        match &self.screen {
            Screen::Workspace(ws) => Some(ws),
            _ => None,
        }
    }

    /// What the loading screen says is happening, while a scene opens.
    pub fn loading_stage(&self) -> Option<&str> {
        match &self.screen {
            Screen::Loading { stage, .. } => Some(stage),
            _ => None,
        }
    }

    /// Points of the cloud's sample drawn on the loading screen while the cloud is read
    /// (`None`: no sample on the GPU yet, or no loading screen).
    pub fn loading_preview_points(&self) -> Option<usize> {
        match &self.screen {
            Screen::Loading {
                preview: Some(preview),
                ..
            } => preview.points_drawn(),
            _ => None,
        }
    }

    /// The workspace, mutably.
    pub fn workspace_mut(&mut self) -> Option<&mut Workspace> {
        match &mut self.screen {
            Screen::Workspace(ws) => Some(ws),
            _ => None,
        }
    }

    /// Starts opening a scene or the demo in the background.
    pub fn open(&mut self, ctx: &egui::Context, request: OpenRequest) {
        let wake = ctx.clone();
        match LoadJob::spawn(request.clone(), move || wake.request_repaint()) {
            Ok(job) => {
                self.screen = Screen::Loading {
                    stage: format!("opening {}", request.describe()),
                    fraction: 0.0,
                    job,
                    preview: None,
                };
            }
            Err(e) => {
                self.screen = Screen::Start {
                    error: Some(format!("could not start loading: {e}")),
                }
            }
        }
    }

    fn open_choice(&mut self, ctx: &egui::Context, choice: StartChoice) {
        match choice {
            StartChoice::Demo => self.open(ctx, OpenRequest::Demo(self.options.demo.clone())),
            StartChoice::Open(path) => self.open(ctx, OpenRequest::Scene(path)),
            StartChoice::Recover(k) => {
                if let Some(autosave) = self.recoverable.get(k).cloned() {
                    self.recoverable.remove(k);
                    self.open(ctx, OpenRequest::Recover(autosave));
                }
            }
            StartChoice::Browse => {
                if let Some(path) = rfd::FileDialog::new()
                    .set_title("Open a scene or project folder")
                    .pick_folder()
                {
                    self.open(ctx, OpenRequest::Scene(path));
                }
            }
        }
    }

    fn poll_loading(&mut self, ctx: &egui::Context) {
        let Screen::Loading {
            job,
            stage,
            fraction,
            preview,
        } = &mut self.screen
        else {
            return;
        };
        let mut finished = None;
        for message in job.messages.try_iter() {
            match message {
                LoadMessage::Progress {
                    stage: s,
                    fraction: f,
                } => {
                    *stage = s;
                    *fraction = f;
                }
                LoadMessage::Preview(scene) => match preview {
                    Some(preview) => preview.offer(scene),
                    None => {
                        *preview = Some(Box::new(LoadPreview::new(scene, self.gpu.clone(), ctx)));
                    }
                },
                LoadMessage::Done(loaded) => finished = Some(Ok(loaded)),
                LoadMessage::Failed(e) => finished = Some(Err(e)),
            }
        }
        match finished {
            Some(Ok(loaded)) => {
                if !matches!(job.request, OpenRequest::Demo(_)) {
                    self.settings.remember(&loaded.path);
                    self.save_settings();
                }
                let autosave = self.options.autosave_dir.as_ref().map(Autosave::new);
                let ws = Workspace::new(ctx, *loaded, autosave, self.gpu.clone());
                self.screen = Screen::Workspace(Box::new(ws));
            }
            Some(Err(error)) => self.screen = Screen::Start { error: Some(error) },
            None => {}
        }
    }

    fn save_settings(&self) {
        if let Some(path) = &self.options.settings_path
            && let Err(e) = self.settings.save(path)
        {
            eprintln!("warning: could not save settings: {e}");
        }
    }

    fn global_keys(&mut self, ctx: &egui::Context) {
        let help = SHORTCUTS.iter().find(|s| s.action == Action::Help);
        let open = SHORTCUTS.iter().find(|s| s.action == Action::Open);
        ctx.input_mut(|i| {
            if help.is_some_and(|h| h.keys.iter().any(|k| i.consume_shortcut(k))) {
                self.show_help = !self.show_help;
            }
            if open.is_some_and(|o| o.keys.iter().any(|k| i.consume_shortcut(k))) {
                self.screen_open_dialog_requested();
            }
        });
    }

    fn screen_open_dialog_requested(&mut self) {
        if let Some(path) = rfd::FileDialog::new()
            .set_title("Open a scene or project folder")
            .pick_folder()
        {
            self.options.open = Some(OpenRequest::Scene(path));
        }
    }

    fn menu_bar(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                if ui.button("Open scene or project… (Ctrl+O)").clicked() {
                    self.screen_open_dialog_requested();
                }
                if ui.button("Open the demo scene").clicked() {
                    self.options.open = Some(OpenRequest::Demo(self.options.demo.clone()));
                }
                if ui.button("Quit").clicked() {
                    ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                }
            });
            if let Some(ws) = self.workspace_mut() {
                ui.menu_button("Project", |ui| {
                    if ui.button("Save (Ctrl+S)").clicked() {
                        ws.run_action(&ctx, Action::Save);
                    }
                    if ui.button("Save as… (Ctrl+Shift+S)").clicked() {
                        ws.run_action(&ctx, Action::SaveAs);
                    }
                    if ui.button("Import masks… (folder)").clicked()
                        && let Some(dir) = rfd::FileDialog::new()
                            .set_title("Import a masks folder")
                            .pick_folder()
                    {
                        ws.import_masks_from(dir, &ctx);
                    }
                    ui.menu_button("Export", |ui| {
                        for (format, label) in [
                            (ExportFormat::Ply, "annotated cloud (PLY)…"),
                            (
                                ExportFormat::Cloudcompare,
                                "annotated cloud for CloudCompare (PLY)…",
                            ),
                            (ExportFormat::Las, "annotated cloud (LAS 1.4)…"),
                            (ExportFormat::Split, "one cloud per class…"),
                            (ExportFormat::Masks, "masks (PNG folder)…"),
                            (ExportFormat::Coco, "masks (COCO JSON)…"),
                        ] {
                            if ui.button(label).clicked() {
                                ws.export(format, &ctx);
                            }
                        }
                    });
                });
                ui.menu_button("Edit", |ui| {
                    let (undo, redo) = ws.undo_redo_labels();
                    // Ctrl+Z also steps back inside a mask in progress: always offered.
                    let undo = undo.map_or_else(
                        || "Undo (Ctrl+Z)".to_owned(),
                        |u| format!("Undo {u} (Ctrl+Z)"),
                    );
                    let redo = redo.map(|r| format!("Redo {r} (Ctrl+Shift+Z)"));
                    if ui.button(undo).clicked() {
                        ws.run_action(&ctx, Action::Undo);
                    }
                    let has_redo = redo.is_some();
                    let redo = redo.unwrap_or_else(|| "Redo (Ctrl+Shift+Z)".into());
                    if ui.add_enabled(has_redo, egui::Button::new(redo)).clicked() {
                        ws.run_action(&ctx, Action::Redo);
                    }
                });
            }
            ui.menu_button("View", |ui| {
                ui.label("Interface scale (Ctrl + / Ctrl −)");
                for scale in [1.0, 1.25, 1.5, 2.0] {
                    let current = (ctx.zoom_factor() - scale).abs() < 1e-3;
                    if ui
                        .radio(current, format!("{:.0} %", 100.0 * scale))
                        .clicked()
                    {
                        ctx.set_zoom_factor(scale);
                    }
                }
            });
            ui.menu_button("Help", |ui| {
                if ui.button("Keyboard shortcuts (F1)").clicked() {
                    self.show_help = true;
                }
            });
        });
        self.remember_ui_scale(&ctx);
    }

    /// Keeps the interface scale (set from the View menu or egui's Ctrl +/− zoom) in the
    /// settings, so the next start uses it.
    fn remember_ui_scale(&mut self, ctx: &egui::Context) {
        let zoom = ctx.zoom_factor().clamp(MIN_UI_SCALE, MAX_UI_SCALE);
        if (zoom - self.settings.ui_scale).abs() > 1e-3 {
            self.settings.ui_scale = zoom;
            self.save_settings();
        }
    }

    fn close_prompt(&mut self, ctx: &egui::Context) {
        let close_requested = ctx.input(|i| i.viewport().close_requested());
        let writing = self.workspace().is_some_and(Workspace::is_writing);
        if close_requested && writing {
            ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
            self.exit = Exit::AfterWrite;
            return;
        }
        if matches!(self.exit, Exit::AfterWrite) && !writing {
            // Asks again: the unsaved-changes check below runs on that request.
            self.exit = Exit::Idle;
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
        let dirty = self.workspace().is_some_and(Workspace::is_dirty);
        if close_requested && dirty && !matches!(self.exit, Exit::Closing) {
            ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
            self.exit = Exit::Asking(Leave::Quit);
        } else if close_requested && let Some(ws) = self.workspace_mut() {
            // A clean exit leaves no autosave behind to be offered as crash recovery.
            ws.clear_autosave();
        }
        match std::mem::replace(&mut self.exit, Exit::Idle) {
            Exit::Saving(leave) if writing => {
                egui::Modal::new(egui::Id::unique("saving")).show(ctx, |ui| {
                    ui.horizontal(|ui| {
                        ui.spinner();
                        ui.label("Saving…");
                    });
                });
                self.exit = Exit::Saving(leave);
            }
            Exit::Saving(leave) if !dirty => self.proceed(ctx, leave),
            // The save failed (the status line says why): ask again.
            Exit::Saving(leave) | Exit::Asking(leave) => self.ask_about_unsaved(ctx, leave),
            other => self.exit = other,
        }
    }

    /// The unsaved-changes prompt before `leave`: save and go on, discard and go on, or
    /// keep working.
    fn ask_about_unsaved(&mut self, ctx: &egui::Context, leave: Leave) {
        let verb = match leave {
            Leave::Quit => "quit",
            Leave::Open(_) => "open",
        };
        let mut go = false;
        let mut stay = false;
        let mut saving = false;
        let modal = egui::Modal::new(egui::Id::unique("unsaved")).show(ctx, |ui| {
            ui.heading("Unsaved changes");
            ui.label("The labels changed since the last save.");
            ui.horizontal(|ui| {
                if ui.button(format!("Save and {verb}")).clicked()
                    && let Some(ws) = self.workspace_mut()
                {
                    ws.save(false, ctx);
                    saving = ws.is_writing();
                }
                if ui.button(format!("Discard and {verb}")).clicked() {
                    if let Some(ws) = self.workspace_mut() {
                        ws.clear_autosave();
                    }
                    go = true;
                }
                stay = ui.button("Keep working").clicked();
            });
        });
        if stay || modal.should_close() {
            return;
        }
        if go {
            self.proceed(ctx, leave);
        } else if saving {
            self.exit = Exit::Saving(leave);
        } else {
            self.exit = Exit::Asking(leave);
        }
    }

    /// Quits, or opens the request, once the workspace is saved or deliberately discarded.
    fn proceed(&mut self, ctx: &egui::Context, leave: Leave) {
        match leave {
            Leave::Quit => {
                self.exit = Exit::Closing;
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            }
            Leave::Open(request) => {
                // The old workspace is saved or deliberately discarded: replace it.
                self.open(ctx, request);
            }
        }
    }
}

/// Where leaving the workspace stands: one state instead of flags that could contradict
/// each other.
enum Exit {
    /// Nothing pending.
    Idle,
    /// The window was closed while an autosave or export was being written: close once
    /// it is done (quitting would kill the writer).
    AfterWrite,
    /// The unsaved-changes prompt is up before this.
    Asking(Leave),
    /// "Save and quit/open" was chosen: go on once that save has been written.
    Saving(Leave),
    /// The prompt was answered: the window closes for good.
    Closing,
}

/// What the unsaved-changes prompt stands between.
enum Leave {
    /// Closing the window.
    Quit,
    /// Opening another scene, project or the demo over the current workspace.
    Open(OpenRequest),
}

impl eframe::App for AshlarApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let start = std::time::Instant::now();
        self.frame(ui);
        if let Some(log) = &mut self.frame_log {
            log.frame(start);
        }
    }
}

impl AshlarApp {
    /// One frame of the app.
    fn frame(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        self.poll_loading(&ctx);
        self.global_keys(&ctx);
        if let Some(path) =
            ctx.input(|i| i.raw.dropped_files.first().map(|f| f.path().to_path_buf()))
        {
            self.options.open = Some(OpenRequest::Scene(path));
        }
        if let Some(request) = self.options.open.take() {
            if self.workspace().is_some_and(Workspace::is_dirty) {
                self.exit = Exit::Asking(Leave::Open(request));
            } else {
                self.open(&ctx, request);
            }
        }
        egui::Panel::top("menu").show(ui, |ui| self.menu_bar(ui));
        let mut choice = None;
        match &mut self.screen {
            Screen::Start { error } => {
                let recent = self.settings.recent.clone();
                let recoverable: Vec<String> = self
                    .recoverable
                    .iter()
                    .map(start_screen::describe_autosave)
                    .collect();
                egui::CentralPanel::default().show(ui, |ui| {
                    choice = start_screen::ui(ui, &recent, &recoverable, error.as_deref());
                });
            }
            Screen::Loading {
                stage,
                fraction,
                preview: Some(preview),
                ..
            } => preview.ui(ui, stage, *fraction, self.gpu.clone()),
            Screen::Loading {
                stage, fraction, ..
            } => {
                egui::CentralPanel::default().show(ui, |ui| {
                    ui.vertical_centered(|ui| {
                        ui.add_space(ui.available_height() * 0.35);
                        ui.heading("Opening…");
                        ui.add(
                            egui::ProgressBar::new(*fraction)
                                .desired_width(360.0)
                                .text(stage.as_str()),
                        );
                        ui.spinner();
                    });
                });
            }
            Screen::Workspace(ws) => ws.ui(ui),
        }
        if let Some(choice) = choice {
            self.open_choice(&ctx, choice);
        }
        help::ui(&ctx, &mut self.show_help);
        self.close_prompt(&ctx);
    }
}
