//! The seeds' metrics on two results of the same kind (SPEC §9), as the numbers
//! `ashlar evaluate` prints, writes as JSON (`docs/evaluate-json.md`) and draws in its
//! report: [`clouds`] (annotated clouds), [`masks`] (masks folders), [`damage`] (damage
//! tables), [`glass`] (glass tables). Each comparison is a serializable struct; the counting itself is
//! [`super::metrics`].

pub mod clouds;
pub mod damage;
pub mod glass;
pub mod masks;
pub mod matching;

use serde::Serialize;

use super::metrics::{Confusion, ObjectScores};
use crate::model::LabelSet;

/// One comparison's result, whichever the inputs were; the JSON of each carries its
/// `kind`.
#[derive(Clone, Debug, Serialize, PartialEq)]
#[serde(untagged)]
pub enum Evaluation {
    /// Two annotated clouds.
    Clouds(clouds::CloudEvaluation),
    /// Two masks folders.
    Masks(masks::MaskEvaluation),
    /// Two damage tables.
    Damage(Box<damage::DamageEvaluation>),
    /// Two glass tables.
    Glass(glass::GlassEvaluation),
}

/// IoU at which a predicted object counts as finding a true one (seed 000 §4).
pub const OBJECT_IOU: f64 = 0.5;

/// One class's line of the table.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ClassScore {
    /// Class id.
    pub id: u16,
    /// Class name (`class <id>` when the class list has none).
    pub name: String,
    /// Intersection over union.
    pub iou: f64,
    /// Share of the points predicted as the class that truly are.
    pub precision: f64,
    /// Share of the class's true points predicted as it.
    pub recall: f64,
    /// True points of the class.
    pub support: usize,
}

/// What every per-class comparison gives, from its confusion matrix.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ClassFigures {
    /// Per class present in either (ids ≠ 0), ascending.
    pub classes: Vec<ClassScore>,
    /// Mean IoU over `classes`.
    pub miou: f64,
    /// Share of the compared points or pixels whose class equals the truth (unlabeled
    /// included).
    pub overall_accuracy: f64,
    /// Class ids of the matrix's rows (truth) and columns (prediction), 0 included.
    pub confusion_classes: Vec<u16>,
    /// `confusion[t][p]`: points or pixels of true class `confusion_classes[t]` predicted
    /// as `confusion_classes[p]`.
    pub confusion: Vec<Vec<usize>>,
}

impl ClassFigures {
    /// The figures of `confusion`, classes named from `labels` (`class <id>` otherwise).
    pub fn of(confusion: Confusion, labels: &LabelSet) -> Self {
        let classes = confusion
            .classes
            .iter()
            .filter(|&&c| c != 0)
            .map(|&id| {
                let counts = confusion.class(id);
                ClassScore {
                    id,
                    name: class_name(labels, id),
                    iou: counts.iou(),
                    precision: counts.precision(),
                    recall: counts.recall(),
                    support: counts.support(),
                }
            })
            .collect();
        Self {
            classes,
            miou: confusion.mean_iou(),
            overall_accuracy: confusion.accuracy(),
            confusion_classes: confusion.classes,
            confusion: confusion.counts,
        }
    }
}

/// A class's name in `labels`, else `class <id>` (0: `unlabeled`).
pub fn class_name(labels: &LabelSet, id: u16) -> String {
    match labels.get(id) {
        Some(c) => c.name.clone(),
        None if id == 0 => "unlabeled".to_owned(),
        None => format!("class {id}"),
    }
}

/// Objects (instances) found.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ObjectSummary {
    /// The IoU at which an object counts as found.
    pub iou_threshold: f64,
    /// Matched predicted objects over all predicted ones.
    pub precision: f64,
    /// Matched true objects over all true ones.
    pub recall: f64,
    /// True objects.
    pub true_objects: usize,
    /// Predicted objects.
    pub predicted_objects: usize,
    /// Per true object: its id, its best IoU and the predicted id that gives it (0: none).
    pub objects: Vec<ObjectScore>,
}

impl ObjectSummary {
    /// The summary of `scores`, found at [`OBJECT_IOU`].
    pub fn of(scores: &ObjectScores) -> Self {
        Self {
            iou_threshold: OBJECT_IOU,
            precision: scores.precision(),
            recall: scores.recall(),
            true_objects: scores.objects.len(),
            predicted_objects: scores.predicted,
            objects: scores
                .objects
                .iter()
                .map(|&(id, iou, predicted)| ObjectScore { id, iou, predicted })
                .collect(),
        }
    }
}

/// One true object.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ObjectScore {
    /// True instance id.
    pub id: u32,
    /// Best IoU with a predicted object.
    pub iou: f64,
    /// The predicted instance of that IoU (0: none overlaps).
    pub predicted: u32,
}
