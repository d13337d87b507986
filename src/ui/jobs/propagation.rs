//! Propagation on a worker thread, wave by wave, with pause and cancel.
//!
//! The worker clones the cloud (positions, colours, normals), seeds it with the labels to
//! keep (hand-set points), and runs [`propagate`]. Its progress callback sees every growth
//! wave: the first message carries every labelled point's class (the projected labels
//! plus wave 1), later ones only the points the wave added, so the 3D view uploads a
//! small range per wave and the user watches the labels spread. While paused the callback
//! blocks on a condition variable; cancel makes it return `Break` (finished waves stay).

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, channel};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

use crate::algo::propagate::{PropagateParams, PropagateProgress, PropagateReport, propagate};
use crate::io::pixel_index::read_scene_image_index;
use crate::model::{PointLabels, Scene};

use crate::ui::state::document::{ImageAnnotation, masked_images};

/// Pause and cancel switches shared with the worker.
#[derive(Debug, Default)]
pub struct Control {
    paused: Mutex<bool>,
    resume: Condvar,
    cancel: AtomicBool,
}

impl Control {
    /// Pauses or resumes the growth.
    pub fn set_paused(&self, paused: bool) {
        if let Ok(mut p) = self.paused.lock() {
            *p = paused;
        }
        self.resume.notify_all();
    }

    /// Whether the growth is paused.
    pub fn is_paused(&self) -> bool {
        self.paused.lock().is_ok_and(|p| *p)
    }

    /// Stops the run after the photo being mapped or the wave being grown (also ends a
    /// pause).
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::SeqCst);
        self.set_paused(false);
    }

    /// Blocks while paused; `Break` once cancelled.
    fn checkpoint(&self) -> ControlFlow<()> {
        if let Ok(mut paused) = self.paused.lock() {
            while *paused && !self.cancel.load(Ordering::SeqCst) {
                match self.resume.wait(paused) {
                    Ok(p) => paused = p,
                    Err(_) => break,
                }
            }
        }
        if self.cancel.load(Ordering::SeqCst) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
}

/// What the worker reports.
pub enum PropagationMessage {
    /// `done` of `total` photos' masks mapped onto the cloud.
    Mapping {
        /// Photos mapped.
        done: usize,
        /// Photos to map.
        total: usize,
    },
    /// A growth wave finished.
    Wave {
        /// Wave number, from 1.
        wave: usize,
        /// Points whose class changed with their new class; for wave 1 every labelled point.
        changed: Vec<(u32, u16)>,
        /// Members per class after the wave, `(class, count)`.
        class_counts: Vec<(u16, usize)>,
        /// Estimated fraction of the growth done (`None`: no estimate yet).
        estimate: Option<f32>,
    },
    /// Propagation ended: the final labels and report, or why it failed.
    Done(Result<Box<(PointLabels, PropagateReport)>, String>),
}

/// A running propagation.
pub struct PropagationJob {
    /// Messages from the worker.
    pub messages: Receiver<PropagationMessage>,
    /// Its switches.
    pub control: Arc<Control>,
}

/// The inputs the worker needs, owned (the UI keeps editing its own copies).
pub struct PropagationInput {
    /// The scene (cloud and cameras).
    pub scene: Arc<Scene>,
    /// Per-image annotations, scene order.
    pub annotations: Vec<Option<ImageAnnotation>>,
    /// Labels to start from.
    pub seed: PointLabels,
    /// Growth settings.
    pub params: PropagateParams,
    /// Shortest time a wave is shown, so fast growth stays watchable.
    pub min_wave: Duration,
}

impl PropagationJob {
    /// Starts the worker; `wake` is called after every message (`request_repaint`).
    pub fn spawn(
        input: PropagationInput,
        wake: impl Fn() + Send + 'static,
    ) -> std::io::Result<Self> {
        let control = Arc::new(Control::default());
        let (tx, messages) = channel();
        let worker_control = control.clone();
        std::thread::Builder::new()
            .name("ashlar-propagate".into())
            .spawn(move || {
                let result = run(&input, &worker_control, &mut |m| {
                    let _ = tx.send(m);
                    wake();
                });
                let _ = tx.send(PropagationMessage::Done(result.map(Box::new)));
                wake();
            })?;
        Ok(Self { messages, control })
    }
}

fn run(
    input: &PropagationInput,
    control: &Control,
    send: &mut dyn FnMut(PropagationMessage),
) -> Result<(PointLabels, PropagateReport), String> {
    let Some(cloud) = input.scene.cloud.as_ref() else {
        return Err("the scene has no point cloud to propagate into".into());
    };
    let mut cloud = cloud.clone();
    cloud.labels = input.seed.clone();
    // Images synthesized from scans map their masks through their pixel ↔ point index.
    let indices = input
        .annotations
        .iter()
        .zip(&input.scene.images)
        .filter(|(a, _)| a.as_ref().is_some_and(ImageAnnotation::is_labeled))
        .map(|(_, image)| read_scene_image_index(&input.scene, image, cloud.len()))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| e.to_string())?;
    let mut images = masked_images(&input.annotations, &input.scene);
    for (image, index) in images.iter_mut().zip(&indices) {
        image.pixel_index = index.as_ref();
    }
    if images.is_empty() {
        return Err("no photo is labelled yet: accept a mask first".into());
    }
    let mut last = Instant::now();
    let report = propagate(
        &mut cloud,
        &images,
        &input.scene.labels,
        &input.params,
        |progress| {
            let wave = match progress {
                PropagateProgress::Mapping { done, total } => {
                    send(PropagationMessage::Mapping { done, total });
                    return control.checkpoint();
                }
                PropagateProgress::Wave(wave) => wave,
            };
            let changed = if wave.wave == 1 {
                wave.labels
                    .class
                    .iter()
                    .enumerate()
                    .filter(|(_, c)| **c != 0)
                    .map(|(i, &c)| (i as u32, c))
                    .collect()
            } else {
                wave.added
                    .iter()
                    .map(|&i| (i, wave.labels.class[i as usize]))
                    .collect()
            };
            send(PropagationMessage::Wave {
                wave: wave.wave,
                changed,
                class_counts: wave
                    .class_counts
                    .iter()
                    .map(|c| (c.class, c.points))
                    .collect(),
                estimate: wave.estimate,
            });
            if let Some(rest) = input.min_wave.checked_sub(last.elapsed()) {
                std::thread::sleep(rest);
            }
            last = Instant::now();
            control.checkpoint()
        },
    )
    .map_err(|e| e.to_string())?;
    Ok((cloud.labels, report))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pause_blocks_until_resumed_and_cancel_breaks() {
        let control = Arc::new(Control::default());
        control.set_paused(true);
        let worker = {
            let control = control.clone();
            std::thread::spawn(move || control.checkpoint())
        };
        std::thread::sleep(Duration::from_millis(50));
        assert!(!worker.is_finished(), "a paused checkpoint must block");
        control.set_paused(false);
        assert_eq!(worker.join().unwrap(), ControlFlow::Continue(()));
        control.cancel();
        assert_eq!(control.checkpoint(), ControlFlow::Break(()));
    }
}
