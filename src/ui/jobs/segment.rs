//! The segmentation worker: prompts go to a background thread so the UI never waits for
//! the segmenter (the weight-free one takes ~100 ms per prompt, SAM's encoder seconds).
//!
//! The worker first loads its backend (SAM's ONNX models take seconds) and answers
//! [`SegmentReply::Ready`]; requests sent meanwhile wait in its queue. With SAM, selecting
//! a photo sends [`SegmentRequest::Prepare`]; the worker runs the image encoder and
//! answers [`SegmentReply::Prepared`], and the UI shows "preparing image" until then. Prompts queued behind a newer prompt are skipped: only the latest one of a
//! burst of clicks is segmented.

use std::sync::Arc;
use std::sync::mpsc::{Receiver, Sender, TryRecvError, channel};

use image::RgbImage;

use crate::algo::segment::classic::ClassicSegmenter;
use crate::algo::segment::{Prompt, ScoredMask, Segmenter};

/// A segmenter as the worker drives it.
pub trait PromptBackend: Send {
    /// Shown in the tool panel ("SAM", "weight-free").
    fn name(&self) -> &'static str;
    /// Does the per-image work ahead of the first prompt (SAM's encoder); may take seconds.
    fn prepare(&mut self, image: &Arc<RgbImage>) -> Result<(), String>;
    /// Candidate masks for a prompt, best first.
    fn segment(
        &mut self,
        image: &Arc<RgbImage>,
        prompt: &Prompt,
    ) -> Result<Vec<ScoredMask>, String>;
}

/// The weight-free segmenter (no per-image preparation).
pub struct ClassicBackend(pub ClassicSegmenter);

impl PromptBackend for ClassicBackend {
    fn name(&self) -> &'static str {
        "weight-free"
    }
    fn prepare(&mut self, _image: &Arc<RgbImage>) -> Result<(), String> {
        Ok(())
    }
    fn segment(
        &mut self,
        image: &Arc<RgbImage>,
        prompt: &Prompt,
    ) -> Result<Vec<ScoredMask>, String> {
        self.0.segment(image, prompt).map_err(|e| e.to_string())
    }
}

/// SAM through ONNX Runtime.
#[cfg(feature = "sam")]
pub struct SamBackend(pub crate::inference::SamSegmenter);

#[cfg(feature = "sam")]
impl PromptBackend for SamBackend {
    fn name(&self) -> &'static str {
        "SAM"
    }
    fn prepare(&mut self, image: &Arc<RgbImage>) -> Result<(), String> {
        self.0.embed(image).map(|_| ()).map_err(|e| e.to_string())
    }
    fn segment(
        &mut self,
        image: &Arc<RgbImage>,
        prompt: &Prompt,
    ) -> Result<Vec<ScoredMask>, String> {
        self.0.segment(image, prompt).map_err(|e| e.to_string())
    }
}

/// The best backend available: SAM when built with `sam` and models are configured
/// (`ASHLAR_SAM_ENCODER` / `ASHLAR_SAM_DECODER`), else the weight-free segmenter. The
/// second value says why SAM is not used, if it was asked for and failed.
pub fn default_backend() -> (Box<dyn PromptBackend>, Option<String>) {
    #[cfg(feature = "sam")]
    {
        use crate::inference::{SamError, SamModelPaths, SamSegmenter};
        match SamModelPaths::resolve(None, None).and_then(|p| SamSegmenter::load(&p)) {
            Ok(sam) => return (Box::new(SamBackend(sam)), None),
            Err(SamError::NotConfigured) => {}
            Err(e) => {
                return (
                    Box::new(ClassicBackend(ClassicSegmenter::default())),
                    Some(format!(
                        "SAM unavailable ({e}); using the weight-free segmenter"
                    )),
                );
            }
        }
    }
    (Box::new(ClassicBackend(ClassicSegmenter::default())), None)
}

/// What the UI asks the worker.
pub enum SegmentRequest {
    /// Get ready for prompts on this image.
    Prepare {
        /// Scene image index.
        image: usize,
        /// Its pixels.
        pixels: Arc<RgbImage>,
    },
    /// Segment a prompt.
    Segment {
        /// The prompt session's request id.
        id: u64,
        /// Its pixels.
        pixels: Arc<RgbImage>,
        /// The prompt.
        prompt: Prompt,
    },
}

/// What the worker answers.
pub enum SegmentReply {
    /// The backend is loaded: its name, and why SAM is not used if it was asked for.
    Ready {
        /// The backend's name.
        backend: &'static str,
        /// The warning, if any.
        warning: Option<String>,
    },
    /// The image is ready (or failed to prepare: the message says why).
    Prepared {
        /// Scene image index.
        image: usize,
        /// The failure, if any.
        error: Option<String>,
    },
    /// Masks for request `id`.
    Masks {
        /// The request id.
        id: u64,
        /// The candidates or the reason there are none.
        result: Result<Vec<ScoredMask>, String>,
    },
}

/// The handle the UI keeps: send requests, poll replies.
pub struct SegmentWorker {
    requests: Sender<SegmentRequest>,
    replies: Receiver<SegmentReply>,
}

impl SegmentWorker {
    /// Starts the worker thread around `backend`; `wake` is called after every reply (the
    /// UI passes `request_repaint`).
    pub fn spawn(
        backend: Box<dyn PromptBackend>,
        wake: impl Fn() + Send + 'static,
    ) -> std::io::Result<Self> {
        Self::spawn_loading(move || (backend, None), wake)
    }

    /// Starts the worker thread, which first runs `load` (e.g. [`default_backend`], which
    /// reads SAM's models) and answers [`SegmentReply::Ready`].
    pub fn spawn_loading(
        load: impl FnOnce() -> (Box<dyn PromptBackend>, Option<String>) + Send + 'static,
        wake: impl Fn() + Send + 'static,
    ) -> std::io::Result<Self> {
        let (requests, inbox) = channel::<SegmentRequest>();
        let (outbox, replies) = channel();
        std::thread::Builder::new()
            .name("ashlar-segment".into())
            .spawn(move || {
                let (mut backend, warning) = load();
                let ready = SegmentReply::Ready {
                    backend: backend.name(),
                    warning,
                };
                if outbox.send(ready).is_err() {
                    return;
                }
                wake();
                while let Ok(mut request) = inbox.recv() {
                    // Skip requests superseded by newer ones of the same kind already queued
                    // (a newer prompt; the photo paged to after this one).
                    loop {
                        match inbox.try_recv() {
                            Ok(next)
                                if std::mem::discriminant(&next)
                                    == std::mem::discriminant(&request) =>
                            {
                                request = next;
                            }
                            Ok(next) => {
                                if !serve(&mut *backend, request, &outbox) {
                                    return;
                                }
                                request = next;
                            }
                            Err(TryRecvError::Empty) => break,
                            Err(TryRecvError::Disconnected) => break,
                        }
                    }
                    if !serve(&mut *backend, request, &outbox) {
                        return;
                    }
                    wake();
                }
            })?;
        Ok(Self { requests, replies })
    }

    /// Queues a request (ignored if the worker is gone).
    pub fn send(&self, request: SegmentRequest) {
        let _ = self.requests.send(request);
    }

    /// The replies that arrived since the last call.
    pub fn poll(&self) -> Vec<SegmentReply> {
        self.replies.try_iter().collect()
    }
}

fn serve(
    backend: &mut dyn PromptBackend,
    request: SegmentRequest,
    outbox: &Sender<SegmentReply>,
) -> bool {
    let reply = match request {
        SegmentRequest::Prepare { image, pixels } => SegmentReply::Prepared {
            image,
            error: backend.prepare(&pixels).err(),
        },
        SegmentRequest::Segment { id, pixels, prompt } => SegmentReply::Masks {
            id,
            result: backend.segment(&pixels, &prompt),
        },
    };
    outbox.send(reply).is_ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;

    #[test]
    fn the_worker_segments_a_click_in_the_background() {
        // A dark square on a light background: the click inside must give a mask that
        // covers the square (40 × 40 = 1600 px) and little else.
        let image = RgbImage::from_fn(120, 90, |x, y| {
            if (40..80).contains(&x) && (25..65).contains(&y) {
                Rgb([40, 60, 50])
            } else {
                Rgb([220, 210, 190])
            }
        });
        let worker =
            SegmentWorker::spawn(Box::new(ClassicBackend(ClassicSegmenter::default())), || {})
                .unwrap();
        let Ok(SegmentReply::Ready { backend, warning }) = worker.replies.recv() else {
            panic!("the worker says first which backend it loaded");
        };
        assert_eq!((backend, warning), ("weight-free", None));
        worker.send(SegmentRequest::Segment {
            id: 7,
            pixels: Arc::new(image),
            prompt: Prompt::click(60.0, 45.0, true),
        });
        let reply = worker.replies.recv().unwrap();
        let SegmentReply::Masks { id, result } = reply else {
            panic!("expected masks");
        };
        assert_eq!(id, 7);
        let best = &result.unwrap()[0].mask;
        let square = crate::model::Mask::from_fn(120, 90, |x, y| {
            (40..80).contains(&x) && (25..65).contains(&y)
        });
        assert!(best.iou(&square) > 0.9, "IoU {}", best.iou(&square));
    }

    #[test]
    fn the_backend_loads_on_the_worker_while_requests_wait() {
        // The loader blocks until released: spawning returns at once (the UI thread never
        // waits for SAM's models), a request sent meanwhile waits, and the first reply
        // names the loaded backend with its warning.
        let (release, gate) = channel::<()>();
        let worker = SegmentWorker::spawn_loading(
            move || {
                gate.recv().unwrap();
                let backend: Box<dyn PromptBackend> =
                    Box::new(ClassicBackend(ClassicSegmenter::default()));
                (backend, Some("SAM unavailable".to_owned()))
            },
            || {},
        )
        .unwrap();
        let image = Arc::new(RgbImage::from_pixel(40, 30, Rgb([200, 200, 200])));
        worker.send(SegmentRequest::Prepare {
            image: 3,
            pixels: image,
        });
        assert!(
            worker.poll().is_empty(),
            "nothing answers before the backend is loaded"
        );
        release.send(()).unwrap();
        let Ok(SegmentReply::Ready { backend, warning }) = worker.replies.recv() else {
            panic!("Ready comes first");
        };
        assert_eq!(
            (backend, warning.as_deref()),
            ("weight-free", Some("SAM unavailable"))
        );
        let Ok(SegmentReply::Prepared {
            image: 3,
            error: None,
        }) = worker.replies.recv()
        else {
            panic!("then the queued request");
        };
    }
}
