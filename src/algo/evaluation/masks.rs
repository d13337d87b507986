//! Two masks folders: the per-class figures over the pixels of the photos both hold, and
//! instance precision, recall and AP at IoU 0.5, instances matched within each photo.
//! The caller reads the folders and adds the photos one at a time ([`MaskComparison`]).

use serde::Serialize;

use super::{ClassFigures, OBJECT_IOU};
use crate::algo::metrics::{Confusion, ObjectScores, ratio};
use crate::model::LabelSet;

/// Instances of two masks folders.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct InstanceSummary {
    /// The IoU at which a predicted instance counts as finding a true one.
    pub iou_threshold: f64,
    /// Matched predicted instances over all predicted ones.
    pub precision: f64,
    /// Matched true instances over all true ones.
    pub recall: f64,
    /// COCO's 101-point interpolated AP at `iou_threshold`. Masks carry no confidence, so
    /// every prediction ranks equal and the curve is the one point (precision, recall):
    /// `precision × |{r ∈ 0, 0.01, …, 1 : r ≤ recall}| / 101`.
    pub ap: f64,
    /// True instances (per photo, summed).
    pub true_instances: usize,
    /// Predicted instances (per photo, summed).
    pub predicted_instances: usize,
}

/// The masks comparison, as the JSON holds it.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct MaskEvaluation {
    /// `"masks"`.
    pub kind: &'static str,
    /// Photos compared (keys both folders hold a class mask for).
    pub images: usize,
    /// Pixels compared.
    pub pixels: usize,
    /// Keys of the truth with no prediction mask (not counted).
    pub missing_in_prediction: Vec<String>,
    /// Keys of the prediction with no truth mask (not counted).
    pub missing_in_truth: Vec<String>,
    /// The per-class figures over the pixels.
    #[serde(flatten)]
    pub figures: ClassFigures,
    /// Instance scores, when both folders hold instance masks.
    pub instances: Option<InstanceSummary>,
}

/// The running sums of a masks comparison, one photo at a time.
#[derive(Debug, Default)]
pub struct MaskComparison {
    confusion: Confusion,
    images: usize,
    pixels: usize,
    matched: usize,
    predicted: usize,
    true_instances: usize,
    any_instances: bool,
}

impl MaskComparison {
    /// Adds one photo's class masks (same size, row-major).
    pub fn add_classes(&mut self, prediction: &[u16], truth: &[u16]) {
        self.confusion.merge(&Confusion::of(prediction, truth));
        self.images += 1;
        self.pixels += truth.len();
    }

    /// Adds one photo's instance masks (same size, row-major; 0 = none).
    pub fn add_instances(&mut self, prediction: &[u16], truth: &[u16]) {
        let widen = |v: &[u16]| v.iter().map(|&i| u32::from(i)).collect::<Vec<u32>>();
        let scores = ObjectScores::of(&widen(prediction), &widen(truth), OBJECT_IOU);
        self.any_instances = true;
        self.matched += scores.matched;
        self.predicted += scores.predicted;
        self.true_instances += scores.objects.len();
    }

    /// Photos added so far.
    pub fn images(&self) -> usize {
        self.images
    }

    /// The evaluation of the photos added, with the keys only one side had.
    pub fn finish(
        self,
        labels: &LabelSet,
        missing_in_prediction: Vec<String>,
        missing_in_truth: Vec<String>,
    ) -> MaskEvaluation {
        let instances = self.any_instances.then(|| {
            let precision = ratio(self.matched, self.predicted);
            let recall = ratio(self.matched, self.true_instances);
            let steps = (0..=100)
                .filter(|&r| f64::from(r) / 100.0 <= recall + 1e-12)
                .count();
            InstanceSummary {
                iou_threshold: OBJECT_IOU,
                precision,
                recall,
                ap: precision * steps as f64 / 101.0,
                true_instances: self.true_instances,
                predicted_instances: self.predicted,
            }
        });
        MaskEvaluation {
            kind: "masks",
            images: self.images,
            pixels: self.pixels,
            missing_in_prediction,
            missing_in_truth,
            figures: ClassFigures::of(self.confusion, labels),
            instances,
        }
    }
}
