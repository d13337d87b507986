//! One undo stack for the whole app: image label edits and 3D label edits alike.
//!
//! An [`Edit`] stores only what changed, as sparse [`Diff`]s (the changed indices with
//! their values before and after), never whole-image or whole-cloud copies: accepting a
//! 40 000-pixel mask on a 12 MP photo costs ~400 kB, relabelling 5 000 points ~100 kB.
//! Undo writes the `before` values back, redo the `after` values; a new edit clears the
//! redo stack, and the stack keeps at most [`UndoStack::limit`] edits.

use crate::algo::summary::PropagationSummary;
use crate::model::{LabelSource, PointLabels};

use super::document::Document;

/// The changed entries of one array: `values[indices[k]]` went from `before[k]` to `after[k]`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Diff<T> {
    /// Changed positions, ascending.
    pub indices: Vec<u32>,
    /// Their values before the edit.
    pub before: Vec<T>,
    /// Their values after the edit.
    pub after: Vec<T>,
}

impl<T: Copy + PartialEq> Diff<T> {
    /// The entries where `before` and `after` differ (both must have the same length).
    pub fn between(before: &[T], after: &[T]) -> Self {
        let mut diff = Self {
            indices: Vec::new(),
            before: Vec::new(),
            after: Vec::new(),
        };
        for (i, (b, a)) in before.iter().zip(after).enumerate() {
            if b != a {
                diff.indices.push(i as u32);
                diff.before.push(*b);
                diff.after.push(*a);
            }
        }
        diff
    }

    /// Whether nothing changed.
    pub fn is_empty(&self) -> bool {
        self.indices.is_empty()
    }

    /// Writes the `before` (undo) or `after` (redo) values into `values`.
    pub fn apply(&self, values: &mut [T], undo: bool) {
        let source = if undo { &self.before } else { &self.after };
        for (&i, &v) in self.indices.iter().zip(source) {
            if let Some(slot) = values.get_mut(i as usize) {
                *slot = v;
            }
        }
    }

    /// The smallest index range covering every change (for incremental GPU uploads).
    pub fn span(&self) -> Option<std::ops::Range<usize>> {
        let first = *self.indices.first()? as usize;
        let last = *self.indices.last()? as usize;
        Some(first..last + 1)
    }
}

/// Which per-pixel layer of an image an edit touched.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layer {
    /// The class ids.
    Classes,
    /// The instance ids.
    Instances,
}

/// A change to one image's labels.
#[derive(Clone, Debug, PartialEq)]
pub struct PixelEdit {
    /// Index of the image in the scene.
    pub image: usize,
    /// The layer.
    pub layer: Layer,
    /// The changed pixels (row-major indices).
    pub diff: Diff<u16>,
}

/// A change to the cloud's label columns.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PointEdit {
    /// Class ids.
    pub class: Diff<u16>,
    /// Instance ids.
    pub instance: Diff<u32>,
    /// Label sources.
    pub source: Diff<LabelSource>,
    /// Confidences.
    pub confidence: Diff<f32>,
}

impl PointEdit {
    /// The changes from `before` to `after` (same lengths).
    pub fn between(before: &PointLabels, after: &PointLabels) -> Self {
        Self {
            class: Diff::between(&before.class, &after.class),
            instance: Diff::between(&before.instance, &after.instance),
            source: Diff::between(&before.source, &after.source),
            confidence: Diff::between(&before.confidence, &after.confidence),
        }
    }

    /// Whether no column changed.
    pub fn is_empty(&self) -> bool {
        self.class.is_empty()
            && self.instance.is_empty()
            && self.source.is_empty()
            && self.confidence.is_empty()
    }

    /// The index range covering every changed point.
    pub fn span(&self) -> Option<std::ops::Range<usize>> {
        [
            self.class.span(),
            self.instance.span(),
            self.source.span(),
            self.confidence.span(),
        ]
        .into_iter()
        .flatten()
        .reduce(|a, b| a.start.min(b.start)..a.end.max(b.end))
    }

    fn apply(&self, labels: &mut PointLabels, undo: bool) {
        self.class.apply(&mut labels.class, undo);
        self.instance.apply(&mut labels.instance, undo);
        self.source.apply(&mut labels.source, undo);
        self.confidence.apply(&mut labels.confidence, undo);
    }
}

/// One user action as the undo stack sees it (may touch images, points and the instance
/// counter together).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Edit {
    /// What the user did, for the status bar and the Edit menu ("accept lichen", …).
    pub label: String,
    /// Image label changes.
    pub pixels: Vec<PixelEdit>,
    /// Point label changes.
    pub points: Option<PointEdit>,
    /// The next free instance id before and after.
    pub next_instance: Option<(u32, u32)>,
    /// A photo marked as annotated in part (`true`) or completely, by this edit.
    pub partial: Option<(usize, bool)>,
    /// The seed 002 Table 2 of the propagation this edit applied, shown while it is.
    pub summary: Option<PropagationSummary>,
}

impl Edit {
    /// Whether the edit changes nothing (such edits are not recorded).
    pub fn is_empty(&self) -> bool {
        self.pixels.iter().all(|p| p.diff.is_empty())
            && self.points.as_ref().is_none_or(PointEdit::is_empty)
            && self.next_instance.is_none_or(|(a, b)| a == b)
            && self.partial.is_none()
    }

    /// Applies the edit to `doc` backwards (`undo`) or forwards.
    pub fn apply(&self, doc: &mut Document, undo: bool) {
        for p in &self.pixels {
            if let Some(Some(annotation)) = doc.annotations.get_mut(p.image) {
                let values = match p.layer {
                    Layer::Classes => &mut annotation.classes.values,
                    Layer::Instances => &mut annotation.instances_mut().values,
                };
                p.diff.apply(values, undo);
            }
        }
        if let Some(points) = &self.points {
            points.apply(&mut doc.point_labels, undo);
        }
        if let Some((before, after)) = self.next_instance {
            doc.next_instance = if undo { before } else { after };
        }
        if let Some((image, partial)) = self.partial
            && let Some(Some(annotation)) = doc.annotations.get_mut(image)
        {
            annotation.partial = partial != undo;
        }
    }
}

/// Undo and redo stacks of [`Edit`]s.
#[derive(Clone, Debug)]
pub struct UndoStack {
    undo: Vec<Edit>,
    redo: Vec<Edit>,
    /// Most edits kept.
    pub limit: usize,
}

impl Default for UndoStack {
    fn default() -> Self {
        Self {
            undo: Vec::new(),
            redo: Vec::new(),
            limit: 200,
        }
    }
}

impl UndoStack {
    /// Records an edit already applied to the document; empty edits are dropped.
    pub fn push(&mut self, edit: Edit) -> bool {
        if edit.is_empty() {
            return false;
        }
        self.redo.clear();
        self.undo.push(edit);
        if self.undo.len() > self.limit {
            self.undo.remove(0);
        }
        true
    }

    /// Reverts the last edit; returns it (for the status bar and GPU updates).
    pub fn undo(&mut self, doc: &mut Document) -> Option<&Edit> {
        let edit = self.undo.pop()?;
        edit.apply(doc, true);
        self.redo.push(edit);
        self.redo.last()
    }

    /// Re-applies the last undone edit.
    pub fn redo(&mut self, doc: &mut Document) -> Option<&Edit> {
        let edit = self.redo.pop()?;
        edit.apply(doc, false);
        self.undo.push(edit);
        self.undo.last()
    }

    /// The Table 2 of the latest propagation still applied (`None` after undoing every
    /// propagation).
    pub fn applied_summary(&self) -> Option<&PropagationSummary> {
        self.undo.iter().rev().find_map(|e| e.summary.as_ref())
    }

    /// The label of the edit Ctrl+Z would undo.
    pub fn next_undo(&self) -> Option<&str> {
        self.undo.last().map(|e| e.label.as_str())
    }

    /// The label of the edit Ctrl+Shift+Z would redo.
    pub fn next_redo(&self) -> Option<&str> {
        self.redo.last().map(|e| e.label.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn diff_keeps_only_changed_entries_and_round_trips() {
        let before = [1u16, 2, 3, 4, 5];
        let after = [1u16, 9, 3, 0, 5];
        let diff = Diff::between(&before, &after);
        assert_eq!(diff.indices, vec![1, 3]);
        assert_eq!(diff.before, vec![2, 4]);
        assert_eq!(diff.after, vec![9, 0]);
        assert_eq!(diff.span(), Some(1..4));
        let mut values = after;
        diff.apply(&mut values, true);
        assert_eq!(values, before);
        diff.apply(&mut values, false);
        assert_eq!(values, after);
    }

    #[test]
    fn point_edit_span_covers_all_columns() {
        let mut a = PointLabels::unlabeled(10);
        let b = a.clone();
        a.class[7] = 2;
        a.confidence[2] = 0.5;
        let edit = PointEdit::between(&b, &a);
        assert_eq!(edit.span(), Some(2..8));
        assert!(PointEdit::between(&a, &a).is_empty());
    }
}
