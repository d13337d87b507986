//! Segmentation in the workspace: the tool settings, the active class, the mask in
//! progress ([`PromptSession`]) and the segmenter worker (SAM or the weight-free one).

use std::sync::Arc;

use image::RgbImage;

use crate::model::labels::class_id;
use crate::ui::image_view::ViewEvent;
use crate::ui::jobs::segment::{SegmentReply, SegmentRequest, SegmentWorker, default_backend};
use crate::ui::state::prompt::PromptSession;
use crate::ui::tools::ToolSettings;

/// The segmentation state of a workspace.
pub struct Segmentation {
    /// Tool, brush size, overlay switches.
    pub tools: ToolSettings,
    /// The class the next accepted mask gets.
    pub active_class: u16,
    /// The mask in progress, if any.
    pub prompt: Option<PromptSession>,
    worker: Option<SegmentWorker>,
    /// The loaded segmenter's name (`None` while the worker loads it).
    backend: Option<&'static str>,
    /// The photo the segmenter is ready for (SAM encodes each photo once first).
    pub prepared: Option<usize>,
}

/// What a segmenter message changed, for the workspace to show.
pub enum Update {
    /// A status line.
    Status(String),
    /// The mask in progress changed.
    Mask(String),
}

impl Segmentation {
    /// Starts the segmenter worker, which loads the segmenter off the UI thread (`wake`
    /// repaints the UI when it answers; a warning that SAM could not be set up comes as
    /// a status update).
    pub fn start(wake: impl Fn() + Send + 'static) -> Self {
        Self {
            tools: ToolSettings::default(),
            active_class: class_id::LICHEN,
            prompt: None,
            worker: SegmentWorker::spawn_loading(default_backend, wake).ok(),
            backend: None,
            prepared: None,
        }
    }

    /// The segmenter's name for the status bar.
    pub fn backend(&self) -> &'static str {
        match (&self.worker, self.backend) {
            (None, _) => "none",
            (Some(_), None) => "loading…",
            (Some(_), Some(name)) => name,
        }
    }

    /// Whether a prompt waits for its mask.
    pub fn pending(&self) -> bool {
        self.prompt.as_ref().is_some_and(|p| p.pending.is_some())
    }

    /// Photo `index` (with `pixels`) came on screen: a mask in progress on another photo is
    /// dropped, and SAM starts encoding this one (`None`: it could not be decoded).
    pub fn photo_shown(&mut self, index: usize, pixels: Option<Arc<RgbImage>>) {
        if self.prompt.as_ref().is_some_and(|p| p.image != index) {
            self.prompt = None;
        }
        let Some(pixels) = pixels else {
            return;
        };
        // Until the backend is loaded it may be SAM: the worker prepares once it is.
        match self
            .worker
            .as_ref()
            .filter(|_| self.backend.is_none_or(|b| b == "SAM"))
        {
            Some(worker) => {
                self.prepared = None;
                worker.send(SegmentRequest::Prepare {
                    image: index,
                    pixels,
                });
            }
            None => self.prepared = Some(index),
        }
    }

    /// Applies a gesture on photo `image` of `size`; `pixels` gives the photo when the
    /// gesture asks the segmenter. The status line's message, if any.
    pub fn apply(
        &mut self,
        image: usize,
        size: (u32, u32),
        event: ViewEvent,
        pixels: impl FnOnce() -> Result<Arc<RgbImage>, String>,
    ) -> Option<String> {
        let radius = self.tools.brush_radius_px;
        if self.prompt.as_ref().is_none_or(|p| p.image != image) {
            self.prompt = Some(PromptSession::new(image, size));
        }
        let session = self.prompt.as_mut()?;
        let request = match event {
            ViewEvent::Click { at, positive } => session.click(at[0], at[1], positive),
            ViewEvent::Box(a, b) => session.drag_box(a, b),
            ViewEvent::Stroke { points, add } => {
                session.stroke(&points, radius, add);
                None
            }
            ViewEvent::Lasso { vertices, add } => {
                session.lasso(&vertices, add);
                None
            }
        };
        let (id, prompt) = request?;
        Some(match (pixels(), &self.worker) {
            (Ok(pixels), Some(worker)) => {
                worker.send(SegmentRequest::Segment { id, pixels, prompt });
                "segmenting…".into()
            }
            (Err(e), _) => e,
            (_, None) => "no segmenter is running".into(),
        })
    }

    /// Takes the segmenter's answers; `current` is the photo on screen.
    pub fn poll(&mut self, current: usize) -> Vec<Update> {
        let replies = self.worker.as_ref().map(|w| w.poll()).unwrap_or_default();
        let mut updates = Vec::new();
        for reply in replies {
            match reply {
                SegmentReply::Ready { backend, warning } => {
                    self.backend = Some(backend);
                    updates.extend(warning.map(Update::Status));
                }
                SegmentReply::Prepared { image, error } => {
                    if let Some(e) = error {
                        updates.push(Update::Status(format!(
                            "SAM could not prepare the photo: {e}"
                        )));
                    }
                    if image == current {
                        self.prepared = Some(image);
                    }
                }
                SegmentReply::Masks { id, result } => {
                    let Some(prompt) = self.prompt.as_mut() else {
                        continue;
                    };
                    match result {
                        Ok(masks) => {
                            if prompt.receive(id, masks) {
                                let n = prompt.candidates.len();
                                let area = prompt.mask.as_ref().map_or(0, |m| m.area());
                                updates.push(Update::Mask(format!(
                                    "mask of {area} px ({n} candidates, Tab cycles) — Enter accepts, Esc cancels"
                                )));
                            }
                        }
                        Err(e) => {
                            prompt.fail(id);
                            updates.push(Update::Status(format!("segmentation failed: {e}")));
                        }
                    }
                }
            }
        }
        updates
    }
}
